"""The vision stage as one call per frame: tape and flow at the working size, markers at full size.

``VisionPipeline.process(frame)`` downscales the frame once to the 192x144 working size for the
tape detector and the optical flow, and runs the marker locator on the full-resolution frame.
The flow's floor scale is checked against the tape: the measured band width over the nominal one
(``flow_scale_ratio``, smoothed over good tape sightings) is what the floor scale is off by when
the phone is held higher or lower than the camera model assumes (both scale as 1 / height).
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
from runtime.vision.flow import FlowEstimator
from runtime.vision.markers import MarkerLocator
from runtime.vision.tape import TapeDetector, prepare_frame, working_camera

__all__ = ["VisionPipeline", "VisionResult"]

SCALE_SMOOTHING = 0.1  # [1] weight of a new band-width ratio in the running average
SCALE_MIN_CONFIDENCE = 0.6  # [1] tape sightings below this confidence do not update the ratio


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
    """

    t_s: float
    tape: TapeObservation
    junction: JunctionObservation | None
    flow: FlowObservation | None
    fixes: tuple[MarkerFix, ...]
    detections: tuple[MarkerDetection, ...]
    unknown: tuple[MarkerDetection, ...]
    flow_scale_ratio: float = math.nan


class VisionPipeline:
    """Tape, flow and markers for a stream of frames.

    Args:
        camera_full_res: the recording's camera model (frames' resolution).
        venue: the venue (tape colours and width, landmarks); None for the defaults, no fixes.
        scheme: tape scheme, "color", "geometric" or "mixed".
        markers: run the marker locator (off for tape-only evaluation).
        extra_dictionaries: more ArUco dictionaries to decode.
        colors: (left, right) colour names overriding the venue's.
    """

    def __init__(
        self,
        camera_full_res: CameraModel,
        venue: Venue | None,
        scheme: str = "mixed",
        markers: bool = True,
        extra_dictionaries: tuple[str, ...] = (),
        colors: tuple[str, str] | None = None,
    ) -> None:
        self.camera_full_res = camera_full_res
        self.camera = working_camera(camera_full_res)
        style = venue.tape if venue is not None else None
        left, right = colors or ((style.left_color, style.right_color) if style else ("blue", "yellow"))
        width = style.band_width_m if style else 0.05
        self.tape = TapeDetector(self.camera, left, right, width, scheme)
        self.flow = FlowEstimator(self.camera)
        self.markers = MarkerLocator(camera_full_res, venue, extra_dictionaries) if markers else None
        self._scale = math.nan

    def _update_scale(self, tape: TapeObservation) -> None:
        if not (tape.visible and tape.order_resolved and tape.confidence >= SCALE_MIN_CONFIDENCE):
            return
        ratio = tape.band_width_m / self.tape.band_width_m
        if not math.isfinite(ratio) or not 0.3 < ratio < 3.0:
            return
        self._scale = ratio if math.isnan(self._scale) else (1 - SCALE_SMOOTHING) * self._scale + SCALE_SMOOTHING * ratio

    def process(self, frame: FrameSample, attitude: tuple[float, ...] | None = None) -> VisionResult:
        """Run every vision stage on one frame.

        Args:
            frame: the frame (any size).
            attitude: optional actual ``(pitch_rad, roll_rad[, height_m])`` of the phone, which
                corrects the tape observation (see :meth:`TapeDetector.detect`).
        """
        t_s = frame.t_s
        small = prepare_frame(frame.image, self.camera.width, self.camera.height)
        tape_res = self.tape.detect(t_s, small, attitude)
        flow = self.flow.update(t_s, small)
        self._update_scale(tape_res.tape)
        fixes: tuple[MarkerFix, ...] = ()
        dets: tuple[MarkerDetection, ...] = ()
        unknown: tuple[MarkerDetection, ...] = ()
        if self.markers is not None and isinstance(frame.image, np.ndarray):
            m = self.markers.detect(t_s, frame.image, attitude)
            fixes, dets, unknown = m.fixes, m.detections, m.unknown
        return VisionResult(t_s, tape_res.tape, tape_res.junction, flow, fixes, dets, unknown, self._scale)
