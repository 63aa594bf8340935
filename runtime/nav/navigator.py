"""The navigator: sensor items in, guidance events out (tracker -> map matcher -> guidance engine).

One :class:`Navigator` per walk. :meth:`Navigator.feed` takes the recording's or simulator's
time-ordered items (``ImuSample`` / ``FrameSample``), runs the fused tracker
(``runtime.fusion.pipeline.TrackingPipeline``), matches every new pose onto the tape
(:class:`~runtime.mapmatch.MapMatcher`, which also feeds the matched tape back to the tracker
through ``tape_reference``), and hands pose + match + tape visibility + marker fixes to the
:class:`~runtime.guidance.engine.GuidanceEngine`. Every used pose with its match is recorded in
:attr:`Navigator.track` for the accuracy summary and the plot.

The track is a bounded history: a phone app navigates for hours and must not keep one record per
pose for ever (at 10 Hz that is 36,000 records an hour). Once it holds ``keep_track +
TRACK_TRIM_RECORDS`` records the oldest are dropped down to ``keep_track`` (default
``TRACK_KEEP_RECORDS``, the last five minutes of poses), and :attr:`Navigator.track_dropped`
counts them, so a caller can tell a whole walk from its tail. Dropping in batches keeps the cost
amortised (one list move per ``TRACK_TRIM_RECORDS`` poses) while ``track`` stays a plain list
(slices, indices). Offline evaluation of a whole recording (accuracy over every pose, a plot of
the whole track) passes ``keep_track=None``, which keeps everything.

Poses are thinned to at most one per ``POSE_PERIOD_S`` (the tracker gives one per camera frame
and one per step): map matching and guidance run at up to 10 Hz, the rate of the tracker's tape
updates and of the vision stage's tape detector (:mod:`runtime.vision.rates`); that halves their
cost on a 20 Hz camera, and a spoken prompt is not late by a tenth of a second. Tape visibility comes from the last frame the vision stage processed, with the last
tape offset the camera measured (the only source of a spoken off-tape distance); in ``pdr`` mode
(no camera used) the matcher takes the tape as in view and the guidance is told there is no
camera: no tape vibration, no off-tape prompts.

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
from runtime.errors import UsageError
from runtime.guidance.config import GuidanceConfig
from runtime.guidance.engine import GuidanceEngine
from runtime.mapmatch import MapMatchConfig, MapMatcher
from runtime.values import FrameSample, GuidanceEvent, ImuSample, MapMatch, Pose
from runtime.venue.graph import VenueGraph
from runtime.venue.model import Venue

__all__ = ["POSE_PERIOD_S", "TRACK_KEEP_RECORDS", "TRACK_TRIM_RECORDS", "NavRecord", "Navigator", "PoseSource"]

POSE_PERIOD_S = 0.1  # [s] map matching and guidance run at up to 10 Hz
POSE_SLACK_S = 0.01  # [s] frame-time jitter tolerated (a 10 Hz beat on a 20 Hz camera stays every 2nd frame)
TAPE_FRESH_S = 1.0  # [s] "where am I" tells what the camera sees only from a frame at most this old (walk time)
TRACK_KEEP_RECORDS = 3000  # [records] Navigator.track kept by default: 5 min of poses at 10 Hz (~3.5 MB)
TRACK_TRIM_RECORDS = 500  # [records] dropped at once beyond the kept ones (50 s of poses)


class PoseSource(Protocol):
    """What the navigator needs of the tracker (``TrackingPipeline`` satisfies it).

    A source may also have ``advance(item) -> t_s | None`` (``process`` without building the pose)
    and ``pose()`` (the pose ``process`` would have returned, up to the next item); the navigator
    then builds only the poses it keeps (one per ``POSE_PERIOD_S``).
    """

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
        track: one :class:`NavRecord` per used pose, oldest first: the last ``keep_track`` or
        more (all of them when ``keep_track`` is None); track_dropped: records dropped from its
        start so far. events: every guidance event so far. frames: number of camera frames seen.
    """

    def __init__(self, pipeline: PoseSource, matcher: MapMatcher, engine: GuidanceEngine,
                 uses_camera: bool = True, keep_track: int | None = TRACK_KEEP_RECORDS) -> None:
        if keep_track is not None and keep_track < 1:
            raise UsageError(f"keep_track must be at least 1 record, not {keep_track}", where="Navigator",
                             hint="pass None to keep every record")
        self.pipeline = pipeline
        self.matcher = matcher
        self.engine = engine
        self.uses_camera = uses_camera
        self.keep_track = keep_track
        self.track: list[NavRecord] = []
        self.track_dropped = 0
        self.frames = 0
        self._earlier_events: list[GuidanceEvent] = []
        self.destination_changes = 0  # applied by run() from a recording's controls
        self._tape_visible = True
        self._tape_seen = None
        self._frame_t_s = -float("inf")  # walk time of the last frame the camera stage looked at
        self._item_t_s = -float("inf")  # walk time of the last item fed
        self._pending_fixes: list = []
        self._junction = None
        self._last_t_s = -float("inf")
        self._lazy = callable(getattr(pipeline, "advance", None))  # (looked up per item: stays instrumentable)

    @classmethod
    def create(cls, venue: Venue, graph: VenueGraph, destination: str, camera: CameraModel, *,
               mode: str = "fused", start: object | None = None, guidance: GuidanceConfig | None = None,
               matching: MapMatchConfig | None = None, tracker_config: object | None = None,
               keep_track: int | None = TRACK_KEEP_RECORDS, vision: object | None = None,
               language: str | None = None) -> Navigator:
        """A navigator with the fused tracker (``mode`` "fused" or "pdr") towards ``destination``.

        ``keep_track``: records of :attr:`track` kept (None: every one, for offline evaluation).
        ``vision``: a ready vision stage for the tracker (default: it builds its own on the first frame).
        ``language``: the language spoken (default: the venue's ``language``).

        Raises:
            UsageError: unknown destination (the message lists the destinations); keep_track < 1.
        """
        from runtime.fusion.pipeline import (
            TrackingPipeline,  # the tracker pulls in vision and OpenCV
        )

        engine = GuidanceEngine(graph, destination, guidance, language)
        matcher = MapMatcher(graph, matching)
        pipeline = TrackingPipeline(venue, graph, camera, mode=mode, config=tracker_config,
                                    tape_reference=matcher.tape_reference, start=start, vision=vision)
        return cls(pipeline, matcher, engine, uses_camera=mode != "pdr", keep_track=keep_track)

    @property
    def events(self) -> list[GuidanceEvent]:
        """Every event the guidance emitted, those towards earlier destinations of the walk first."""
        return self._earlier_events + self.engine.events if self._earlier_events else self.engine.events

    def change_destination(self, destination: str, graph: VenueGraph | None = None) -> str:
        """Guide to another POI (id or name) from here on; the tracker and the map matcher keep their state.

        A new guidance engine takes over (same graph and guidance settings): it plans its route from the
        next map-matched pose and says so ("Route to ..."). The events said so far stay in :attr:`events`.
        Returns the POI id. ``graph``: the same tape with other points of interest (a walk across
        levels adds the door of the connector it now heads for); default the engine's own.

        Raises:
            UsageError: no such POI (the message lists the destinations).
        """
        engine = GuidanceEngine(graph or self.engine.graph, destination, self.engine.config, self.engine.language)
        self._earlier_events = self._earlier_events + self.engine.events
        self.engine = engine
        return engine.destination.id

    def repeat_last(self, t_s: float) -> GuidanceEvent | None:
        """The last spoken instruction again (kind ``repeat``); right after a destination change,
        before the next pose plans the new route, that the route is being planned (the old route's
        last words would be stale, and silence would leave the visitor waiting)."""
        ev = self.engine.repeat_last(t_s, kind=None)
        if ev is None and self._planning():
            from runtime.guidance import phrases

            ev = GuidanceEvent(t_s=t_s, kind="repeat", earcon="info",
                               text=phrases.where_planning_text(self.engine.destination.name, self.engine.language))
        return ev

    def _planning(self) -> bool:
        """A destination chosen (or changed), its route not planned yet, the position known."""
        return (self.engine.tracker is None and not self.engine.arrived and bool(self.track)
                and self.track[-1].match is not None)

    def where_text(self) -> str:
        """What "where am I" says now (:meth:`GuidanceEngine.where_text`); right after a destination
        change, before the next pose plans its route, that the route is being planned (the position
        is known: "not known yet" would be false), after what the camera sees, as every answer starts."""
        from runtime.guidance import phrases

        if self._planning():
            lang = self.engine.language
            tape = phrases.where_tape_text(self.tape_visible_now(), lang)
            return " ".join(p for p in (tape, phrases.where_planning_text(self.engine.destination.name, lang)) if p)
        return self.engine.where_text(tape_visible=self.tape_visible_now())

    def tape_visible_now(self) -> bool | None:
        """Whether the camera's latest frame showed the tape; None when that is not known: no camera
        (PDR only), no frame yet, or the latest frame more than ``TAPE_FRESH_S`` of walk time older
        than the latest sensor item (the phone stopped sending pictures: nothing is claimed)."""
        if not self.uses_camera or self._item_t_s - self._frame_t_s > TAPE_FRESH_S:
            return None
        return self._tape_visible

    def feed(self, item: ImuSample | FrameSample) -> list[GuidanceEvent]:
        """Process one sensor item; the guidance events due now (often none)."""
        pose = None
        if self._lazy:  # the pose is built only if it is used (see PoseSource)
            t_s = self.pipeline.advance(item)
        else:
            pose = self.pipeline.process(item)
            t_s = None if pose is None else pose.t_s
        self._item_t_s = max(self._item_t_s, item.t_s)
        if isinstance(item, FrameSample):
            self.frames += 1
            vision = getattr(self.pipeline, "last_vision", None)
            if vision is not None and self.uses_camera:
                self._tape_visible = bool(vision.tape.visible)
                self._frame_t_s = item.t_s
                if vision.tape.visible:  # the last measured offset, kept across thinned poses
                    self._tape_seen = vision.tape
                self._pending_fixes.extend(getattr(vision, "fixes", ()) or ())
                junction = getattr(vision, "junction", None)
                if junction is not None:  # kept until a pose is used (poses are thinned)
                    self._junction = junction
        if t_s is None:
            return []  # marker fixes wait for the next pose
        if 0.0 <= t_s - self._last_t_s < POSE_PERIOD_S - POSE_SLACK_S:
            return []  # marker fixes and junctions wait for the next pose
        if pose is None:
            pose = self.pipeline.pose()
        self._last_t_s = pose.t_s
        fixes, self._pending_fixes = tuple(self._pending_fixes), []
        match = self.matcher.update(pose, self._tape_visible)
        self._record(NavRecord(pose, match, self._tape_visible))
        junction, self._junction = self._junction, None
        events = self.engine.update(pose, match, self._tape_visible if self.uses_camera else None, fixes, junction,
                                    tape=self._tape_seen)
        orientation = getattr(self.pipeline, "orientation_estimate", None)  # a stand-in tracker may have none
        if orientation is not None:
            events = events + self.engine.device_hint(pose, orientation)  # "Hold the phone upright" when due
        return events

    def _record(self, rec: NavRecord) -> None:
        """Append to the track; drop its oldest records in a batch once it is over the bound."""
        self.track.append(rec)
        keep = self.keep_track
        if keep is not None and len(self.track) >= keep + TRACK_TRIM_RECORDS:
            n = len(self.track) - keep
            del self.track[:n]
            self.track_dropped += n

    def run(self, items: Iterable[ImuSample | FrameSample], controls: Iterable[object] = ()) -> Iterator[GuidanceEvent]:
        """Feed every item; yields the events as they happen.

        ``controls``: a recorded live walk's controls (:class:`runtime.recording.RecordedControl`,
        in order), each applied where it happened in the stream: before the first item after its
        position (a destination change: :meth:`change_destination`; other actions are not replayed).
        """
        pending = [c for c in controls if getattr(c, "action", "") == "destination"][::-1]
        for item in items:
            if pending:
                key = (item.t_s, 1 if isinstance(item, FrameSample) else 0)
                while pending and pending[-1].key < key:
                    self.change_destination(pending.pop().value)
                    self.destination_changes += 1
            yield from self.feed(item)
        while pending:  # after the last item: no event follows, the destination still changes
            self.change_destination(pending.pop().value)
            self.destination_changes += 1
