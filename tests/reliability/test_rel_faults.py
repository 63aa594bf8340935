"""The fault transformers (runtime.evaluation.faults) do what their names say, and the fault table's
scoring helpers (clock mapping, wrong-instruction check, table text) are right (issue 9)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.evaluation.fault_table import ClockMapper, FaultOutcome, _turns_in_time, format_fault_table, wrong_instructions
from runtime.evaluation.faults import STREAM_FAULTS, VENUE_FAULTS, apply_fault
from runtime.nav.accuracy import TurnCheck
from runtime.values import FrameSample, GuidanceEvent, ImuSample
from runtime.venue.graph import VenueGraph
from runtime.venue.loader import find_venue, load_venue

FAULTS = {f.name: f for f in STREAM_FAULTS + VENUE_FAULTS}
DEMO = load_venue(find_venue("demo-museum"))


def _still_stream(render: np.ndarray, duration_s: float, frame_hz: float) -> list:
    """A phone held still (gravity (0, 3, 9) m/s^2) at 100 Hz IMU, seeing ``render`` at ``frame_hz``."""
    items = []
    every = round(100 / frame_hz)
    for i in range(round(duration_s * 100)):
        t = i / 100.0
        items.append(ImuSample(t, 0.0, 3.0, 9.0, 0.0, 0.0, 0.0))
        if i % every == 0:
            items.append(FrameSample(t, i // every, render))
    return items


def _stream(duration_s: float = 40.0) -> list:
    """IMU at 100 Hz and 20 Hz frames (a gradient image, so rotations show), time-ordered."""
    img = np.tile(np.arange(48, dtype=np.uint8)[None, :, None] * 5, (36, 1, 3))
    img[:4] = 7
    items: list = []
    for k in range(int(duration_s * 100)):
        t = k / 100.0
        items.append(ImuSample(t, 0.1, 0.2, 9.8, 0.01, 0.02, 0.03))
        if k % 5 == 0:
            items.append(FrameSample(t, k // 5, img.copy()))
    return items


def _frames(items) -> list[FrameSample]:
    return [it for it in items if isinstance(it, FrameSample)]


def _imu(items) -> list[ImuSample]:
    return [it for it in items if isinstance(it, ImuSample)]


def test_every_fault_is_named_once_and_described():
    names = [f.name for f in STREAM_FAULTS + VENUE_FAULTS]
    assert len(names) == len(set(names)) and all(f.description for f in STREAM_FAULTS + VENUE_FAULTS)
    assert all((f.stream is None) != (f.venue is None) or f.name == "none" for f in STREAM_FAULTS + VENUE_FAULTS)


@pytest.mark.parametrize("name, kept", [("drop-10", 0.9), ("drop-50", 0.5)])
def test_random_frame_drops_keep_the_expected_share_and_every_imu_sample(name, kept):
    items = _stream()
    out = list(apply_fault(FAULTS[name], items, seed=4))
    assert len(_imu(out)) == len(_imu(items))
    assert abs(len(_frames(out)) / len(_frames(items)) - kept) < 0.06
    assert out == list(apply_fault(FAULTS[name], items, seed=4))  # seeded


def test_camera_gap_removes_frames_for_ten_seconds_only():
    out = list(apply_fault(FAULTS["camera-gap-10s"], _stream(), 0))
    ts = [f.t_s for f in _frames(out)]
    assert not [t for t in ts if 20.0 <= t < 30.0] and min(t for t in ts if t >= 20.0) == pytest.approx(30.0)
    assert len(_imu(out)) == 4000


@pytest.mark.parametrize("name, value", [("black-5s", 0), ("overexposed-5s", 255)])
def test_black_and_white_frames_inside_the_window(name, value):
    out = _frames(apply_fault(FAULTS[name], _stream(), 0))
    inside = [f for f in out if 20.0 <= f.t_s < 25.0]
    outside = [f for f in out if not 20.0 <= f.t_s < 25.0]
    assert inside and all(np.all(f.image == value) for f in inside)
    assert all(f.image.std() > 0 for f in outside)


def test_frozen_camera_repeats_one_image():
    items = _stream()
    for k, f in enumerate(_frames(items)):
        f.image[0, 0, 0] = k % 256  # every frame different
    out = _frames(apply_fault(FAULTS["frozen-5s"], items, 0))
    inside = [f.image for f in out if 20.0 <= f.t_s < 25.0]
    assert len(inside) == 100 and all(np.array_equal(inside[0], im) for im in inside)
    assert not np.array_equal(inside[0], [f.image for f in out if f.t_s >= 25.0][0])


def test_imu_stall_and_burst():
    items = _stream()
    stalled = _imu(apply_fault(FAULTS["imu-stall-1s"], items, 0))
    assert len(stalled) == 3900 and not [s for s in stalled if 25.0 <= s.t_s < 26.0]
    burst = list(apply_fault(FAULTS["imu-burst-1s"], items, 0))
    assert sorted(s.t_s for s in _imu(burst)) == [s.t_s for s in _imu(items)]  # nothing lost
    ts = [it.t_s for it in burst]
    back = [i for i in range(1, len(ts)) if ts[i] < ts[i - 1]]
    assert len(back) == 1 and ts[back[0] - 1] >= 25.9 and ts[back[0]] == pytest.approx(25.0)  # delivered late,
    assert ts[back[0] + 100] == pytest.approx(26.0)  # all at once, before the first sample after the stall


def test_nan_burst_only_inside_its_window():
    out = _imu(apply_fault(FAULTS["imu-nan-2s"], _stream(), 0))
    nan = [s for s in out if math.isnan(s.ax)]
    assert len(nan) == 200 and all(25.0 <= s.t_s < 27.0 for s in nan)


@pytest.mark.parametrize("name, jump", [("clock-back-2s", -2.0), ("clock-fwd-5s", 5.0)])
def test_clock_jumps_shift_everything_after(name, jump):
    items = _stream()
    out = list(apply_fault(FAULTS[name], items, 0))
    assert len(out) == len(items)
    for a, b in zip(items, out):
        assert b.t_s == pytest.approx(a.t_s + (jump if a.t_s >= 25.0 else 0.0))


def test_upside_down_turns_the_imu_axes_and_the_image_half_a_turn():
    items = _stream(1.0)
    up = list(apply_fault(FAULTS["upside-down"], items, 0))
    s = _imu(up)[0]
    assert (s.ax, s.ay, s.az, s.gx, s.gy, s.gz) == (-0.1, -0.2, 9.8, -0.01, -0.02, 0.03)
    assert np.array_equal(_frames(up)[0].image, np.rot90(_frames(items)[0].image, 2))
    assert FAULTS["upside-down"].sim is None and FAULTS["upside-down"].camera is None


def test_landscape_is_a_landscape_render_delivered_in_the_sensor_layout():
    """The walk is rendered with the camera turned a quarter (144 x 192 in portrait axes, the long side
    ahead); the phone delivers 192 x 144 frames and its own IMU axes; the runtime gets the sensor's model."""
    from runtime.pdr.orientation import canonical_camera, canonical_frame, canonical_imu
    from runtime.sim.config import SimConfig

    fault = FAULTS["landscape"]
    cfg = SimConfig()
    sim_cam = fault.sim(cfg).camera_model
    assert (sim_cam.width, sim_cam.height, sim_cam.cx, sim_cam.cy) == (144, 192, 71.5, 95.5)
    assert (sim_cam.pitch_deg, sim_cam.height_m) == (cfg.pitch_deg, cfg.phone_height_m)
    assert fault.camera(sim_cam) == cfg.camera_model and canonical_camera(cfg.camera_model, 1) == sim_cam
    render = np.random.default_rng(0).integers(0, 255, (192, 144, 3), dtype=np.uint8)
    imu = ImuSample(0.0, 0.1, 0.2, 9.8, 0.01, 0.02, 0.03, 20.0, -5.0, 40.0)
    out = list(apply_fault(fault, [imu, FrameSample(0.0, 0, render)], 0))
    s, frame = out[0], out[1]
    assert (s.ax, s.ay, s.az, s.gx, s.gy, s.gz) == (0.2, -0.1, 9.8, 0.02, -0.01, 0.03)  # x_d = y_c, y_d = -x_c
    assert frame.image.shape == (144, 192, 3) and np.array_equal(frame.image, np.rot90(render, -1))
    assert canonical_imu(s, 1) == imu and np.array_equal(canonical_frame(frame, 1).image, render)  # exact way back


def test_a_phone_turned_mid_walk_turns_over_one_second_with_its_gyro():
    from runtime.sim.config import SimConfig

    fault = FAULTS["upside-down-at-20s"]
    cfg = SimConfig()
    square = fault.sim(cfg).camera_model
    assert (square.width, square.height, square.cx, square.cy) == (192, 192, 95.5, 95.5)
    assert fault.camera(square) == cfg.camera_model and FAULTS["landscape-at-20s"].camera(square) == cfg.camera_model
    render = np.random.default_rng(1).integers(0, 255, (192, 192, 3), dtype=np.uint8)
    items = _still_stream(render, 24.0, 20.0)
    out = list(apply_fault(fault, items, 0))
    frames = {round(f.t_s, 2): f.image for f in _frames(out)}
    assert all(im.shape == (144, 192, 3) for im in frames.values())
    assert np.array_equal(frames[19.95], render[24:168]) and np.array_equal(frames[21.0], np.rot90(render[24:168], 2))
    imu = _imu(out)
    turned = sum(s.gz for s in imu if 20.0 <= s.t_s < 21.0) / 100.0  # [rad] the phone's own rotation
    assert turned == pytest.approx(math.pi, rel=0.02)
    assert imu[1999].ay == 3.0 and imu[2100].ay == pytest.approx(-3.0) and imu[2050].ax == pytest.approx(3.0)
    land = {round(f.t_s, 2): f.image for f in _frames(apply_fault(FAULTS["landscape-at-20s"], items, 0))}
    assert np.array_equal(land[21.0], np.rot90(render[:, 24:168], -1))


def test_venue_faults_change_only_the_landmarks():
    moved = FAULTS["marker-moved-2m"].venue(DEMO)
    assert moved.landmarks[0].x_m == pytest.approx(DEMO.landmarks[0].x_m + 2.0)
    assert moved.landmarks[1:] == DEMO.landmarks[1:] and moved.edges == DEMO.edges
    forgot = FAULTS["marker-unknown"].venue(DEMO)
    assert len(forgot.landmarks) == len(DEMO.landmarks) - 1 and DEMO.landmarks[0] not in forgot.landmarks
    swapped = FAULTS["marker-swapped"].venue(DEMO)
    ar = [lm for lm in DEMO.landmarks if lm.kind == "aruco"]
    sw = {lm.id: lm for lm in swapped.landmarks}
    assert sw[ar[0].id].marker_id == ar[1].marker_id and sw[ar[1].id].marker_id == ar[0].marker_id
    assert (sw[ar[0].id].x_m, sw[ar[0].id].y_m) == (ar[0].x_m, ar[0].y_m)


def test_clock_mapper_maps_stream_times_back():
    fwd = ClockMapper((25.0, 5.0))
    for t in (24.9, 30.0, 31.0):
        fwd.item(t)
        fwd.true_t(t)
    assert [fwd.lookup(t) for t in (24.9, 30.0, 31.0)] == [24.9, 25.0, 26.0]
    back = ClockMapper((25.0, -2.0))
    seen = [24.0, 24.98, 23.0, 23.5, 24.5]  # the jump: 25.0 -> 23.0, then on
    for t in seen:
        back.item(t)
        back.true_t(t)
    assert [back.lookup(t) for t in seen] == [24.0, 24.98, 25.0, 25.5, 26.5]
    same = ClockMapper(None)
    same.item(3.0)
    assert same.true_t(3.0) == 3.0 and math.isnan(same.lookup(math.nan))


def _turn(t_s: float, node: str, angle_deg: float) -> GuidanceEvent:
    return GuidanceEvent(t_s=t_s, kind="turn", text=f"turn at {node}",
                         extra={"node_id": node, "angle_rad": math.radians(angle_deg)})


def test_wrong_instructions_are_off_route_nodes_wrong_directions_and_wrong_way_warnings():
    graph = VenueGraph(DEMO)
    route = graph.route("entrance", graph.resolve("cafe"))  # right at the hall, straight at the east corridor
    hall = next(t for t in route.turns if t.node_id == "hall")
    assert hall.angle_rad < 0
    good = [_turn(1.0, "hall", math.degrees(hall.angle_rad)), _turn(2.0, "east_jn", 0.0)]
    assert wrong_instructions(route, good) == []
    bad = [_turn(1.0, "hall", 90.0), _turn(2.0, "west_jn", -90.0),
           GuidanceEvent(t_s=3.0, kind="wrong_way", text="You are walking away from Cafe.")]
    found = wrong_instructions(route, bad)
    assert len(found) == 3 and "wrong direction at hall" in found[0] and "not on the route" in found[1]


def test_table_names_crashes_and_every_fault_not_survived():
    ok = FaultOutcome("none", "ref", arrived=True, arrival_to_goal_m=0.4, end_error_m=0.3, along_max_m=0.8,
                      turns_in_time=2, turns_total=2, recovered=True)
    crash = FaultOutcome("imu-nan-2s", "nan", crashed="ValueError: nan")
    late = FaultOutcome("drop-50", "half", arrived=True, end_error_m=0.5, turns_in_time=1, turns_total=2,
                        recovered=True)
    text = format_fault_table([ok, crash, late])
    assert ok.survived and not crash.survived and not late.survived
    assert "CRASH imu-nan-2s: ValueError: nan" in text
    assert text.splitlines()[-1] == "not survived: imu-nan-2s, drop-50"
    assert crash.as_dict()["end_error_m"] is None and ok.as_dict()["survived"] is True


def test_junction_marker_faults_move_or_drop_the_first_aruco_marker():
    ar = next(lm for lm in DEMO.landmarks if lm.kind == "aruco")
    moved = {lm.id: lm for lm in FAULTS["aruco-moved-2m"].venue(DEMO).landmarks}
    assert (moved[ar.id].x_m, moved[ar.id].y_m) == (ar.x_m, pytest.approx(ar.y_m - 2.0))
    assert all(moved[lm.id] == lm for lm in DEMO.landmarks if lm.id != ar.id)
    left = FAULTS["aruco-unknown"].venue(DEMO).landmarks
    assert ar.id not in {lm.id for lm in left} and len(left) == len(DEMO.landmarks) - 1


def test_a_turn_counts_once_by_its_first_pass():
    checks = [TurnCheck("hall", 10.0, 12.0, True), TurnCheck("hall", 15.0, 12.0, False),
              TurnCheck("west_jn", 30.0, 29.0, False), TurnCheck("west_jn", 31.0, 35.0, True)]
    assert _turns_in_time(["hall", "west_jn"], checks) == 1
    assert _turns_in_time(["hall", "west_jn", "toilets_end"], checks[:1]) == 1
    assert _turns_in_time([], checks) == 0


def test_a_phone_held_diagonally_for_a_while_turns_there_and_back():
    from runtime.sim.config import SimConfig

    fault = FAULTS["diagonal-8s"]
    square = fault.sim(SimConfig()).camera_model
    assert (square.width, square.height) == (240, 240) and fault.camera(square).cx == 95.5
    render = np.random.default_rng(2).integers(0, 255, (240, 240, 3), dtype=np.uint8)
    out = list(apply_fault(fault, _still_stream(render, 30.0, 10.0), 0))
    imu = _imu(out)
    held = [s for s in imu if 21.0 <= s.t_s < 28.0]
    assert all(s.ax == pytest.approx(3.0 * math.sin(math.pi / 4)) and s.gz == 0.0 for s in held)
    assert sum(s.gz for s in imu if 20.0 <= s.t_s < 21.0) / 100.0 == pytest.approx(math.pi / 4, rel=0.02)
    assert sum(s.gz for s in imu) / 100.0 == pytest.approx(0.0, abs=0.02)  # turned back
    frames = {round(f.t_s, 2): f.image for f in _frames(out)}
    crop = render[48:192, 24:216]
    assert np.array_equal(frames[19.9], crop) and np.array_equal(frames[29.0], crop)
    assert frames[24.0].shape == crop.shape and not np.array_equal(frames[24.0], crop)
