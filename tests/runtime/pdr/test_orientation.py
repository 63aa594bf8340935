"""Screen orientation from gravity (runtime.pdr.orientation): classification, hysteresis, settle
time, and the exact remap of IMU samples, frames and camera models to portrait (issue 9)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.camera import DEFAULT_CAMERA, CameraModel
from runtime.pdr.orientation import (
    ORIENTATIONS,
    SETTLE_S,
    DeviceOrientation,
    canonical_camera,
    canonical_frame,
    canonical_imu,
    device_imu,
    quarter_turns_of,
)
from runtime.values import FrameSample, ImuSample

G = 9.80665  # [m/s^2]
RATE_HZ = 100.0  # [Hz]


def up_portrait(pitch_deg: float, roll_deg: float = 0.0, crooked_deg: float = 0.0) -> np.ndarray:
    """Gravity "up" (specific force direction) in portrait axes: pitched, rolled, then turned in the screen plane."""
    th, ph = math.radians(pitch_deg), math.radians(roll_deg)
    up = np.array([-math.cos(th) * math.sin(ph), math.sin(th), math.cos(th) * math.cos(ph)])
    c, s = math.cos(math.radians(crooked_deg)), math.sin(math.radians(crooked_deg))
    return np.array([c * up[0] + s * up[1], -s * up[0] + c * up[1], up[2]])  # phone turned CCW by crooked_deg


def walk(k: int, seconds: float, rng: np.random.Generator, t0_s: float = 0.0, **up_kw) -> list[ImuSample]:
    """Accelerometer samples of a walker (step bounce, sway, tremor noise) holding the phone ``k`` quarter turns."""
    up = up_portrait(**up_kw)
    out = []
    for i in range(int(seconds * RATE_HZ)):
        t = t0_s + i / RATE_HZ
        bounce = 2.5 * math.sin(2 * math.pi * 1.8 * t)  # [m/s^2] vertical, at the step frequency
        sway = 1.0 * math.sin(2 * math.pi * 0.9 * t)  # [m/s^2] sideways (portrait x)
        a = up * (G + bounce) + np.array([sway, 0.0, 0.0]) + rng.normal(0.0, 0.3, 3)  # tremor and noise
        out.append(device_imu(ImuSample(t, *a, *rng.normal(0.0, 0.05, 3)), k))
    return out


def run(samples: list[ImuSample], det: DeviceOrientation | None = None):
    """The stage and, per sample, (sample time, estimate after it)."""
    det = det or DeviceOrientation()
    return det, [Seen(s.t_s, det.update(s)) for s in samples]


class Seen:
    """An estimate as it stood after the sample at ``t_s`` (the stage keeps one object per change)."""

    def __init__(self, t_s: float, est) -> None:
        self.t_s, self.est = t_s, est

    def __getattr__(self, name: str):
        return getattr(self.est, name)


@pytest.mark.parametrize("k", range(4))
@pytest.mark.parametrize("pitch_deg", [15.0, 25.0, 40.0])
def test_each_orientation_is_classified_while_walking_with_tremor(k, pitch_deg):
    _, ests = run(walk(k, 3.0, np.random.default_rng(k), pitch_deg=pitch_deg))
    after = [e for e in ests if e.t_s >= 0.5]
    assert all(e.orientation == ORIENTATIONS[k] and e.quarter_turns == k for e in after)
    assert ests[0].orientation == "unknown" and ests[0].reason == "starting"
    assert all(e.changes == (1 if k else 0) for e in after)


@pytest.mark.parametrize("k", range(4))
@pytest.mark.parametrize("tilt", [dict(crooked_deg=40.0), dict(crooked_deg=-40.0), dict(roll_deg=30.0),
                                  dict(roll_deg=-30.0)])
def test_a_40_deg_crooked_grip_or_a_sideways_roll_never_flips_a_known_orientation(k, tilt):
    rng = np.random.default_rng(7)
    det, _ = run(walk(k, 2.0, rng, pitch_deg=20.0))
    _, ests = run(walk(k, 6.0, rng, t0_s=2.0, pitch_deg=20.0, **tilt), det)
    assert all(e.orientation == ORIENTATIONS[k] for e in ests)


def test_from_the_start_a_grip_between_two_axes_is_unknown_not_a_guess():
    _, ests = run(walk(0, 3.0, np.random.default_rng(1), pitch_deg=25.0, crooked_deg=45.0))
    assert all(not e.known for e in ests) and ests[-1].reason == "starting" and ests[-1].quarter_turns == 0


def test_a_flat_phone_is_unknown_and_keeps_the_remap_in_use():
    rng = np.random.default_rng(2)
    det, _ = run(walk(2, 2.0, rng, pitch_deg=20.0))
    _, ests = run(walk(2, 3.0, rng, t0_s=2.0, pitch_deg=1.0), det)
    assert ests[-1].orientation == "unknown" and ests[-1].reason == "flat" and ests[-1].quarter_turns == 2
    assert ests[-1].unknown_since_s == pytest.approx(2.0, abs=0.6)
    _, back = run(walk(2, 2.0, rng, t0_s=5.0, pitch_deg=20.0), det)
    assert back[-1].orientation == "upside-down" and back[-1].changes == 1


def test_hysteresis_and_settle_time_a_turn_is_adopted_only_after_it_holds():
    rng = np.random.default_rng(3)
    det, _ = run(walk(0, 2.0, rng, pitch_deg=20.0))
    _, ests = run(walk(1, 0.7, rng, t0_s=2.0, pitch_deg=20.0), det)  # turned into landscape, but briefly
    assert all(e.quarter_turns == 0 for e in ests) and ests[-1].reason == "turning"
    _, ests = run(walk(0, 2.0, rng, t0_s=2.7, pitch_deg=20.0), det)
    assert ests[-1].orientation == "portrait" and ests[-1].changes == 0
    _, ests = run(walk(1, 2.0, rng, t0_s=4.7, pitch_deg=20.0), det)
    switched = next(e.t_s for e in ests if e.quarter_turns == 1)
    assert 4.7 + SETTLE_S <= switched <= 4.7 + SETTLE_S + 0.6  # the low-pass lag, then the settle time
    assert ests[-1].orientation == "landscape-left" and ests[-1].changes == 1
    before = [e.orientation for e in ests if e.t_s < switched]  # the low-pass lag, then turning: unknown
    assert set(before) == {"portrait", "unknown"} and before[-1] == "unknown"


def test_garbage_samples_are_skipped():
    det, _ = run(walk(0, 1.0, np.random.default_rng(4), pitch_deg=20.0))
    est = det.update(ImuSample(1.0, math.nan, math.inf, 9.8, 0.0, 0.0, 0.0))
    assert est.orientation == "portrait"
    with pytest.raises(ValueError, match="portrait"):
        quarter_turns_of("sideways")


@pytest.mark.parametrize("k", range(4))
def test_imu_remap_is_exact_and_matches_the_rotation(k):
    rng = np.random.default_rng(k)
    for _ in range(20):
        s = ImuSample(rng.uniform(0, 9), *rng.normal(0, 5, 6), *rng.normal(0, 40, 3))
        d = device_imu(s, k)
        assert canonical_imu(d, k) == s  # exact: quarter turns are sign flips and swaps
        a = math.radians(90.0 * k)
        rot_t = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])  # R(alpha)^T
        for c, dv in (((s.ax, s.ay), (d.ax, d.ay)), ((s.gx, s.gy), (d.gx, d.gy)), ((s.mx, s.my), (d.mx, d.my))):
            assert np.allclose(rot_t @ np.array(c), dv)
        assert (d.az, d.gz, d.mz, d.t_s) == (s.az, s.gz, s.mz, s.t_s)


def test_remapped_yaw_rate_and_up_vector_are_the_portrait_ones():
    """Landscape-left: the phone's +x is the walking direction, so gravity's tilt shows on +x."""
    up = up_portrait(20.0) * G
    d = device_imu(ImuSample(0.0, *up, 0.0, 0.0, 0.3), 1)
    assert d.ax == pytest.approx(up[1]) and d.ay == pytest.approx(0.0) and d.gz == 0.3


@pytest.mark.parametrize("k", range(4))
@pytest.mark.parametrize("sensor", [DEFAULT_CAMERA, CameraModel(width=200, height=120, fx=160.0, fy=140.0, cx=90.0,
                                                                 cy=64.0, height_m=1.2, pitch_deg=25.0)])
def test_a_floor_point_projects_to_the_same_canonical_pixel(k, sensor):
    """A floor dot seen by the phone's sensor (its axes turned about the optical axis) lands, once the frame
    is canonicalised, on the pixel where the canonical camera model projects it."""
    canon = canonical_camera(sensor, k)  # the walker-frame camera of a phone turned k quarter turns
    assert canonical_camera(canon, 4 - k) == sensor and canonical_camera(sensor, 4) == sensor
    rng = np.random.default_rng(k)
    ahead = canon.height_m * math.tan(math.radians(canon.pitch_deg))
    right, fwd = rng.uniform(-0.15, 0.15, 6), ahead + rng.uniform(-0.15, 0.15, 6)
    u_c, v_c, ok = canon.project(right, fwd)
    # the sensor's pixel from the ray: camera axes of the phone = the canonical ones turned about z_c
    axes = canon.camera_axes()
    p_cam = axes.T @ (np.vstack([right, fwd, np.zeros_like(right)]) - np.array([[0.0], [0.0], [canon.height_m]]))
    a = math.radians(90.0 * k)
    xd = math.cos(a) * p_cam[0] - math.sin(a) * p_cam[1]
    yd = math.sin(a) * p_cam[0] + math.cos(a) * p_cam[1]
    u_d, v_d = sensor.fx * xd / p_cam[2] + sensor.cx, sensor.fy * yd / p_cam[2] + sensor.cy
    assert ok.all()
    for uc, vc, ud, vd in zip(u_c, v_c, u_d, v_d):
        img = np.zeros((sensor.height, sensor.width, 3), np.uint8)
        img[round(vd), round(ud)] = 255  # the sensor sees the dot here
        out = canonical_frame(FrameSample(0.0, 0, img), k).image
        assert out.shape == (canon.height, canon.width, 3)
        row, col = np.argwhere(out[:, :, 0] == 255)[0]
        assert (col, row) == (round(uc), round(vc))


def test_upside_down_keeps_the_size_and_mirrors_the_principal_point():
    cam = CameraModel(cx=90.0, cy=70.0)
    assert canonical_camera(cam, 2) == CameraModel(cx=cam.width - 1 - 90.0, cy=cam.height - 1 - 70.0)
    t = canonical_camera(cam, 1)
    assert (t.width, t.height, t.fx, t.fy, t.cx, t.cy) == (cam.height, cam.width, cam.fy, cam.fx, 70.0, cam.width - 1 - 90.0)


@pytest.mark.parametrize("position, expected", [("hand", "portrait"), ("bag", "landscape-left")])
def test_real_walks_of_over_three_minutes_keep_one_orientation(shared_data, position, expected):
    """Oxford Step Counter (Galaxy S6, ~100 Hz, real walking): held in the hand the phone is portrait
    throughout, never flipped by the gait; lying on its side in a bag it is landscape."""
    path = next((shared_data / "oxford-step-counter").glob(f"user1_{position}_*.csv"))
    rows = np.loadtxt(path, delimiter=",")
    rows = rows[np.any(rows[:, 1:4] != 0.0, axis=1)]  # the first row can be all zeros
    det = DeviceOrientation()
    ests = [det.update(ImuSample((r[0] - rows[0, 0]) * 1e-9, r[1], r[2], r[3], 0.0, 0.0, 0.0)) for r in rows]
    share = sum(e.orientation == expected for e in ests) / len(ests)
    assert (rows[-1, 0] - rows[0, 0]) * 1e-9 > 180.0 and share > 0.95 and ests[-1].changes == (0 if expected == "portrait" else 1)


@pytest.mark.parametrize("k", [1, 2, 3])
def test_a_remap_change_carries_the_learnt_gyro_bias_and_gravity_into_the_new_axes(k):
    """The bias is fixed in the phone: after the remap turns by k, the PDR's bias and "up" are the
    ones a portrait-held phone with the same sensor would have learnt in the new axes."""
    from runtime.pdr import Pdr
    from runtime.pdr.orientation import rotate_xy

    bias = (0.011, -0.023, 0.004)  # [rad/s] in device axes
    up_dev = (0.0, math.sin(math.radians(25)), math.cos(math.radians(25)))
    pdr = Pdr()
    for i in range(300):  # 3 s at rest: the bias is learnt
        pdr.update(ImuSample(i * 0.01, 9.81 * up_dev[0], 9.81 * up_dev[1], 9.81 * up_dev[2], *bias))
    assert pdr.heading.bias_updates >= 1
    learnt = pdr.heading.bias
    assert learnt == pytest.approx(bias, abs=1e-9)
    pdr.turn_axes(k)
    assert pdr.heading.bias == pytest.approx((*rotate_xy(bias[0], bias[1], k), bias[2]), abs=1e-9)
    assert pdr.gravity.up == pytest.approx((*rotate_xy(up_dev[0], up_dev[1], k), up_dev[2]), abs=1e-6)
    # the yaw-rate bias (bias along up) is the same number: it does not depend on the axes
    assert pdr.heading.bias_along(pdr.gravity.up) == pytest.approx(sum(b * u for b, u in zip(bias, up_dev)), abs=1e-9)
