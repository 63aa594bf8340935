"""Typed values passed between the runtime's stages.

Every stage (recording readers, simulator, vision, PDR, fusion, map matching, guidance) takes and
returns these frozen dataclasses; loose dicts stop at the file readers. Conventions
(``../shared/DESIGN.md``):

* venue frame: metres, x right/east, y up/north; heading in radians CCW from +x;
* device frame (Android): x right of the screen, y to its top, z out of the screen;
* IMU: accelerometer m/s^2 *with* gravity (flat phone: az ~ +9.81), gyro rad/s about device axes;
* time: ``t_s`` seconds from the start of the recording, monotonic after loading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "ImuSample",
    "FrameSample",
    "TruthSample",
    "PressureSample",
    "TapeObservation",
    "JunctionObservation",
    "FlowObservation",
    "MarkerDetection",
    "MarkerFix",
    "StepEvent",
    "ActivityChange",
    "Pose",
    "MapMatch",
    "GuidanceEvent",
]


# --------------------------------------------------------------------------- sensor streams


@dataclass(frozen=True, slots=True)
class ImuSample:
    """One IMU sample in the device frame.

    Attributes:
        t_s: time [s] from the start of the recording.
        ax, ay, az: specific force incl. gravity [m/s^2].
        gx, gy, gz: angular rate [rad/s], right-handed about device axes.
        mx, my, mz: magnetic field [uT], NaN when not recorded.
    """

    t_s: float
    ax: float
    ay: float
    az: float
    gx: float
    gy: float
    gz: float
    mx: float = math.nan
    my: float = math.nan
    mz: float = math.nan


@dataclass(frozen=True, slots=True, eq=False)
class FrameSample:
    """One camera frame.

    Attributes:
        t_s: capture time [s].
        index: running frame number in the recording (0-based, as in ``frames.csv``).
        image: BGR uint8 array (H, W, 3) as OpenCV gives it.
    """

    t_s: float
    index: int
    image: np.ndarray


@dataclass(frozen=True, slots=True)
class TruthSample:
    """Ground truth of the phone's floor position and walking heading in the venue frame."""

    t_s: float
    x_m: float
    y_m: float
    heading_rad: float


@dataclass(frozen=True, slots=True)
class PressureSample:
    """One barometer reading (recording format: the optional ``pressure.csv``, ``t_s,hpa``)."""

    t_s: float
    hpa: float


# --------------------------------------------------------------------------- vision outputs


@dataclass(frozen=True, slots=True)
class TapeObservation:
    """What the tape detector saw in one frame.

    Attributes:
        t_s: frame time [s].
        visible: False means "no tape" (the other fields are then NaN / 0).
        angle_rad: direction of the tape relative to device +y on the floor, CCW positive, in
            (-pi, pi]. The direction is the one along which the venue's *left* tape color lies on
            the left (this resolves the 180 degree ambiguity of a line, as in the paper).
        offset_m: signed lateral offset of the tape centreline from the camera's floor point
            (the point on the floor straight below the camera) [m], + when the tape is to the right.
        band_width_m: measured width of one color band [m] (plausibility check).
        confidence: 0..1.
        scheme: "color", "geometric" or "mixed" (which detector produced it).
        order_resolved: False when only one color was seen and the direction may be flipped.
    """

    t_s: float
    visible: bool
    angle_rad: float = math.nan
    offset_m: float = math.nan
    band_width_m: float = math.nan
    confidence: float = 0.0
    scheme: str = "color"
    order_resolved: bool = True


@dataclass(frozen=True, slots=True)
class JunctionObservation:
    """Two or more tape directions seen in one frame (a junction or a corner).

    Attributes:
        angles_rad: each branch's direction relative to device +y (CCW), pointing away from
            the crossing point.
        x_fwd_m, x_right_m: crossing point on the floor relative to the camera's floor point [m].
    """

    t_s: float
    angles_rad: tuple[float, ...]
    fwd_m: float
    right_m: float
    confidence: float


@dataclass(frozen=True, slots=True)
class FlowObservation:
    """Floor displacement of the phone between two consecutive frames, from optical flow.

    Attributes:
        t_s: time of the later frame [s]; dt_s: time since the earlier one [s].
        fwd_m, right_m: displacement of the phone over the floor in the device floor frame [m].
        speed_mps: ground speed [m/s].
        rotation_rad: image rotation between the frames (CCW) [rad].
        valid: False when dropped (fast rotation, too few tracks); speed is then NaN.
        n_tracks: number of inlier feature tracks used.
    """

    t_s: float
    dt_s: float
    fwd_m: float
    right_m: float
    speed_mps: float
    rotation_rad: float
    valid: bool
    n_tracks: int


@dataclass(frozen=True, slots=True)
class MarkerDetection:
    """A decoded marker in an image, before it is tied to a venue landmark.

    Attributes:
        kind: "aruco" or "qr".
        dictionary: ArUco dictionary name (e.g. "DICT_4X4_50"), "" for QR.
        marker_id: ArUco id, -1 for QR.
        payload: QR payload text, "" for ArUco.
        corners_px: 4 image corners (u, v) in OpenCV's order (top-left, top-right,
            bottom-right, bottom-left of the printed marker).
    """

    t_s: float
    kind: str
    dictionary: str
    marker_id: int
    payload: str
    corners_px: tuple[tuple[float, float], ...]


@dataclass(frozen=True, slots=True)
class MarkerFix:
    """The phone's pose in the venue frame computed from a marker seen in the image.

    Attributes:
        landmark_id: the venue landmark it matched.
        x_m, y_m: phone floor position [m]; heading_rad: walking heading (device +y) [rad].
        cov: 3x3 covariance of (x, y, heading), row-major, in m^2 / rad^2.
        distance_m: distance from the camera's floor point to the marker centre [m].
    """

    t_s: float
    landmark_id: str
    x_m: float
    y_m: float
    heading_rad: float
    cov: tuple[float, ...]
    distance_m: float


# --------------------------------------------------------------------------- PDR outputs


@dataclass(frozen=True, slots=True)
class StepEvent:
    """A detected step.

    Attributes:
        t_s: time of the step [s]; period_s: time since the previous step [s].
        a_max, a_min: extremes of the vertical acceleration over the step [m/s^2]
            (gravity removed).
        u2: Weinberg input (a_max - a_min) ** 0.25; step length = beta * u2.
    """

    t_s: float
    a_max: float
    a_min: float
    u2: float
    period_s: float


@dataclass(frozen=True, slots=True)
class ActivityChange:
    """The activity classifier switched between standing still and walking at ``t_s``."""

    t_s: float
    walking: bool


# --------------------------------------------------------------------------- fusion / matching / guidance


@dataclass(frozen=True, slots=True)
class Pose:
    """Fused estimate, the EKF state [x, y, step, heading, beta] with its covariance.

    Attributes:
        cov: 5x5 covariance, row-major, of (x_m, y_m, step_m, heading_rad, beta_m).
        source: "fused", "pdr" or "quantized" (the tracking mode that produced it).
    """

    t_s: float
    x_m: float
    y_m: float
    step_m: float
    heading_rad: float
    beta_m: float
    cov: tuple[float, ...]
    source: str = "fused"

    @property
    def pos_sigma_m(self) -> float:
        """One-sigma radius of the position (sqrt of the covariance trace of x, y) [m]."""
        return math.sqrt(max(self.cov[0] + self.cov[6], 0.0))


@dataclass(frozen=True, slots=True)
class MapMatch:
    """The pose matched onto the tape graph.

    Attributes:
        edge_id: matched edge; offset_m: distance along it from its ``from`` node [m].
        x_m, y_m: matched point on the tape [m]; bearing_rad: edge direction there (from->to).
        cross_track_m: signed distance of the pose from the tape [m], + left of from->to.
        confidence: 0..1 posterior of the chosen candidate.
    """

    t_s: float
    edge_id: str
    offset_m: float
    x_m: float
    y_m: float
    bearing_rad: float
    cross_track_m: float
    confidence: float


@dataclass(frozen=True, slots=True)
class GuidanceEvent:
    """Something said or felt by the user.

    Attributes:
        kind: e.g. "turn", "progress", "poi", "arrival", "off_tape", "back_on_tape",
            "wrong_way", "marker", "reroute", "uncertain", "hold_upright", "start".
        text: what is spoken ("" for haptic-only events).
        haptic: Android vibration pattern, alternating off/on durations [ms] starting with off.
        residual_m: remaining distance along the route [m] (NaN when unknown).
        edge, offset_m: map-matched position when the event fired.
        pose: (x_m, y_m, heading_rad) of the fused pose.
        earcon: name of the short sound played before the text.
    """

    t_s: float
    kind: str
    text: str
    haptic: tuple[int, ...] = ()
    residual_m: float = math.nan
    edge: str = ""
    offset_m: float = math.nan
    pose: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    earcon: str = ""
    extra: dict = field(default_factory=dict, compare=False)
