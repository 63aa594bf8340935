"""The vision stage as one call per frame: tape and flow at the working size, markers at full size.

``VisionPipeline.process(frame)`` downscales the frame once to the 192x144 working size for the
tape detector and the optical flow, and runs the marker locator on the full-resolution frame.
The downscale (and the blank-frame check with it, :func:`runtime.vision.tape.prepare_frame`) is
done only on frames where the tape or the flow is due (every second frame at 10 Hz on a 20 Hz
stream; at 640x480 it costs ~0.9 ms). A frame that is no image (None: a failed capture) is
always unusable at once: the tape result is a fresh "no tape" and the flow starts over; a
damaged or blank image array on a frame no stage is due on is only found on the next frame that
is prepared (50 ms later at 20 Hz), where it resets the flow the same way.
The flow's floor scale is checked against the tape: the measured band width over the nominal one
(``flow_scale_ratio``, smoothed over good tape sightings) is what the floor scale is off by when
the phone is held higher or lower than the camera model assumes (both scale as 1 / height).

Each stage runs at its own rate (:class:`runtime.vision.rates.VisionRates`; default
:data:`~runtime.vision.rates.REALTIME`: tape and flow at 10 Hz, markers at 5 Hz, QR gated). On a
frame where the tape stage is not due, the result carries the *previous* tape observation (its
``t_s`` says when it was seen, ``tape_fresh`` is False): consumers that keep state (the tracker's
tape updates are rate-limited by observation time) see nothing new, and those that only ask
whether the tape is in view get the latest answer. Junctions, flow and marker results are only
given on the frame whose stage produced them. ``rates=EVERY_FRAME`` runs everything every frame.
The caller may say whether a venue landmark can be in view (``markers_near``, from the tracked
pose: :func:`runtime.vision.reach.markers_near`); where none can be, or while the optical flow
says the view has not moved since a marker pass that decoded nothing (``rates.still_view_m``),
the marker pass slows to ``rates.markers_far_hz`` (see :mod:`runtime.vision.rates`). The caller
may say the phone is held still (``still``, from the IMU: :class:`runtime.fusion.still.StillHint`):
then the tape and the flow run at ``rates.still_tape_hz`` / ``rates.still_flow_hz`` only, and the
first frame that is not still is on their full-rate clocks again (and counts as motion for the
marker pass's still view: its tick on that frame need not wait for the next flow pair).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from runtime.camera import CameraModel
from runtime.values import (
    FlowObservation,
    FrameSample,
    JunctionObservation,
    MarkerDetection,
    MarkerFix,
    TapeObservation,
)
from runtime.venue.model import Venue
from runtime.vision.colors import venue_color_models
from runtime.vision.flow import FlowEstimator
from runtime.vision.markers import MarkerLocator
from runtime.vision.rates import (
    REALTIME,
    StageClock,
    SteadyTape,
    VisionRates,
    min_gap_of,
)
from runtime.vision.tape import TapeDetector, prepare_frame, working_camera

__all__ = ["VisionPipeline", "VisionResult"]

SCALE_SMOOTHING = 0.1  # [1] weight of a new band-width ratio in the running average
SCALE_MIN_CONFIDENCE = 0.6  # [1] tape sightings below this confidence do not update the ratio
VIEW_RADIUS_M = 1.0  # [m] floor motion per radian of turn in the still-view test (the view's floor is ~1 m away)
_NOT_PREPARED = object()  # the frame no stage was due on, left unprepared (None is an unusable frame)


@dataclass(frozen=True, slots=True)
class VisionResult:
    """Everything the vision stage saw in one frame.

    Attributes:
        t_s: frame time [s].
        tape: the tape observation ("no tape" has ``visible=False``).
        junction: a junction/corner observation, or None.
        flow: the optical-flow displacement since the previous frame (None on the first frame).
        fixes: pose fixes from known markers; detections: every decoded marker; unknown: the
            decoded markers that are not venue landmarks.
        flow_scale_ratio: measured / nominal tape band width (running average, NaN until seen).
        tape_fresh: False when the tape stage did not run on this frame (``tape`` is the last one).
    """

    t_s: float
    tape: TapeObservation
    junction: JunctionObservation | None
    flow: FlowObservation | None
    fixes: tuple[MarkerFix, ...]
    detections: tuple[MarkerDetection, ...]
    unknown: tuple[MarkerDetection, ...]
    flow_scale_ratio: float = math.nan
    tape_fresh: bool = True


class VisionPipeline:
    """Tape, flow and markers for a stream of frames.

    Args:
        camera_full_res: the recording's camera model (frames' resolution).
        venue: the venue (tape colours and width, landmarks); None for the defaults, no fixes.
        scheme: tape scheme, "color", "geometric" or "mixed".
        markers: run the marker locator (off for tape-only evaluation).
        extra_dictionaries: more ArUco dictionaries to decode.
        colors: (left, right) colour names overriding the venue's.
        rates: how often each stage runs (default :data:`~runtime.vision.rates.REALTIME`).
        band_width_m: one band's width [m] overriding the venue's (single-colour tape: the tape's).
        color_models: calibrated (left, right) :class:`~runtime.vision.colors.ColorModel` to start from
            (default: the venue's ``tape.color_models``, else the named colours' defaults).
    """

    def __init__(
        self,
        camera_full_res: CameraModel,
        venue: Venue | None,
        scheme: str = "mixed",
        markers: bool = True,
        extra_dictionaries: tuple[str, ...] = (),
        colors: tuple[str, str] | None = None,
        rates: VisionRates = REALTIME,
        band_width_m: float | None = None,
        color_models: tuple | None = None,
    ) -> None:
        self.camera_full_res = camera_full_res
        self.camera = working_camera(camera_full_res)
        style = venue.tape if venue is not None else None
        left, right = colors or ((style.left_color, style.right_color) if style else ("blue", "yellow"))
        width = band_width_m if band_width_m is not None else (style.band_width_m if style else 0.05)
        if color_models is None and style is not None:
            color_models = venue_color_models(style, left, right)  # the venue's calibrated colours, if any
        self.tape = TapeDetector(self.camera, left, right, width, scheme, models=color_models)
        self.flow = FlowEstimator(self.camera)
        self.rates = rates
        self.markers = (MarkerLocator(camera_full_res, venue, extra_dictionaries, qr_gate=rates.qr_gate,
                                      qr_period_s=rates.qr_period_s) if markers else None)
        self._scale = math.nan
        self._tape_clock, self._flow_clock = StageClock(rates.tape_hz), StageClock(rates.flow_hz)
        self._markers_clock, self._far_clock = StageClock(rates.markers_hz), StageClock(rates.markers_far_hz)
        self._still_tape_gap_s, self._still_flow_gap_s = min_gap_of(rates.still_tape_hz), min_gap_of(rates.still_flow_hz)
        self._steady_tape_gap_s = min_gap_of(rates.steady_tape_hz)
        self._steady = SteadyTape()
        self._was_still = False  # the last frame's still hint was True
        self._last_tape: TapeObservation | None = None
        self._moved_m = math.inf  # [m] floor motion the flow measured since the last marker pass (inf: not known)
        self._last_pass_found = False  # the last marker pass decoded a marker

    def use_band_width(self, band_width_m: float) -> None:
        """The nominal band width [m] of the tape in view from the next frame on (a venue whose edges
        have their own widths: the tracker's nearest edge's, :mod:`runtime.fusion.pipeline`); the band
        evidence and the flow's scale measure against it. Not a positive finite number: ignored."""
        if math.isfinite(band_width_m) and band_width_m > 0:
            self.tape.band_width_m = float(band_width_m)

    def _update_scale(self, tape: TapeObservation) -> None:
        if not (tape.visible and tape.order_resolved and tape.confidence >= SCALE_MIN_CONFIDENCE):
            return
        ratio = tape.band_width_m / self.tape.band_width_m
        if not math.isfinite(ratio) or not 0.3 < ratio < 3.0:
            return
        self._scale = ratio if math.isnan(self._scale) else (1 - SCALE_SMOOTHING) * self._scale + SCALE_SMOOTHING * ratio

    def process(self, frame: FrameSample, attitude: tuple[float, ...] | None = None,
                markers_near: bool | None = None, still: bool | None = None) -> VisionResult:
        """Run the vision stages due on one frame (every stage with ``EVERY_FRAME`` rates).

        Args:
            frame: the frame (any size).
            attitude: optional actual ``(pitch_rad, roll_rad[, height_m])`` of the phone, which
                corrects the tape observation (see :meth:`TapeDetector.detect`).
            markers_near: whether a venue landmark may be in view (:func:`runtime.vision.reach.markers_near`):
                False runs the marker pass at ``rates.markers_far_hz`` only; True or None (not
                known) at ``rates.markers_hz``.
            still: whether the phone is held still (:class:`runtime.fusion.still.StillHint`): True
                runs the tape and the flow at ``rates.still_tape_hz`` / ``rates.still_flow_hz``
                only; False or None (not known) at their full rates. The first frame after a still
                one that is not counts as motion for the marker pass's still-view rule.
        """
        t_s, image = frame.t_s, frame.image
        tape_clock, flow_clock = self._tape_clock, self._flow_clock
        tape_due, flow_due = tape_clock.is_due(t_s), flow_clock.is_due(t_s)
        if still is True:  # the slow passes fall on the full-rate ticks (as the marker pass's far ones)
            tape_due = tape_due and tape_clock.is_due(t_s, self._still_tape_gap_s)
            flow_due = flow_due and flow_clock.is_due(t_s, self._still_flow_gap_s)
        else:
            if self._was_still:
                self._moved_m = math.inf  # the IMU says the phone moves: the view is no longer known to stand
                self._steady.reset()  # sightings made standing say nothing of the walk: a new run
            if self._steady.steady:  # a straight tape walked along: the slow passes fall on full-rate ticks too
                tape_due = tape_due and tape_clock.is_due(t_s, self._steady_tape_gap_s)
        self._was_still = still is True
        if tape_due:
            tape_clock.ran(t_s)
        fresh = tape_due or self._last_tape is None
        small = _NOT_PREPARED
        if fresh or flow_due or not isinstance(image, np.ndarray):
            small = prepare_frame(image, self.camera.width, self.camera.height)
            fresh = fresh or small is None
        junction = None
        if fresh:
            tape_res = self.tape.detect(t_s, small, attitude, prepared=True)
            tape, junction = tape_res.tape, tape_res.junction
            self._last_tape = tape
            self._steady.update(tape, junction)
            self._update_scale(tape)
        else:
            tape = self._last_tape
        flow = None
        if small is None or flow_due:
            if small is not None:
                flow_clock.ran(t_s)
            flow = self.flow.update(t_s, small, prepared=True)
            self._note_motion(flow)
        if (self.markers is not None and isinstance(image, np.ndarray) and self._markers_clock.due(t_s)
                and self._marker_pass_due(t_s, markers_near)):
            m = self.markers.detect(t_s, image, attitude)
            self._last_pass_found = bool(m.detections)
            return VisionResult(t_s, tape, junction, flow, m.fixes, m.detections, m.unknown, self._scale, fresh)
        return VisionResult(t_s, tape, junction, flow, (), (), (), self._scale, fresh)

    def _note_motion(self, flow: FlowObservation | None) -> None:
        """Add a frame pair's floor motion to the view's since the last marker pass (unknown: infinite)."""
        if flow is None or not flow.valid:
            self._moved_m = math.inf
        else:
            self._moved_m += math.hypot(flow.fwd_m, flow.right_m) + VIEW_RADIUS_M * abs(flow.rotation_rad)

    def _marker_pass_due(self, t_s: float, markers_near: bool | None) -> bool:
        """On a 5 Hz tick: yes, unless (no landmark near, or an empty view stood still) and no slow pass is due."""
        slow = markers_near is False or (self._moved_m < self.rates.still_view_m and not self._last_pass_found)
        if slow and not self._far_clock.is_due(t_s):
            return False
        self._far_clock.ran(t_s)
        self._moved_m = 0.0
        return True
