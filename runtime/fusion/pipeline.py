"""The tracking pipeline: a time-ordered stream of IMU samples and frames in, fused poses out.

Per item, first the device-orientation stage (:class:`runtime.pdr.orientation.DeviceOrientation`):
every IMU sample updates it and is remapped to portrait axes with the remap in use (the last known
screen orientation; portrait before any), every frame is rotated back to portrait (``np.rot90``)
and seen through the camera model of the rotated image (transposed for landscape). While the
orientation is unknown because the phone is being turned or held between two ways, or before the
first one is known, frames are not looked at (the PDR carries the track; without any IMU sample
portrait is assumed); a flat phone keeps the last remap and its frames are looked at. When the
remap changes after frames were used, the track admits uncertainty (``tracker.widen`` by
``ORIENTATION_SIGMA_HEADING_RAD`` and ``ORIENTATION_SIGMA_POS_M``) and tape and markers re-anchor it.

Turning the phone in its screen plane by ``d alpha`` is a rotation about device z, which the PDR
takes for a yaw of ``d alpha * up_z`` (it projects the gyro on gravity; ``up_z`` = cos of the
screen's tilt). Gravity's in-plane angle turns by the same ``d alpha`` and the walker's own yaw
does not move it, so while the phone is being turned (gravity more than ``STEADY_RAD`` off the
remap's axis, or the orientation unknown for "turning") every change of that angle, times
``up_z``, is taken back out of the heading as it happens (the changes telescope: a spell takes out
the angle's net turn over it, so tremor leaves nothing behind).

Then:

* ``ImuSample`` -> :meth:`Tracker.advance_imu` (PDR, prediction at steps);
* ``FrameSample`` (not in ``pdr`` mode, where the camera is never looked at) -> the vision stage
  (:class:`runtime.vision.pipeline.VisionPipeline` for the portrait-rotated camera model, built
  lazily on the first frame and again after an orientation change) -> the
  tracker: optical flow, marker fixes, then the tape observation with the tape reference from
  ``tape_reference(pose, vision)`` (default :class:`runtime.fusion.association.NearestTape`; the
  navigator passes the HMM map matcher's), then an identified junction. The reference's bearing is
  taken where the camera looks (the image centre's floor point, ``view_ahead_m`` ahead along the
  edge as walked): on a bend that is the tangent the camera fits, not the one at the feet.
  The vision stage is also told whether a venue landmark may be in view
  (:func:`runtime.vision.reach.markers_near` of the tracked pose, re-evaluated every
  ``MARKER_HINT_PERIOD_S``; None before the start is known), so that it searches for markers at
  the full rate only near one; and whether the phone is held still (:class:`runtime.fusion.still.StillHint`
  over the IMU samples, None without a recent one), so that it runs the tape and the flow slowly
  while the walker stands and at full rate again from the first sample that moves.
  On a venue whose edges have their own band widths (``Edge.band_width_m``) the vision stage is
  told the band width of the tape near the tracked pose before each frame: the nearest edge
  within ``BAND_WIDTH_RADIUS_M`` (the map matcher's candidates), re-evaluated every
  ``MARKER_HINT_PERIOD_S``; the venue's ``tape.band_width_m`` with none near or before the start
  is known. The band evidence (:mod:`runtime.vision.tape_check`) measures the tape against it.

The streams must come merged in time order (the recording reader and the simulator do this); an
item older than the last one is still used (the PDR drops IMU samples whose time goes backwards).
Start pose: ``start`` = ``(x_m, y_m, heading_rad)``, a :class:`TapePosition` (its bearing is the
heading) or any object with ``x_m, y_m, heading_rad``; without it the pipeline waits for the first
marker fix and returns no pose until then (the PDR runs meanwhile, so the gyro bias is learnt).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace

import numpy as np

from runtime.camera import CameraModel
from runtime.fusion.association import NearestTape, identify_junction
from runtime.fusion.config import TrackerConfig
from runtime.fusion.models import IG
from runtime.fusion.stats import TrackerStats
from runtime.fusion.still import StillHint
from runtime.fusion.tracker import MODES, Tracker
from runtime.pdr import PdrConfig
from runtime.pdr.orientation import (
    HELD_REASONS,
    DeviceOrientation,
    OrientationEstimate,
    angle_off,
    canonical_camera,
    canonical_frame,
    canonical_imu,
)
from runtime.values import FrameSample, ImuSample, MarkerFix, Pose
from runtime.venue.graph import TapePosition, VenueGraph
from runtime.venue.model import Venue

__all__ = ["PipelineStats", "TrackingPipeline", "TrackResult", "track", "start_pose", "view_ahead_m"]

TapeReference = Callable[[Pose, object], "TapePosition | None"]
PDR_POSE_PERIOD_S = 0.05  # [s] pose period of the pdr mode between steps (the other modes: every frame)
LOST_AFTER = 10  # wanted tape sightings in a row without a tape near the track (1 s at 10 Hz): lost
LOST_SIGMA_HEADING_RAD = math.pi / 2  # [rad] heading sigma added when lost
LOST_SIGMA_POS_M = 1.0  # [m] position sigma added when lost
ORIENTATION_SIGMA_HEADING_RAD = math.pi / 2  # [rad] heading sigma added when the screen orientation changed
ORIENTATION_SIGMA_POS_M = 1.0  # [m] position sigma added then
MARKER_HINT_PERIOD_S = 0.2  # [s] the vision stage's markers_near hint is re-evaluated this often (marker pass: 5 Hz)
BAND_WIDTH_RADIUS_M = 3.0  # [m] edges this near the pose are the tape in view (the HMM map matcher's candidate radius)
STEADY_RAD = math.radians(20.0)  # [rad] gravity this close to the remap's axis: the phone is not being turned


@dataclass(frozen=True)
class PipelineStats(TrackerStats):
    """Tracker statistics plus what the vision side saw.

    Attributes:
        frames: frames given to the vision stage; tape_seen: frames with the tape visible;
        tape_unmatched: tape sightings the tracker wanted but no tape reference was found for;
        fixes: marker fixes seen;
        junctions: junction observations; junctions_identified: those tied to a node.
        widened: times the track admitted being lost (tape seen, none near the track, for
            ``LOST_AFTER`` wanted sightings in a row; or the screen orientation changed) and
            widened its covariance.
        bad_items: items refused because their time was NaN or infinite.
        frames_unoriented: frames not looked at (orientation unknown: starting or being turned).
        orientation_changes: times the screen orientation in use changed.
    """

    frames: int = 0
    tape_seen: int = 0
    tape_unmatched: int = 0
    fixes: int = 0
    junctions: int = 0
    junctions_identified: int = 0
    widened: int = 0
    bad_items: int = 0
    frames_unoriented: int = 0
    orientation_changes: int = 0

    def as_dict(self) -> dict:
        """JSON-ready."""
        out = super().as_dict()
        out.update(frames=self.frames, tape_seen=self.tape_seen, tape_unmatched=self.tape_unmatched,
                   fixes=self.fixes, junctions=self.junctions, junctions_identified=self.junctions_identified,
                   widened=self.widened, bad_items=self.bad_items, frames_unoriented=self.frames_unoriented,
                   orientation_changes=self.orientation_changes)
        return out


def view_ahead_m(camera: CameraModel) -> float:
    """How far ahead of the phone the image centre meets the floor [m] (0 looking straight down)."""
    _, fwd, hits = camera.unproject(np.array([camera.cx]), np.array([camera.cy]))
    return float(fwd[0]) if bool(hits[0]) and math.isfinite(float(fwd[0])) else 0.0


def start_pose(start: object) -> tuple[float, float, float, float]:
    """``(t_s, x_m, y_m, heading_rad)`` from a tuple, a TapePosition or a pose-like object."""
    if isinstance(start, TapePosition):
        return 0.0, start.x_m, start.y_m, start.bearing_rad
    if isinstance(start, tuple | list) and len(start) == 3:
        return 0.0, float(start[0]), float(start[1]), float(start[2])
    if all(hasattr(start, a) for a in ("x_m", "y_m", "heading_rad")):
        return float(getattr(start, "t_s", 0.0)), float(start.x_m), float(start.y_m), float(start.heading_rad)
    raise TypeError(f"cannot use {start!r} as a start pose: give (x_m, y_m, heading_rad) or a TapePosition")


class TrackingPipeline:
    """PDR + vision + EKF over one walk.

    Args:
        venue, graph: the venue and its graph.
        camera: the recording's camera model (the frames' resolution).
        mode: "fused", "pdr" or "quantized".
        config: tracker parameters; pdr_config: PDR parameters.
        tape_reference: ``(pose, vision) -> TapePosition | None``; default nearest-tape association.
        start: the known start pose (see the module docstring), or None to wait for a marker.
        scheme: the tape detector's scheme ("color", "geometric", "mixed").
        vision: a ready vision stage (anything with ``process(frame, markers_near=None, still=None) -> VisionResult``,
            e.g. for tests); it is given the portrait-rotated frames whatever the orientation and never rebuilt.
    """

    def __init__(self, venue: Venue, graph: VenueGraph, camera: CameraModel, mode: str = "fused",
                 config: TrackerConfig | None = None, tape_reference: TapeReference | None = None,
                 start: object | None = None, *, pdr_config: PdrConfig | None = None, scheme: str = "mixed",
                 vision: object | None = None) -> None:
        if mode not in MODES:
            raise ValueError(f"unknown tracking mode {mode!r}; use one of {', '.join(MODES)}")
        self.venue, self.graph, self.camera, self.mode, self.scheme = venue, graph, camera, mode, scheme
        self.tape_reference = tape_reference or NearestTape(graph)
        t0, x0, y0, h0 = start_pose(start) if start is not None else (0.0, 0.0, 0.0, 0.0)
        self.tracker = Tracker(config or TrackerConfig(), x0, y0, h0, mode, venue=venue, pdr_config=pdr_config, t_s=t0)
        self.initialized = start is not None
        self.last_vision: object | None = None
        self._vision = vision
        self._vision_given = vision is not None
        self._counts = dict(frames=0, tape_seen=0, tape_unmatched=0, fixes=0, junctions=0, junctions_identified=0,
                            widened=0, bad_items=0, frames_unoriented=0, orientation_changes=0)
        self.orientation = DeviceOrientation()
        self._turns = 0  # quarter turns of the remap in use
        self._frames_at_turn = 0  # frames looked at when the remap last changed
        self._beta_used_rad = math.nan  # [rad] gravity's in-plane angle up to which the phone's turn was taken out
        self._unmatched_run = 0
        self.view_ahead_m = view_ahead_m(camera)
        self._last_emit_t = -math.inf
        self._hint: tuple[float, bool | None] = (-math.inf, None)  # (t_s, markers_near) last evaluated
        self._reach: Callable[..., bool | None] | None = None  # runtime.vision.reach.markers_near, once imported
        self._still = StillHint()
        # edges with a band width of their own (none: the vision stage keeps the venue's, as ever)
        self._edge_widths = {e.id: e.band_width_m for e in venue.edges if e.band_width_m is not None}
        self._width_hint: tuple[float, float] = (-math.inf, venue.tape.band_width_m)

    @property
    def stats(self) -> PipelineStats:
        """Tracker and vision statistics so far."""
        st = self.tracker.stats
        return PipelineStats(**{k: getattr(st, k) for k in TrackerStats.__dataclass_fields__}, **self._counts)

    def pose(self) -> Pose | None:
        """The current pose (None before the start pose is known)."""
        return self.tracker.pose() if self.initialized else None

    @property
    def orientation_estimate(self) -> OrientationEstimate:
        """The screen orientation as the orientation stage holds it now."""
        return self.orientation.estimate

    def _vision_stage(self) -> object:
        if self._vision is None:
            from runtime.vision.pipeline import VisionPipeline  # OpenCV only when frames come

            camera = canonical_camera(self.camera, self._turns)
            self._vision = VisionPipeline(camera, self.venue, self.scheme, markers=self.mode == "fused")
        return self._vision

    def _orient(self, item: ImuSample) -> ImuSample:
        """Update the orientation stage; the sample in portrait axes. A new remap widens the track."""
        orientation = self.orientation
        est = orientation.update(item)
        if est.quarter_turns != self._turns:
            self._new_remap(est.quarter_turns)
        # the phantom yaw of the phone turning in its screen plane is taken out (see the module docstring)
        beta_rad = orientation.beta_rad
        if (((est.known and angle_off(beta_rad, self._turns) >= STEADY_RAD) or est.reason == "turning")
                and math.isfinite(self._beta_used_rad) and self.initialized):
            self.tracker.ekf.shift(IG, -(beta_rad - self._beta_used_rad) * orientation.up_z, 0.0)
        self._beta_used_rad = beta_rad
        return canonical_imu(item, self._turns) if self._turns else item

    def _new_remap(self, turns: int) -> None:
        """The screen orientation in use changed to ``turns`` quarter turns: remap, rebuild, widen."""
        self.tracker.pdr.turn_axes(turns - self._turns)  # gravity and gyro bias in the new axes
        self._turns = turns
        self._counts["orientation_changes"] += 1
        if not self._vision_given:
            self._vision = None  # rebuilt for the rotated camera model, without the old flow state
        if self._counts["frames"] > self._frames_at_turn and self.initialized and self.mode == "fused":
            self.tracker.widen(ORIENTATION_SIGMA_HEADING_RAD, ORIENTATION_SIGMA_POS_M)
            self._counts["widened"] += 1
        self._frames_at_turn = self._counts["frames"]

    def process(self, item: ImuSample | FrameSample) -> Pose | None:
        """Feed one item; the pose when the state was updated, else None.

        A pose comes at every step, at every frame (the heading predicted to the frame time and the
        vision updates applied) and, in ``pdr`` mode, every ``PDR_POSE_PERIOD_S`` of IMU time.
        """
        return None if self.advance(item) is None else self.tracker.pose()

    def advance(self, item: ImuSample | FrameSample) -> float | None:
        """:meth:`process` without building the pose: its time [s] when there is one, else None.

        :meth:`pose` then gives that pose, until the next item (a caller that thins the poses,
        like the navigator, builds only those it uses).
        """
        t_s = getattr(item, "t_s", math.nan)
        if not math.isfinite(t_s):
            self._counts["bad_items"] += 1  # a NaN or infinite time would poison every later time
            return None
        tracker = self.tracker
        if isinstance(item, ImuSample):
            changed = tracker.advance_imu(self._orient(item))
            self._still.update(item, tracker.pdr)
            if not self.initialized:
                return None
            if not changed and self.mode == "pdr" and t_s - self._last_emit_t >= PDR_POSE_PERIOD_S:
                tracker.advance_to(t_s)  # the baseline's pose between steps, at the camera rate
                changed = True
            if not changed:
                return None
            self._last_emit_t = tracker.t_s
            return tracker.t_s
        if self.mode == "pdr" or not isinstance(item, FrameSample):
            return None
        tracker.note_frame(t_s)
        if self.orientation.samples and self.orientation.estimate.reason in HELD_REASONS:  # which way is up: unknown
            self._counts["frames_unoriented"] += 1
            self.last_vision = None
        else:
            stage = self._vision_stage()
            if self._edge_widths and hasattr(stage, "use_band_width"):
                stage.use_band_width(self._band_width(t_s))
            vis = stage.process(canonical_frame(item, self._turns), markers_near=self._markers_near(t_s),
                                still=self._still.at(t_s))
            self.last_vision = vis
            self._counts["frames"] += 1
            self._use_vision(vis)
        if not self.initialized:
            return None
        self._last_emit_t = t_s
        tracker.advance_to(t_s)
        return tracker.t_s

    def _markers_near(self, t_s: float) -> bool | None:
        """Whether a landmark may be in view, from the tracked pose at most ``MARKER_HINT_PERIOD_S`` old.

        Recomputed when older or when time went backwards; None (search at the full rate) until
        the start is known. The pose moves ~0.3 m in a period, against a reach of 3 m + 3 sigma.
        """
        if not self.initialized:
            return None
        t_hint, near = self._hint
        if 0.0 <= t_s - t_hint < MARKER_HINT_PERIOD_S:
            return near
        if self._reach is None:  # imported on the first frame, then kept: OpenCV only when frames come
            from runtime.vision.reach import markers_near
            self._reach = markers_near
        marks = self.graph.landmarks_near if self.graph is not None else self.venue.landmarks  # (an index: not all)
        near = self._reach(self.tracker.pose(), marks)
        self._hint = (t_s, near)
        return near

    def _band_width(self, t_s: float) -> float:
        """The band width [m] of the tape near the tracked pose (module doc), at most ``MARKER_HINT_PERIOD_S`` old."""
        default = self.venue.tape.band_width_m
        if not self.initialized or self.graph is None:
            return default
        t_hint, width = self._width_hint
        if 0.0 <= t_s - t_hint < MARKER_HINT_PERIOD_S:
            return width
        pose = self.tracker.pose()
        near = self.graph.candidates(pose.x_m, pose.y_m, BAND_WIDTH_RADIUS_M)
        width = self._edge_widths.get(near[0].edge_id, default) if near else default
        self._width_hint = (t_s, width)
        return width

    def _use_vision(self, vis: object) -> bool:
        tr = self.tracker
        updated = False
        flow = getattr(vis, "flow", None)
        if flow is not None:
            tr.on_flow(flow)
        for fix in getattr(vis, "fixes", ()) or ():
            self._counts["fixes"] += 1
            updated |= self._use_fix(fix)
        if not self.initialized:
            return updated
        tape = getattr(vis, "tape", None)
        if tape is not None and tape.visible:
            self._counts["tape_seen"] += 1
        if tape is not None and tr.wants_tape(tape):
            pose = tr.pose()
            ref = self.tape_reference(pose, vis)
            if ref is None:
                self._counts["tape_unmatched"] += 1
                self._unmatched_run += 1
                if self._unmatched_run >= LOST_AFTER and self.mode == "fused":  # tape seen where the track has none
                    tr.widen(LOST_SIGMA_HEADING_RAD, LOST_SIGMA_POS_M)
                    self._counts["widened"] += 1
                    self._unmatched_run = 0
            else:
                self._unmatched_run = 0
                updated |= tr.apply_tape(tape, self._seen_ahead(ref, pose))
        junction = getattr(vis, "junction", None)
        if junction is not None and self.mode == "fused":
            self._counts["junctions"] += 1
            node = identify_junction(self.graph, tr.pose(), junction)
            if node is not None:
                self._counts["junctions_identified"] += 1
                updated |= tr.on_junction(junction, node) is not None
        return updated

    def _seen_ahead(self, ref: TapePosition, pose: Pose) -> TapePosition:
        """The tape where the camera looks: ``view_ahead_m`` further along the edge as walked.

        On a bend the tape line the camera fits is the tangent there, not at the phone's feet.
        """
        if self.view_ahead_m <= 0.0:
            return ref
        ahead = self.view_ahead_m if math.cos(pose.heading_rad - ref.bearing_rad) >= 0.0 else -self.view_ahead_m
        try:
            pos = self.graph.position(ref.edge_id, ref.offset_m + ahead)
        except (KeyError, ValueError):
            return ref
        # (the constructor, not dataclasses.replace: this runs at every tape update)
        return TapePosition(ref.edge_id, ref.offset_m, ref.x_m, ref.y_m, pos.bearing_rad, ref.distance_m, ref.cross_track_m)

    def _use_fix(self, fix: MarkerFix) -> bool:
        if self.initialized:
            return self.tracker.on_marker(fix) is not None
        if self.mode != "fused" or not (math.isfinite(fix.x_m) and math.isfinite(fix.y_m) and math.isfinite(fix.heading_rad)):
            return False
        self._start_at_fix(fix)
        return True

    def _start_at_fix(self, fix: MarkerFix) -> None:
        """Place the filter at the first marker fix (keeping beta and the PDR's state)."""
        ekf = self.tracker.ekf
        x = ekf.x.copy()
        x[0], x[1], x[3] = fix.x_m, fix.y_m, fix.heading_rad
        P = ekf.P.copy()
        cov = np.array(fix.cov, dtype=float).reshape(3, 3) if len(fix.cov) == 9 else np.diag([0.1, 0.1, 0.01])
        idx = [0, 1, 3]
        P[np.ix_(idx, range(5))] = 0.0
        P[np.ix_(range(5), idx)] = 0.0
        P[np.ix_(idx, idx)] = cov + np.diag([self.tracker.config.min_marker_sigma_m**2] * 2 + [self.tracker.config.min_marker_sigma_rad**2])
        ekf.set_state(x, P)
        self.tracker.t_s = max(self.tracker.t_s, fix.t_s)
        self.initialized = True


@dataclass(frozen=True)
class TrackResult:
    """A tracked walk: every pose, the detected step times and the statistics."""

    poses: list[Pose]
    step_times: list[float]
    stats: PipelineStats
    mode: str = "fused"
    extra: dict = field(default_factory=dict, compare=False)


def track(stream: Iterable[ImuSample | FrameSample], venue: Venue, graph: VenueGraph, camera: CameraModel,
          mode: str = "fused", *, config: TrackerConfig | None = None, tape_reference: TapeReference | None = None,
          start: object | None = None, pdr_config: PdrConfig | None = None, scheme: str = "mixed",
          vision: object | None = None) -> TrackResult:
    """Run the pipeline over a whole stream (batch use: evaluation, benchmarks, tests).

    The result's poses end with the final state, so the end error is that of the last item.
    """
    pipe = TrackingPipeline(venue, graph, camera, mode, config, tape_reference, start,
                            pdr_config=pdr_config, scheme=scheme, vision=vision)
    poses: list[Pose] = []
    for item in stream:
        if mode == "pdr" and isinstance(item, FrameSample):
            continue
        pose = pipe.process(item)
        if pose is not None:
            poses.append(pose)
    final = pipe.pose()
    if final is not None and (not poses or final.t_s >= poses[-1].t_s):
        poses.append(replace(final))
    return TrackResult(poses, list(pipe.tracker.step_times), pipe.stats, mode)
