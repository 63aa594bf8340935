"""Guidance across levels: one-floor navigators leg by leg, and the level changed only on evidence.

A :class:`LevelNavigator` plans the route across levels (:class:`~runtime.venue.levelroute.LevelRouter`,
the person's profile), then runs the one-floor :class:`~runtime.nav.navigator.Navigator` on the
first level's view, guiding to the connector's door (a point of interest made for it, named as
spoken: "the lift"). Its arrival there is not said as an arrival: what to do at the connector is
(:func:`runtime.guidance.floors.connector_texts`: call the lift, the floor button, the steps and
the handrail, how to leave), then "Position uncertain" until the level is known.

In between, nothing is guided: the tracker does not know the floor. The level is confirmed only by
evidence:

- a marker: the first venue marker read (markers are unique across the venue, so a marker names
  its level; a vision stage that knows every level's markers looks at each frame meanwhile); the
  walk goes on from the marker's pose;
- the barometer, when the recording has one (``pressure.csv``): the height change since the
  connector's door (the median of the readings of the last ``BARO_BASE_S`` there) within
  ``BARO_TOL_M`` of another level's height difference, steady (spread under ``BARO_STEADY_M``
  over ``BARO_STEADY_S``: the medians of its three thirds); the walk goes on from the connector's node on that level.

A level that is not the one planned (the wrong button) is said and the route re-planned from there;
a marker of the start level read within ``STILL_AT_DOOR_M`` of the door says nothing (the walker is
still waiting there), one farther away means the connector was not taken: "You are still on ...",
and a new route from there.
Then "You are on level 1, First floor." and the next leg's navigator takes over. While the level
is not confirmed "Position uncertain." is repeated every ``UNCERTAIN_REPEAT_S``.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Iterable, Iterator

from runtime.guidance.floors import connector_texts, next_bearing
from runtime.nav.session import StartPose, start_from_place
from runtime.recording.pressure import height_change_m
from runtime.values import FrameSample, GuidanceEvent, ImuSample, PressureSample
from runtime.venue.graph import VenueGraph
from runtime.venue.levelroute import ConnectorLeg, FloorLeg, LevelRoute, LevelRouter
from runtime.venue.levels import level_phrase, on_level
from runtime.venue.model import Poi, Venue

__all__ = ["LevelNavigator", "BARO_TOL_M", "UNCERTAIN_TEXT"]

BARO_BASE_S = 3.0  # [s] readings before the connector that make its baseline
BARO_TOL_M = 0.8  # [m] a level's height difference is matched within this
BARO_STEADY_S = 3.0  # [s] the height must hold this long (climbing stairs at 0.1 m/s fails it) ...
BARO_STEADY_M = 0.3  # [m] ... within this spread
TAPE_FRAMES = 3  # frames seeing the tape after a barometer confirmation before the next floor's guidance starts
UNCERTAIN_REPEAT_S = 20.0  # [s]
STILL_AT_DOOR_M = 3.0  # [m] a marker of the start level this close to the connector's door: not taken yet
UNCERTAIN_TEXT = "Position uncertain: the floor is not confirmed yet."


def _connector_poi(view: Venue, graph: VenueGraph, leg: ConnectorLeg) -> Poi:
    """A destination at the connector's door on its level (the tape ends there)."""
    pos = graph.resolve(leg.enter)
    return Poi(f"{leg.connector.id}@{leg.enter}", leg.connector.spoken_name, pos.x_m, pos.y_m, "",
               pos.edge_id, pos.offset_m, "ahead", 1.5, "connector", True, "", view.nodes[0].level if view.nodes else "")


class LevelNavigator:
    """Guides a walk whose route changes level (see the module doc).

    Attributes:
        route: the plan (re-planned after an unexpected level); level: the level confirmed, "" while
        uncertain; events: every event so far; confirmations: (t_s, level, "marker"/"barometer").
    """

    def __init__(self, venue: Venue, start: str, destination: str, camera: object, *, profile: str = "shortest",
                 mode: str = "fused", guidance: object | None = None, tracker_config: object | None = None) -> None:
        self.venue = venue
        self.router = LevelRouter(venue)
        self.destination = destination
        self.profile = profile
        self.camera = camera
        self.mode = mode
        self.guidance = guidance
        self.tracker_config = tracker_config
        self.route: LevelRoute = self.router.route(start, destination, profile)
        self.events: list[GuidanceEvent] = []
        self.confirmations: list[tuple[float, str, str]] = []
        self.level = self.route.floors[0].level
        self._legs = list(self.route.legs)
        self._nav = None
        self._connector: ConnectorLeg | None = None
        self._evidence_vision = None
        self._pressure: deque[PressureSample] = deque()
        self._baseline_hpa: float | None = None
        self._uncertain_t = -math.inf
        self._last_t = 0.0
        self._waiting: tuple[FloorLeg, StartPose] | None = None  # the next leg, until the tape is seen
        self._tape_frames = 0
        self._start_leg(self._legs.pop(0), start_place=start)

    # ------------------------------------------------------------------ legs

    def _start_leg(self, leg: FloorLeg, *, start_place: str | None = None, pose: StartPose | None = None) -> None:
        from runtime.nav.navigator import Navigator

        view = on_level(self.venue, leg.level)
        nxt = self._legs[0] if self._legs else None
        if isinstance(nxt, ConnectorLeg):
            graph0 = VenueGraph(view)
            poi = _connector_poi(view, graph0, nxt)
            view = dataclasses.replace(view, pois=view.pois + (poi,))
            target = poi.id
        else:
            target = self.destination
        graph = VenueGraph(view)
        if pose is None:
            pose = start_from_place(graph, start_place, target)
        self._nav = Navigator.create(view, graph, target, self.camera, mode=self.mode, start=pose,
                                     guidance=self.guidance, tracker_config=self.tracker_config, keep_track=None)
        self.level = leg.level

    def _arrived_at_connector(self, ev: GuidanceEvent) -> list[GuidanceEvent]:
        leg = self._legs.pop(0)
        assert isinstance(leg, ConnectorLeg)
        self._connector = leg
        self._nav = None
        self.level = ""
        out = [GuidanceEvent(ev.t_s, "connector", text, ev.haptic if i == 0 else (), ev.residual_m, ev.edge,
                             ev.offset_m, ev.pose, "arrive" if i == 0 else "",
                             {"connector": leg.connector.id, "to_level": leg.to_level})
               for i, text in enumerate(connector_texts(self.venue, leg, next_bearing(self.router, [leg, *self._legs], 0)))]
        out.append(self._uncertain(ev.t_s))
        recent = [s.hpa for s in self._pressure if s.t_s >= ev.t_s - BARO_BASE_S]
        self._baseline_hpa = _median(recent) if recent else None
        if self.mode != "pdr":
            from runtime.vision.pipeline import VisionPipeline

            self._evidence_vision = VisionPipeline(self.camera, self.venue, markers=True)  # every level's markers
        return out

    def _uncertain(self, t_s: float) -> GuidanceEvent:
        self._uncertain_t = t_s
        return GuidanceEvent(t_s, "uncertain", UNCERTAIN_TEXT, earcon="alert", extra={"level": ""})

    def _confirm(self, t_s: float, level: str, how: str, pose: StartPose | None) -> list[GuidanceEvent]:
        """The level is known: say it and guide on from ``pose`` (None: the connector's node there)."""
        leg = self._connector
        assert leg is not None
        if level == leg.from_level and pose is not None:
            door = self.venue.node(leg.enter)
            if math.hypot(pose.x_m - door.x_m, pose.y_m - door.y_m) <= STILL_AT_DOOR_M:
                return []  # a marker by the door it has not gone through yet: still waiting, nothing to say
        self.confirmations.append((t_s, level, how))
        still = level == leg.from_level
        out = [GuidanceEvent(t_s, "level", f"You are {'still ' if still else ''}on {level_phrase(self.venue.level(level))}.",
                             earcon="info", extra={"level": level, "by": how})]
        node = next((n for n in leg.connector.nodes if self.venue.node(n).level == level), None)
        if level == leg.to_level and self._legs and isinstance(self._legs[0], FloorLeg):
            place = node
        else:  # another level than planned (or back where it started): plan again from there
            start = node if pose is None else self.router.graph(level).nearest(pose.x_m, pose.y_m)
            self.route = self.router.route(start, self.destination, self.profile, start_level=level)
            self._legs = list(self.route.legs)
            if pose is None and node is not None:
                place = node
            else:
                place = None
            out.append(GuidanceEvent(t_s, "reroute", "New route from here." if still else
                                     "This is not the floor planned. New route from here.", extra={"level": level}))
        self._connector = None
        self.level = level
        leg_next = self._legs.pop(0)
        assert isinstance(leg_next, FloorLeg)
        if pose is None:
            graph = self.router.graph(level)
            p = start_from_place(graph, place, None)
            route = leg_next.route
            heading = graph.route_point(route, 0.0).bearing_rad if route.length_m > 0 else p.heading_rad
            pose = StartPose(t_s, p.x_m, p.y_m, heading)
            if self._evidence_vision is not None:  # the floor is known, the place not yet: wait for the tape
                self._waiting = (leg_next, pose)
                self._tape_frames = 0
                return out
        self._evidence_vision = None
        self._start_leg(leg_next, pose=dataclasses.replace(pose, t_s=t_s))
        return out

    # ------------------------------------------------------------------ evidence

    def _barometer(self, t_s: float) -> str | None:
        leg = self._connector
        if leg is None or self._baseline_hpa is None:
            return None
        window = [s.hpa for s in self._pressure if s.t_s >= t_s - BARO_STEADY_S]
        if len(window) < 3 or self._pressure[0].t_s > t_s - BARO_STEADY_S:
            return None
        thirds = [[height_change_m(self._baseline_hpa, s.hpa) for s in self._pressure
                   if t_s - BARO_STEADY_S * (3 - k) / 3.0 <= s.t_s < t_s - BARO_STEADY_S * (2 - k) / 3.0 + 1e-9]
                  for k in range(3)]
        if any(not part for part in thirds):
            return None
        medians = [_median(part) for part in thirds]  # (the median of each third: a reading's noise cancels)
        if max(medians) - min(medians) > BARO_STEADY_M:
            return None
        dh = _median(medians)
        here = self.venue.level(leg.from_level)
        served = [self.venue.level(self.venue.node(n).level) for n in leg.connector.nodes]  # where it can lead
        best = min(served, key=lambda lv: abs(lv.height_m - here.height_m - dh))
        if best.id != leg.from_level and abs(best.height_m - here.height_m - dh) <= BARO_TOL_M:
            return best.id
        return None

    # ------------------------------------------------------------------ feed

    def feed(self, item: ImuSample | FrameSample | PressureSample) -> list[GuidanceEvent]:
        """One sensor item (a barometer reading too); the events due now."""
        t = item.t_s
        self._last_t = t
        if isinstance(item, PressureSample):
            self._pressure.append(item)
            while self._pressure and self._pressure[0].t_s < t - max(BARO_BASE_S, BARO_STEADY_S) - 1.0:
                self._pressure.popleft()
            out = []
            if self._connector is not None:
                level = self._barometer(t)
                if level is not None:
                    out = self._confirm(t, level, "barometer", None)
            self.events.extend(out)
            return out
        out: list[GuidanceEvent] = []
        if self._nav is not None:
            for ev in self._nav.feed(item):
                if ev.kind == "arrival" and self._legs and isinstance(self._legs[0], ConnectorLeg):
                    out.extend(self._arrived_at_connector(ev))
                    break
                out.append(dataclasses.replace(ev, extra={**ev.extra, "level": self.level}))
        elif self._waiting is not None:  # the floor confirmed by the barometer: guidance starts on the tape
            if isinstance(item, FrameSample):
                vis = self._evidence_vision.process(item)
                fix = vis.fixes[0] if vis.fixes else None
                self._tape_frames = self._tape_frames + 1 if (vis.tape.visible and vis.tape_fresh) else (
                    self._tape_frames if not vis.tape_fresh else 0)
                if fix is not None or self._tape_frames >= TAPE_FRAMES:
                    leg, pose = self._waiting
                    if fix is not None and self.venue.landmark(fix.landmark_id).level == self.level:
                        pose = StartPose(t, fix.x_m, fix.y_m, fix.heading_rad)
                    self._waiting, self._evidence_vision = None, None
                    self._start_leg(leg, pose=dataclasses.replace(pose, t_s=t))
        elif self._connector is not None:
            if isinstance(item, FrameSample) and self._evidence_vision is not None:
                vis = self._evidence_vision.process(item)
                fix = vis.fixes[0] if vis.fixes else None
                if fix is not None:
                    level = self.venue.landmark(fix.landmark_id).level
                    out.extend(self._confirm(t, level, "marker", StartPose(t, fix.x_m, fix.y_m, fix.heading_rad)))
            if self._connector is not None and t - self._uncertain_t >= UNCERTAIN_REPEAT_S:
                out.append(self._uncertain(t))
        self.events.extend(out)
        return out

    def run(self, items: Iterable[ImuSample | FrameSample | PressureSample]) -> Iterator[GuidanceEvent]:
        """Feed every item (merged in time order by the caller); yields the events as they happen."""
        for item in items:
            yield from self.feed(item)

    @property
    def arrived(self) -> bool:
        """True once the final destination's arrival was said."""
        return (any(e.kind == "arrival" for e in self.events) and not self._legs and self._connector is None
                and self._waiting is None)


def _median(values: list[float]) -> float:
    s = sorted(values)
    n = len(s)
    return s[n // 2] if n % 2 else 0.5 * (s[n // 2 - 1] + s[n // 2])
