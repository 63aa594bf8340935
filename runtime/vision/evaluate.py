"""Vision against truth: heading and offset errors, detection rate and flow speed error per scheme.

Every frame of a simulated walk or a recording with truth goes once through a prepared
working-size image into one :class:`TapeDetector` per scheme and one :class:`FlowEstimator`;
:class:`truth.TapeTruth` says what the frame truly showed. Per scheme:

* detection rate: tape reported visible / frames with the tape in view;
* heading error ``wrap(measured - true)`` on frames of straight tape (mean, standard deviation),
  with errors beyond ``GROSS_ERROR_DEG`` counted apart (a wrong colour order is a 180 degree
  error) and left out of mean and deviation;
* lateral offset RMS error on the same frames;
* corners and junctions: frames with a bend of the tape inside the image, how many gave a
  junction observation and the RMS distance of its crossing point from the true bend (scored on
  the first attitude entry only: the junction is not attitude-corrected), and junction
  observations where no bend is in view;
* false detections: tape reported with at least ``MIN_SCORED_CONFIDENCE`` where none is in view
  (a low-confidence stub of a tape end just outside the truth's view is not counted);
* observations below ``MIN_SCORED_CONFIDENCE`` on straight tape are counted (``low_confidence``)
  and left out of the error statistics: they are what the tracker should not use either.

Each is scored for up to three attitude sources: as vision alone makes it (the camera model's
nominal pitch and height: the hand's roll sway then moves the tape sideways by ``h tan(roll)``),
corrected with the pitch and roll of a complementary filter on the walk's own IMU samples
(:mod:`imu_attitude`, what the runtime can do), and corrected with the frame's true attitude
(:mod:`attitude`, the bound).

Flow (scheme-independent): speed error ``|d_measured| / dt - |p(t) - p(t - dt)| / dt`` on valid
measurements while walking outside turns (true yaw rate below ``TURN_RATE_DEG_S``), the share
dropped, and the false speed measured while standing still (hand tremor).
Markers: every fix's position and heading error against the truth of its frame, and whether
the position error is inside twice the fix's stated sigma (is the covariance honest).
Targets (issue 4): heading |mean| <= 1 deg and std <= 2 deg, offset RMS <= 2 cm, detection >= 98 %.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np

from runtime.camera import CameraModel
from runtime.errors import RecordingError, UsageError
from runtime.values import FrameSample, ImuSample
from runtime.venue.graph import VenueGraph
from runtime.venue.model import Venue
from runtime.vision.attitude import correct_for_attitude
from runtime.vision.flow import FlowEstimator
from runtime.vision.imu_attitude import AttitudeFilter
from runtime.vision.markers import MarkerLocator
from runtime.vision.tape import SCHEMES, TapeDetector, prepare_frame, working_camera
from runtime.vision.truth import (
    FrameTruth,
    TapeTruth,
    read_truth_frames,
    truth_from_samples,
)

__all__ = ["TARGETS", "FlowScores", "MarkerScores", "SchemeScores", "VisionScores", "evaluate_vision"]

MIN_SCORED_CONFIDENCE = 0.3  # [1] straight-tape observations below this confidence are counted apart
GROSS_ERROR_DEG = 20.0  # [deg] heading errors beyond this are counted as gross, not averaged
TURN_RATE_DEG_S = 20.0  # [deg/s] frames turning faster than this are "in a turn" for the speed error
WALKING_SPEED_MPS = 0.2  # [m/s] true speeds above this count as walking, below 0.02 as standing
TARGETS = {"heading_mean_deg": 1.0, "heading_std_deg": 2.0, "offset_rms_m": 0.02, "detection_rate": 0.98}


@dataclass(frozen=True, slots=True)
class SchemeScores:
    """Tape scores of one scheme (angles in degrees for reading; NaN when there was nothing to score)."""

    scheme: str
    attitude: str
    frames: int
    in_view: int
    detected: int
    detection_rate: float
    straight: int
    heading_mean_deg: float
    heading_std_deg: float
    heading_p95_deg: float
    offset_rms_m: float
    offset_mean_m: float
    gross_errors: int
    false_detections: int
    low_confidence: int
    corner_frames: int = 0
    junction_detected: int = 0
    junction_pos_rms_m: float = math.nan
    junction_false: int = 0

    def misses(self) -> dict[str, float]:
        """Each target missed and by how much (empty when all are met)."""
        out = {}
        if not abs(self.heading_mean_deg) <= TARGETS["heading_mean_deg"]:
            out["heading_mean_deg"] = abs(self.heading_mean_deg) - TARGETS["heading_mean_deg"]
        if not self.heading_std_deg <= TARGETS["heading_std_deg"]:
            out["heading_std_deg"] = self.heading_std_deg - TARGETS["heading_std_deg"]
        if not self.offset_rms_m <= TARGETS["offset_rms_m"]:
            out["offset_rms_m"] = self.offset_rms_m - TARGETS["offset_rms_m"]
        if not self.detection_rate >= TARGETS["detection_rate"]:
            out["detection_rate"] = TARGETS["detection_rate"] - self.detection_rate
        return out


@dataclass(frozen=True, slots=True)
class FlowScores:
    """Optical-flow speed error while walking outside turns [m/s], and what was dropped.

    Attributes:
        measured: frame pairs measured; valid: not dropped; scored: valid, walking, not turning.
        speed_mean_err_mps, speed_rms_err_mps: speed error on the scored pairs.
        mean_true_speed_mps: mean true speed of the scored pairs.
        still_mean_speed_mps: mean measured speed while truly standing (false motion).
    """

    measured: int
    valid: int
    scored: int
    speed_mean_err_mps: float
    speed_rms_err_mps: float
    mean_true_speed_mps: float
    still_mean_speed_mps: float


@dataclass(frozen=True, slots=True)
class MarkerScores:
    """Marker fixes against truth (nominal attitude).

    Attributes:
        frames_with_marker: frames where a marker was decoded; fixes: fixes made; unknown: decoded
            markers that are not venue landmarks.
        pos_median_m, pos_p95_m: position error of the fixes [m]; heading_median_deg: heading error.
        within_2sigma: share of fixes whose position error is inside twice their stated sigma.
    """

    frames_with_marker: int
    fixes: int
    unknown: int
    pos_median_m: float
    pos_p95_m: float
    heading_median_deg: float
    within_2sigma: float


@dataclass(frozen=True, slots=True)
class VisionScores:
    """Scores of one recording or simulation: one entry per scheme, plus the flow."""

    source: str
    venue_id: str
    frames: int
    schemes: tuple[SchemeScores, ...]
    flow: FlowScores | None
    markers: MarkerScores | None = None
    extra: dict = field(default_factory=dict)

    def scheme(self, name: str, attitude: str = "nominal") -> SchemeScores:
        """The scores of one scheme (with the nominal or the true attitude)."""
        for s in self.schemes:
            if s.scheme == name and s.attitude == attitude:
                return s
        raise KeyError((name, attitude))


class _Tally:
    def __init__(self, scheme: str, attitude: str) -> None:
        self.scheme, self.attitude = scheme, attitude
        self.low_confidence = 0
        self.frames, self.in_view, self.detected, self.false = 0, 0, 0, 0
        self.head_err: list[float] = []
        self.off_err: list[float] = []
        self.gross = 0
        self.corner_frames = self.junction_detected = self.junction_false = 0
        self.junction_err: list[float] = []

    def add_junction(self, junction, bend: tuple[float, float] | None) -> None:
        if bend is None:
            self.junction_false += junction is not None
            return
        self.corner_frames += 1
        if junction is not None:
            self.junction_detected += 1
            self.junction_err.append(math.hypot(junction.right_m - bend[0], junction.fwd_m - bend[1]))

    def add(self, obs, truth) -> None:
        self.frames += 1
        self.in_view += truth.in_view
        self.detected += truth.in_view and obs.visible
        self.false += (not truth.in_view) and obs.visible and obs.confidence >= MIN_SCORED_CONFIDENCE
        if truth.straight and obs.visible and obs.confidence < MIN_SCORED_CONFIDENCE:
            self.low_confidence += 1
        elif truth.straight and obs.visible:
            err = math.degrees(math.remainder(obs.angle_rad - truth.angle_rad, 2 * math.pi))
            if abs(err) > GROSS_ERROR_DEG:
                self.gross += 1
            else:
                self.head_err.append(err)
                self.off_err.append(obs.offset_m - truth.offset_m)

    def scores(self) -> SchemeScores:
        h, o = np.array(self.head_err), np.array(self.off_err)
        nan = math.nan
        return SchemeScores(
            self.scheme, self.attitude, self.frames, self.in_view, self.detected,
            self.detected / self.in_view if self.in_view else nan, len(h),
            float(h.mean()) if len(h) else nan, float(h.std()) if len(h) else nan,
            float(np.percentile(np.abs(h), 95)) if len(h) else nan,
            float(np.sqrt(np.mean(o**2))) if len(o) else nan, float(o.mean()) if len(o) else nan,
            self.gross, self.false, self.low_confidence, self.corner_frames, self.junction_detected,
            float(np.sqrt(np.mean(np.square(self.junction_err)))) if self.junction_err else nan, self.junction_false,
        )


class _FlowTally:
    """Flow measurements against the true floor-point motion between consecutive frames."""

    def __init__(self, estimator: FlowEstimator) -> None:
        self.estimator = estimator
        self.prev: FrameTruth | None = None
        self.measured = self.valid = 0
        self.errors: list[float] = []
        self.speeds: list[float] = []
        self.still: list[float] = []

    def add(self, t_s: float, img, ft: FrameTruth) -> None:
        obs = self.estimator.update(t_s, img, prepared=True)
        prev, self.prev = self.prev, ft
        if obs is None or prev is None:
            return
        self.measured += 1
        self.valid += obs.valid
        true_speed, rate = _flow_truth(prev, ft, obs.dt_s)
        if obs.valid and rate < TURN_RATE_DEG_S and true_speed >= WALKING_SPEED_MPS:
            self.errors.append(obs.speed_mps - true_speed)
            self.speeds.append(true_speed)
        elif obs.valid and true_speed < 0.02:
            self.still.append(obs.speed_mps)

    def scores(self) -> FlowScores:
        e = np.array(self.errors)
        nan = math.nan
        return FlowScores(
            self.measured, self.valid, len(e),
            float(e.mean()) if len(e) else nan, float(np.sqrt(np.mean(e**2))) if len(e) else nan,
            float(np.mean(self.speeds)) if self.speeds else nan, float(np.mean(self.still)) if self.still else nan,
        )


class _MarkerTally:
    def __init__(self) -> None:
        self.frames = self.unknown = 0
        self.errors: list[tuple[float, float, float]] = []

    def add(self, result, ft: FrameTruth) -> None:
        self.frames += bool(result.detections)
        self.unknown += len(result.unknown)
        for fix in result.fixes:
            pos = math.hypot(fix.x_m - ft.x_m, fix.y_m - ft.y_m)
            head = math.degrees(abs(math.remainder(fix.heading_rad - ft.heading_rad, 2 * math.pi)))
            self.errors.append((pos, head, math.sqrt(fix.cov[0])))

    def scores(self) -> MarkerScores:
        e = np.array(self.errors).reshape(-1, 3)
        nan = math.nan
        if not len(e):
            return MarkerScores(self.frames, 0, self.unknown, nan, nan, nan, nan)
        return MarkerScores(
            self.frames, len(e), self.unknown, float(np.median(e[:, 0])), float(np.percentile(e[:, 0], 95)),
            float(np.median(e[:, 1])), float(np.mean(e[:, 0] <= 2.0 * e[:, 2])),
        )


def _source_frames(source) -> tuple[str, CameraModel, Iterable[FrameSample], Callable[[float], FrameTruth], object]:
    """(label, camera, frames, truth lookup, merged IMU+frame stream or None) of a source."""
    if hasattr(source, "pose_at") and hasattr(source, "frames"):  # runtime.sim.Simulation
        def sim_truth(t_s: float) -> FrameTruth:
            p = source.pose_at(t_s)
            return FrameTruth(t_s, p.x_m, p.y_m, p.yaw_rad, p.pitch_rad, p.roll_rad, p.height_m)

        label = f"simulation:{getattr(source, 'scenario', '') or source.venue.id}:seed={source.seed}"
        return label, source.meta.camera, source.frames(), sim_truth, getattr(source, "stream", None)
    if isinstance(source, (str, os.PathLike)):
        from runtime.recording import open_recording

        source = open_recording(source)
    camera = source.meta.camera
    table = read_truth_frames(source.path)
    if table is not None:
        times = np.array(sorted(table))

        def rec_truth(t_s: float) -> FrameTruth:
            k = int(np.clip(np.searchsorted(times, t_s), 1, len(times) - 1)) if len(times) > 1 else 0
            best = min((k - 1, k), key=lambda i: abs(times[i] - t_s)) if len(times) > 1 else 0
            return table[float(times[best])]

        if not len(times):
            raise RecordingError("truth_frames.csv has no frames", where=str(source.path))
        return str(source.path), camera, source.frames(), rec_truth, source.stream
    return str(source.path), camera, source.frames(), truth_from_samples(source.truth(), camera), source.stream


def _with_attitude(obs, cam: CameraModel, attitude: str, ft: FrameTruth, imu_att):
    """The observation as scored for one attitude source (nominal, IMU filter, true)."""
    if attitude == "true":
        return correct_for_attitude(obs, cam, ft.pitch_rad, ft.roll_rad, ft.height_m)
    if attitude == "imu" and imu_att is not None:
        return correct_for_attitude(obs, cam, imu_att[0], imu_att[1])
    return obs


def _flow_truth(prev: FrameTruth, cur: FrameTruth, dt_s: float) -> tuple[float, float]:
    """(true speed [m/s], true yaw rate [deg/s]) between two frames."""
    speed = math.hypot(cur.x_m - prev.x_m, cur.y_m - prev.y_m) / dt_s
    rate = math.degrees(abs(math.remainder(cur.heading_rad - prev.heading_rad, 2 * math.pi))) / dt_s
    return speed, rate


def _iterate(frames: Iterable, max_frames: int | None) -> Iterator[tuple[FrameSample, tuple[float, float] | None]]:
    """(frame, IMU attitude or None); from a merged stream the IMU samples feed an AttitudeFilter."""
    filt = AttitudeFilter()
    k = 0
    for item in frames:
        if isinstance(item, ImuSample):
            filt.update(item)
            continue
        if max_frames is not None and k >= max_frames:
            return
        k += 1
        yield item, filt.attitude()


def evaluate_vision(
    source,
    venue: Venue,
    scheme: str | tuple[str, ...] = SCHEMES,
    *,
    graph: VenueGraph | None = None,
    max_frames: int | None = None,
    flow: bool = True,
    attitudes: tuple[str, ...] = ("nominal", "imu", "true"),
    markers: bool = True,
    camera: CameraModel | None = None,
) -> VisionScores:
    """Score the tape detector (each scheme) and the optical flow against the truth.

    Args:
        source: a :class:`runtime.sim.Simulation`, a :class:`runtime.recording.Recording` or the
            path of a recording folder with ``truth_frames.csv`` or ``truth.csv``.
        venue: the venue walked (tape colours, width and geometry).
        scheme: one scheme name or several.
        max_frames: stop after this many frames (quick looks).
        flow: also score the optical-flow speed.
        attitudes: "nominal" scores the observations as vision alone makes them (the camera
            model's nominal pitch and height); "imu" corrected with the pitch and roll of an
            :class:`imu_attitude.AttitudeFilter` run on the source's IMU samples (skipped when the
            source has no IMU stream); "true" corrected with the true pitch, roll and height of
            each frame (the bound a perfect attitude would give).
        markers: also score the marker fixes (full-resolution frames, nominal attitude).
        camera: the camera model to use instead of the source's (``--camera FILE``).
    """
    schemes = (scheme,) if isinstance(scheme, str) else tuple(scheme)
    for s in schemes:
        if s not in SCHEMES:
            raise UsageError(f"unknown tape scheme {s!r}", hint=f"use one of {', '.join(SCHEMES)}")
    for a in attitudes:
        if a not in ("nominal", "imu", "true"):
            raise UsageError(f"unknown attitude source {a!r}", hint="use nominal, imu or true")
    label, source_camera, frames, truth_at, stream = _source_frames(source)
    camera = source_camera if camera is None else camera
    if "imu" in attitudes and stream is None:
        attitudes = tuple(a for a in attitudes if a != "imu")  # no IMU to estimate it from
    elif "imu" in attitudes:
        frames = stream()
    cam = working_camera(camera)
    style = venue.tape
    truth_tape = TapeTruth(venue, style.left_color, style.right_color, graph)
    detectors = [TapeDetector(cam, style.left_color, style.right_color, style.band_width_m, s) for s in schemes]
    tallies = [[_Tally(s, a) for a in attitudes] for s in schemes]
    flow_tally = _FlowTally(FlowEstimator(cam)) if flow else None
    locator = MarkerLocator(camera, venue) if markers and venue.landmarks else None
    marker_tally = _MarkerTally()
    n = 0
    for frame, imu_att in _iterate(frames, max_frames):
        n += 1
        ft = truth_at(frame.t_s)
        tt = truth_tape.at(cam, ft)
        bend = truth_tape.bend_in_view(cam, ft)
        img = prepare_frame(frame.image, cam.width, cam.height)
        for det, per_att in zip(detectors, tallies):
            res = det.detect(frame.t_s, img, prepared=True)
            per_att[0].add_junction(res.junction, bend)
            for tally in per_att:
                tally.add(_with_attitude(res.tape, cam, tally.attitude, ft, imu_att), tt)
        if flow_tally is not None:
            flow_tally.add(frame.t_s, img, ft)
        if locator is not None:
            marker_tally.add(locator.detect(frame.t_s, frame.image), ft)
    return VisionScores(
        label, venue.id, n, tuple(t.scores() for per in tallies for t in per),
        flow_tally.scores() if flow_tally is not None else None,
        marker_tally.scores() if locator is not None else None,
    )
