"""Screen orientation from gravity: portrait, upside-down or landscape, and the remap to portrait.

The runtime's geometry assumes portrait (``../shared/DESIGN.md``): device x right of the screen,
y its top, z out of it; image u towards device +x, v towards device -y; walking along device +y
projected on the floor. A phone held otherwise is rotated about its own z axis by
``alpha = k pi/2`` (``k`` quarter turns, counter-clockwise seen from the screen side) from that
canonical holding. With ``R(alpha)`` the 2-D rotation, the device axes are the canonical ones
rotated: ``x_d = R x_c``, ``y_d = R y_c``, so a vector's components (accelerometer, gyroscope:
both rotate alike, z unchanged) transform as

    v_d = R(alpha)^T v_c,       v_c = R(alpha) v_d = (cos a v_dx - sin a v_dy, sin a v_dx + cos a v_dy)

i.e. k = 1: (v_cx, v_cy) = (-v_dy, v_dx); k = 2: (-v_dx, -v_dy); k = 3: (v_dy, -v_dx).

Classification. Held pitched by ``theta`` (top edge raised) and rolled by ``phi``, the low-passed
"up" vector (accelerometer, specific force) in canonical axes is ``(-cos theta sin phi, sin theta,
cos theta cos phi)``; in device axes its screen-plane part points at the in-plane angle

    beta = atan2(up_dx, up_dy) = alpha + atan2(-cos theta sin phi, sin theta) ~ alpha (phi small)

(``atan2(x, y)`` is the angle from +y towards +x; ``R^T`` turns a vector that way by alpha), so
``k = round(beta / (pi/2)) mod 4``: 0 portrait (up along +y), 1 landscape-left (the phone's top
towards the walker's left; up along +x), 2 upside-down (up along -y), 3 landscape-right. While the
phone turns in its screen plane, ``beta`` turns with it and the walker's yaw leaves it alone (the
stage keeps it unwrapped as ``beta_rad``, and ``up_z``, for the tracking pipeline).

The screen-plane share ``s = |up_xy| / |up|`` is the sine of the screen's tilt from horizontal; under
``FLAT_ENTER`` (``FLAT_LEAVE`` to leave again) the rotation is unobservable: "unknown", reason
"flat". Hysteresis: a known orientation is kept while ``beta`` stays within ``KEEP_RAD`` (60 deg)
of it, so tremor, a crooked grip of 40 deg or a sideways roll never flips it; from no orientation,
one is adopted within ``ACCEPT_RAD`` (30 deg) of its axis. A different candidate must hold for
``SETTLE_S`` before it is adopted; meanwhile (gravity moving, or between two axes) the estimate is
"unknown", reason "turning". The stage starts "unknown" (reason "starting") with the portrait
remap in use, and adopts its first orientation after ``START_SETTLE_S`` (there is nothing to flip
yet, and the tracking pipeline does not look at frames until then).

Frames. The sensor image ``I_d`` (W x H) turns into the canonical one with ``I_c = rot90(I_d, k)``
(numpy's counter-clockwise array rotation): for k = 1 a sensor pixel ``(u_d, v_d)`` lands at
``(u_c, v_c) = (v_d, W - 1 - u_d)``. The camera model of the canonical image follows: k = 2 keeps
the size and intrinsics with the principal point mirrored (``cx' = W - 1 - cx``, ``cy' = H - 1 -
cy``); k = 1 transposes it (``W' = H``, ``H' = W``, ``fx' = fy``, ``fy' = fx``, ``cx' = cy``,
``cy' = W - 1 - cx``); k = 3 is k = 1 applied three times. Height and pitch are the phone's, kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from runtime.camera import CameraModel
from runtime.values import FrameSample, ImuSample

__all__ = [
    "HELD_REASONS",
    "ORIENTATIONS",
    "DeviceOrientation",
    "OrientationEstimate",
    "angle_off",
    "canonical_camera",
    "canonical_frame",
    "canonical_imu",
    "device_imu",
    "quarter_turns_of",
    "rotate_xy",
]

ORIENTATIONS = ("portrait", "landscape-left", "upside-down", "landscape-right")  # index = quarter turns k
UNKNOWN = "unknown"
HELD_REASONS = ("starting", "turning")  # unknown for these reasons: which way is up is not known (frames wait)
TAU_S = 0.4  # [s] gravity low-pass time constant (a stride's bounce is ~0.15 of its amplitude after it)
SETTLE_S = 0.75  # [s] a new candidate must hold this long before it is adopted
START_SETTLE_S = 0.2  # [s] ... the first one, from the start (nothing to flip yet; frames wait for it)
KEEP_RAD = math.radians(60.0)  # [rad] a known orientation is kept while the in-plane angle is this close
ACCEPT_RAD = math.radians(30.0)  # [rad] from no orientation, one this close to its axis is adopted
FLAT_ENTER = math.sin(math.radians(8.0))  # [1] screen-plane share of gravity under which the phone is flat
FLAT_LEAVE = math.sin(math.radians(12.0))  # [1] ... and over which it is no longer flat
MAX_DT_S = 0.5  # [s] a longer gap between samples restarts the low-pass from the next sample
_TWO_PI = 2.0 * math.pi  # [rad]


@dataclass(frozen=True, slots=True)
class OrientationEstimate:
    """What the orientation stage holds after a sample.

    Attributes:
        t_s: time of the sample that set this estimate [s] (the stage keeps the same estimate
            while nothing in it changes).
        orientation: one of :data:`ORIENTATIONS`, or "unknown".
        quarter_turns: k of the remap in use (the last known orientation; 0 before any).
        reason: why it is unknown: "starting", "flat", "turning" ("" when known).
        unknown_since_s: when the current unknown spell began [s] (NaN when known).
        changes: how many times the remap in use changed (k to another k).
    """

    t_s: float
    orientation: str
    quarter_turns: int
    reason: str = ""
    unknown_since_s: float = math.nan
    changes: int = 0

    @property
    def known(self) -> bool:
        """Whether the screen orientation is known now."""
        return self.orientation != UNKNOWN


def quarter_turns_of(orientation: str) -> int:
    """k of an orientation name (``ValueError`` naming the choices otherwise)."""
    if orientation not in ORIENTATIONS:
        raise ValueError(f"unknown screen orientation {orientation!r}; use one of {', '.join(ORIENTATIONS)}")
    return ORIENTATIONS.index(orientation)


def rotate_xy(x: float, y: float, k: int) -> tuple[float, float]:
    """``R(k pi/2) (x, y)``, exactly (no trigonometry)."""
    k %= 4
    if k == 0:
        return x, y
    if k == 1:
        return -y, x
    if k == 2:
        return -x, -y
    return y, -x


def canonical_imu(sample: ImuSample, k: int) -> ImuSample:
    """The sample in portrait axes, from a phone turned ``k`` quarter turns (see the module docstring)."""
    if k % 4 == 0:
        return sample
    ax, ay = rotate_xy(sample.ax, sample.ay, k)
    gx, gy = rotate_xy(sample.gx, sample.gy, k)
    mx, my = rotate_xy(sample.mx, sample.my, k)
    return replace(sample, ax=ax, ay=ay, gx=gx, gy=gy, mx=mx, my=my)


def device_imu(sample: ImuSample, k: int) -> ImuSample:
    """The inverse of :func:`canonical_imu`: what a phone turned ``k`` quarter turns measures."""
    return canonical_imu(sample, -k)


def canonical_frame(frame: FrameSample, k: int) -> FrameSample:
    """The frame's image rotated back to portrait (``np.rot90(image, k)``)."""
    if k % 4 == 0:
        return frame
    return FrameSample(frame.t_s, frame.index, np.ascontiguousarray(np.rot90(frame.image, k % 4)))


def canonical_camera(camera: CameraModel, k: int) -> CameraModel:
    """The camera model of :func:`canonical_frame`'s image, given the sensor's model."""
    cam = camera
    for _ in range(k % 4):
        cam = replace(cam, width=cam.height, height=cam.width, fx=cam.fy, fy=cam.fx, cx=cam.cy,
                      cy=cam.width - 1 - cam.cx)
    return cam


def angle_off(beta_rad: float, k: int) -> float:
    """|beta - k pi/2| wrapped to [0, pi] [rad]."""
    return abs(math.remainder(beta_rad - k * math.pi / 2.0, 2.0 * math.pi))


class DeviceOrientation:
    """Classifies the screen orientation from the accelerometer, with hysteresis and a settle time.

    ``update(sample)`` takes raw device-axis samples and returns the :class:`OrientationEstimate`.
    """

    def __init__(self, tau_s: float = TAU_S, settle_s: float = SETTLE_S, start_settle_s: float = START_SETTLE_S) -> None:
        self.tau_s, self.settle_s, self.start_settle_s = float(tau_s), float(settle_s), float(start_settle_s)
        self._f: tuple[float, float, float] | None = None
        self._t_s = -math.inf
        self._k: int | None = None  # the adopted orientation (None: none yet)
        self._held: int | None = None  # _k while the estimate is that orientation, known (else None)
        self._flat = False
        self._candidate: int | str | None = None  # k, "ambiguous" or "flat"
        self._candidate_t0 = math.nan
        self.samples = 0  # accelerometer samples used
        self.up_z = 1.0  # [1] the low-passed "up" direction's component along device z (cos of the screen tilt)
        self.beta_rad = 0.0  # [rad] in-plane angle of "up", unwrapped (grows by alpha as the phone turns by alpha)
        self.estimate = OrientationEstimate(0.0, UNKNOWN, 0, "starting", 0.0)

    def update(self, sample: ImuSample) -> OrientationEstimate:
        """Feed one IMU sample (device axes); samples with non-finite accelerations are skipped."""
        ax, ay, az, t_s = sample.ax, sample.ay, sample.az, sample.t_s
        # (abs(nan) < x is False: one comparison per value tests finite and sane; it runs at 100 Hz)
        if not (abs(ax) < 1e3 and abs(ay) < 1e3 and abs(az) < 1e3 and math.isfinite(t_s)):
            return self.estimate
        if self.samples == 0 and t_s > 0.0:  # a tracker started mid-walk (the next floor's): "starting" from now
            self.estimate = OrientationEstimate(t_s, UNKNOWN, 0, "starting", t_s)
        self.samples += 1
        dt_s = t_s - self._t_s
        f = self._f
        if f is None or dt_s > MAX_DT_S:
            self._f = (ax, ay, az)  # the first sample, or after a gap: start the low-pass again
        elif dt_s >= 0.0:  # a sample from the past (clock set back) only classifies again
            alpha = dt_s / (self.tau_s + dt_s)
            fx, fy, fz = f
            self._f = (fx + alpha * (ax - fx), fy + alpha * (ay - fy), fz + alpha * (az - fz))
        if t_s > self._t_s:
            self._t_s = t_s
        cand = self._classify()
        if cand != self._candidate:
            self._candidate, self._candidate_t0 = cand, t_s
        if cand != self._held:
            self._step(t_s, cand)  # (else the orientation held stays: the usual case, what _set would find unchanged)
        return self.estimate

    def _classify(self) -> int | str:
        """The instantaneous candidate: a quarter-turn count, "flat" or "ambiguous"."""
        fx, fy, fz = self._f
        norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        self.up_z = fz / norm if norm > 1e-6 else 1.0
        share = math.hypot(fx, fy) / norm if norm > 1e-6 else 0.0
        self._flat = share < (FLAT_LEAVE if self._flat else FLAT_ENTER)
        if self._flat:
            return "flat"
        beta = math.atan2(fx, fy)
        self.beta_rad += math.remainder(beta - self.beta_rad, _TWO_PI)
        k = self._k
        if k is not None and angle_off(beta, k) <= KEEP_RAD:
            return k
        k = round(beta / (math.pi / 2.0)) % 4
        return k if angle_off(beta, k) <= ACCEPT_RAD else "ambiguous"

    def _step(self, t_s: float, cand: int | str) -> None:
        """A candidate that is not the orientation held: settle, adopt, or say why it is unknown."""
        est = self.estimate
        settle_s = self.start_settle_s if est.reason == "starting" else self.settle_s
        settled = t_s - self._candidate_t0 >= settle_s
        if isinstance(cand, int) and cand == self._k:
            self._set(t_s, ORIENTATIONS[cand], cand, "")
        elif isinstance(cand, int) and settled:
            changed = self._k is not None and cand != self._k or (self._k is None and cand != est.quarter_turns)
            self._k = cand
            self._set(t_s, ORIENTATIONS[cand], cand, "", est.changes + int(changed))
        elif cand == "flat" and (settled or est.reason == "flat" or est.known):
            self._set(t_s, UNKNOWN, est.quarter_turns, "flat")
        else:  # a different orientation not settled yet, between two axes, or starting
            self._set(t_s, UNKNOWN, est.quarter_turns, "starting" if est.reason == "starting" else "turning")
        k, est = self._k, self.estimate
        held = k is not None and est.quarter_turns == k and est.reason == "" and est.orientation == ORIENTATIONS[k]
        self._held = k if held else None

    def _set(self, t_s: float, orientation: str, k: int, reason: str, changes: int | None = None) -> None:
        est = self.estimate
        changes = est.changes if changes is None else changes
        if (orientation, k, reason, changes) == (est.orientation, est.quarter_turns, est.reason, est.changes):
            return  # nothing new (the usual case: one estimate per change, not per sample)
        since = math.nan if orientation != UNKNOWN else (est.unknown_since_s if not est.known else t_s)
        self.estimate = OrientationEstimate(t_s, orientation, k, reason, since, changes)
