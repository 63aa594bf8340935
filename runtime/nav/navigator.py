"""The navigator: sensor items in, guidance events out (tracker -> map matcher -> guidance engine).

One :class:`Navigator` per walk. :meth:`Navigator.feed` takes the recording's or simulator's
time-ordered items (``ImuSample`` / ``FrameSample``), runs the fused tracker
(``runtime.fusion.pipeline.TrackingPipeline``), matches every new pose onto the tape
(:class:`~runtime.mapmatch.MapMatcher`, which also feeds the matched tape back to the tracker
through ``tape_reference``), and hands pose + match + tape visibility + marker fixes to the
:class:`~runtime.guidance.engine.GuidanceEngine`. Everything is kept in :attr:`Navigator.track`
for the accuracy summary and the plot.

Poses are thinned to at most one per ``POSE_PERIOD_S`` (the tracker gives one per camera frame
and one per step): map matching and guidance run at up to 10 Hz, the rate of the tracker's tape
updates and of the vision stage's tape detector (:mod:`runtime.vision.rates`); that halves their
cost on a 20 Hz camera, and a spoken prompt is not late by a tenth of a second. Tape visibility comes from the last frame the vision stage processed; in ``pdr`` mode (no camera
used) the tape is taken as always in view, so no off-tape prompts are given there.

Example::

    >>> nav = Navigator.create(venue, graph, "cafe", camera)          # doctest: +SKIP
    >>> for item in recording.stream():                              # doctest: +SKIP
    ...     for event in nav.feed(item):
    ...         print(event.text)
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Protocol

from runtime.camera import CameraModel
from runtime.guidance.config import GuidanceConfig
from runtime.guidance.engine import GuidanceEngine
from runtime.mapmatch import MapMatchConfig, MapMatcher
from runtime.values import FrameSample, GuidanceEvent, ImuSample, MapMatch, Pose
from runtime.venue.graph import VenueGraph
from runtime.venue.model import Venue

__all__ = ["POSE_PERIOD_S", "NavRecord", "Navigator", "PoseSource"]

POSE_PERIOD_S = 0.1  # [s] map matching and guidance run at up to 10 Hz
POSE_SLACK_S = 0.01  # [s] frame-time jitter tolerated (a 10 Hz beat on a 20 Hz camera stays every 2nd frame)


class PoseSource(Protocol):
    """What the navigator needs of the tracker (``TrackingPipeline`` satisfies it)."""

    last_vision: object | None

    def process(self, item: ImuSample | FrameSample) -> Pose | None: ...


@dataclass(frozen=True, slots=True)
class NavRecord:
    """One fused pose with its map match and whether the camera saw the tape then."""

    pose: Pose
    match: MapMatch | None
    tape_visible: bool


class Navigator:
    """Runs tracker, matcher and guidance over one walk.

    Attributes:
        pipeline: the tracker; matcher: the map matcher; engine: the guidance engine.
        track: one :class:`NavRecord` per pose; events: every guidance event so far.
        frames: number of camera frames seen.
    """

    def __init__(self, pipeline: PoseSource, matcher: MapMatcher, engine: GuidanceEngine,
                 uses_camera: bool = True) -> None:
        self.pipeline = pipeline
        self.matcher = matcher
        self.engine = engine
        self.uses_camera = uses_camera
        self.track: list[NavRecord] = []
        self.frames = 0
        self._tape_visible = True
        self._pending_fixes: list = []
        self._junction = None
        self._last_t_s = -float("inf")

    @classmethod
    def create(cls, venue: Venue, graph: VenueGraph, destination: str, camera: CameraModel, *,
               mode: str = "fused", start: object | None = None, guidance: GuidanceConfig | None = None,
               matching: MapMatchConfig | None = None, tracker_config: object | None = None) -> Navigator:
        """A navigator with the fused tracker (``mode`` "fused" or "pdr") towards ``destination``.

        Raises:
            UsageError: unknown destination (the message lists the destinations).
        """
        from runtime.fusion.pipeline import TrackingPipeline  # the tracker pulls in vision and OpenCV

        engine = GuidanceEngine(graph, destination, guidance)
        matcher = MapMatcher(graph, matching)
        pipeline = TrackingPipeline(venue, graph, camera, mode=mode, config=tracker_config,
                                    tape_reference=matcher.tape_reference, start=start)
        return cls(pipeline, matcher, engine, uses_camera=mode != "pdr")

    @property
    def events(self) -> list[GuidanceEvent]:
        """Every event the engine emitted."""
        return self.engine.events

    def feed(self, item: ImuSample | FrameSample) -> list[GuidanceEvent]:
        """Process one sensor item; the guidance events due now (often none)."""
        pose = self.pipeline.process(item)
        if isinstance(item, FrameSample):
            self.frames += 1
            vision = getattr(self.pipeline, "last_vision", None)
            if vision is not None and self.uses_camera:
                self._tape_visible = bool(vision.tape.visible)
                self._pending_fixes.extend(getattr(vision, "fixes", ()) or ())
                junction = getattr(vision, "junction", None)
                if junction is not None:  # kept until a pose is used (poses are thinned)
                    self._junction = junction
        if pose is None:
            return []  # marker fixes wait for the next pose
        if 0.0 <= pose.t_s - self._last_t_s < POSE_PERIOD_S - POSE_SLACK_S:
            return []  # marker fixes and junctions wait for the next pose
        self._last_t_s = pose.t_s
        fixes, self._pending_fixes = tuple(self._pending_fixes), []
        match = self.matcher.update(pose, self._tape_visible)
        self.track.append(NavRecord(pose, match, self._tape_visible))
        junction, self._junction = self._junction, None
        return self.engine.update(pose, match, self._tape_visible, fixes, junction)

    def run(self, items: Iterable[ImuSample | FrameSample]) -> Iterator[GuidanceEvent]:
        """Feed every item; yields the events as they happen."""
        for item in items:
            yield from self.feed(item)
