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
import statistics
from collections import deque
from collections.abc import Iterable, Iterator

from runtime.guidance.engine import find_poi
from runtime.guidance.floors import (approach_text, connector_name, connector_texts, inside_lift_lead, next_bearing,
                                     no_route_text, spoken_connector)
from runtime.guidance.i18n import N_, tr
from runtime.guidance.uncertainty import ABOUT_SIGMA_M, Z_BEFORE, p_between
from runtime.nav.session import StartPose, start_from_place
from runtime.recording.pressure import height_change_m
from runtime.values import FrameSample, GuidanceEvent, ImuSample, PressureSample
from runtime.venue.graph import VenueGraph
from runtime.venue.levelroute import ConnectorLeg, FloorLeg, LevelRoute, LevelRouter, NoRoute, check_profile
from runtime.venue.i18n import localize
from runtime.venue.levels import level_phrase, on_level
from runtime.venue.model import Connector, Poi, Venue

__all__ = ["LevelNavigator", "BARO_TOL_M", "UNCERTAIN_TEXT", "LOCATING_TEXT"]

BARO_BASE_S = 3.0  # [s] readings before the connector that make its baseline
BARO_TOL_M = 0.8  # [m] a level's height difference is matched within this
BARO_STEADY_S = 3.0  # [s] the height must hold this long (climbing stairs at 0.1 m/s fails it) ...
BARO_STEADY_M = 0.3  # [m] ... within this spread
TAPE_FRAMES = 3  # frames seeing the tape after a barometer confirmation before the next floor's guidance starts
UNCERTAIN_REPEAT_S = 20.0  # [s]
STILL_AT_DOOR_M = 3.0  # [m] a marker of the start level this close to the connector's door: not taken yet
# (English; said in the walk's language)
UNCERTAIN_TEXT = N_("Position uncertain: the floor is not confirmed yet.")
LOCATING_TEXT = N_("Your position is not known yet. Keep following the tape to a floor marker.")
STILL_STD_MPS2 = 0.15  # [m/s^2] the phone still: its specific force's magnitude varies less than this
RIDE_LP_S = 1.0  # [s] the vertical acceleration is averaged over this long (a step's swing cancels)
RIDE_ACCEL_MPS2 = 0.25  # [m/s^2] a lift starting or braking: the averaged vertical acceleration beyond this ...
RIDE_QUIET_MPS2 = 0.1  # [m/s^2] ... and after braking, back under this for RIDE_END_S: the ride has ended
RIDE_END_S = 0.3  # [s]
RIDE_BARO_M = 0.5  # [m] a height change this large since the door: the ride has started
INSIDE_TURN_RAD = math.radians(90.0)  # turning this much after the wait: the rider is (likely) in the car
INSIDE_AFTER_S = 10.0  # [s] after the lift's expected wait, its inside text is said anyway ("Once inside")


class _LiftRide:
    """What the phone's IMU and barometer tell of a lift ride, from the door on.

    Gravity is the mean specific force over a still stretch (the spread of its magnitude under
    ``STILL_STD_MPS2`` for ``RIDE_LP_S``) ending ``RIDE_LP_S`` ago, updated until the ride starts
    (a mean over walking is not gravity: it read 0.16 m/s^2 short and no ride ended). The
    acceleration along it, averaged over ``RIDE_LP_S`` (a step's swing cancels, a lift's push does
    not): beyond ``RIDE_ACCEL_MPS2`` the ride has started; the opposite sign (braking) and then
    quiet for ``RIDE_END_S``: it has ended. A height change of ``RIDE_BARO_M`` also says it
    started. The yaw turned about gravity since the door says the rider probably stepped in and
    turned (evidence, not proof: the inside text is worded "Once inside").
    """

    def __init__(self, t0: float) -> None:
        self.t0 = t0
        self._raw: deque[tuple[float, float, float, float]] = deque()
        self._up: tuple[float, float, float] | None = None
        self._g_norm = 0.0
        self.started_t: float | None = None
        self.ended_t: float | None = None
        self._sign = 0.0
        self._braked = False
        self._quiet_since: float | None = None
        self.yaw_rad = 0.0
        self._last_t: float | None = None

    def _gravity(self, t_s: float) -> None:
        seg = [r for r in self._raw if t_s - 2.0 * RIDE_LP_S <= r[0] < t_s - RIDE_LP_S]
        if len(seg) < 10 or seg[-1][0] - seg[0][0] < 0.8 * RIDE_LP_S:
            return
        norms = [math.sqrt(r[1] ** 2 + r[2] ** 2 + r[3] ** 2) for r in seg]
        mean_n = sum(norms) / len(norms)
        if math.sqrt(sum((x - mean_n) ** 2 for x in norms) / len(norms)) > STILL_STD_MPS2:
            return
        m = [sum(r[i] for r in seg) / len(seg) for i in (1, 2, 3)]
        self._g_norm = math.sqrt(sum(c * c for c in m))
        if self._g_norm > 0:
            self._up = (m[0] / self._g_norm, m[1] / self._g_norm, m[2] / self._g_norm)

    def imu(self, s: ImuSample) -> None:
        dt = 0.0 if self._last_t is None else max(s.t_s - self._last_t, 0.0)
        self._last_t = s.t_s
        self._raw.append((s.t_s, s.ax, s.ay, s.az))
        while self._raw and self._raw[0][0] < s.t_s - 2.0 * RIDE_LP_S:
            self._raw.popleft()
        if self.started_t is None:
            self._gravity(s.t_s)
        up = self._up
        if up is None or self.ended_t is not None:
            return
        self.yaw_rad += (s.gx * up[0] + s.gy * up[1] + s.gz * up[2]) * dt
        win = [r for r in self._raw if r[0] >= s.t_s - RIDE_LP_S]
        if win[-1][0] - win[0][0] < 0.8 * RIDE_LP_S:
            return
        lp = sum(r[1] * up[0] + r[2] * up[1] + r[3] * up[2] for r in win) / len(win) - self._g_norm
        if self.started_t is None:
            if abs(lp) > RIDE_ACCEL_MPS2:
                self.started_t, self._sign = s.t_s, math.copysign(1.0, lp)
            return
        if not self._braked:
            self._braked = lp * self._sign < -RIDE_ACCEL_MPS2
            return
        if abs(lp) < RIDE_QUIET_MPS2:
            self._quiet_since = s.t_s if self._quiet_since is None else self._quiet_since
            if s.t_s - self._quiet_since >= RIDE_END_S:
                self.ended_t = s.t_s
        else:
            self._quiet_since = None

    def height(self, t_s: float, dh_m: float) -> None:
        if self.started_t is None and abs(dh_m) >= RIDE_BARO_M:
            self.started_t = t_s


def spoken_leg(spoken: Venue, leg: ConnectorLeg) -> ConnectorLeg:
    """``leg`` with its connector as the localized venue ``spoken`` has it (its name in the walk's language)."""
    return dataclasses.replace(leg, connector=spoken_connector(spoken, leg.connector))


def _connector_poi(view: Venue, graph: VenueGraph, leg: ConnectorLeg, lang: str = "en") -> Poi:
    """A destination at the connector's door on its level (the tape ends there), named in ``lang``."""
    pos = graph.resolve(leg.enter)
    return Poi(f"{leg.connector.id}@{leg.enter}", connector_name(leg.connector, lang), pos.x_m, pos.y_m, "",
               pos.edge_id, pos.offset_m, "ahead", 1.5, "connector", True, "", view.nodes[0].level if view.nodes else "")


class LevelNavigator:
    """Guides a walk whose route changes level (see the module doc).

    ``start`` None (the live server, a visitor who did not scan a place): the position and the
    level are unknown until the first marker is read; "Your position is not known yet" until then,
    and the route is planned from that marker.

    Attributes:
        route: the plan (re-planned after an unexpected level; None while the start is unknown);
        level: the level confirmed, "" while uncertain; events: every event so far; confirmations:
        (t_s, level, "marker"/"barometer"); no_route: the sentence said when no route meets the
        profile from where the walker was found ("" otherwise).

    Raises:
        NoRoute: no route from ``start`` under ``profile`` (the message says why).
    """

    def __init__(self, venue: Venue, start: str | None, destination: str, camera: object, *,
                 profile: str = "shortest", mode: str = "fused", guidance: object | None = None,
                 tracker_config: object | None = None, keep_track: int | None = None,
                 language: str | None = None) -> None:
        self.venue = venue
        self.router = LevelRouter(venue)
        self.destination = find_poi(venue, destination).id
        self.profile = profile
        self.camera = camera
        self.mode = mode
        self.guidance = guidance
        self.tracker_config = tracker_config
        self.keep_track = keep_track
        self.language = language
        self._lang = language or venue.language  # what the walk is spoken in
        self._t = tr(self._lang)
        self._spoken = localize(venue, self._lang)  # the venue's names in that language
        check_profile(profile)
        self.route: LevelRoute | None = self.router.route(start, self.destination, profile) if start else None
        self.events: list[GuidanceEvent] = []
        self.confirmations: list[tuple[float, str, str]] = []
        self.level = self.route.floors[0].level if self.route is not None else ""
        self._legs = list(self.route.legs) if self.route is not None else []
        self._nav = None
        self._connector: ConnectorLeg | None = None
        self._evidence_vision = None
        self._pressure: deque[PressureSample] = deque()
        self._baseline_hpa: float | None = None
        self._uncertain_t = -math.inf
        self._last_t = 0.0
        self._waiting: tuple[FloorLeg, StartPose] | None = None  # the next leg, until the tape is seen
        self._tape_frames = 0
        self._ride: _LiftRide | None = None
        self._lift_said: dict[str, list[str]] = {}  # the lift's texts not said yet: "inside", "leave"
        self._lift_ev: GuidanceEvent | None = None
        self._approach_told = False  # "In 5 metres, the lift." said on this leg
        self._pending: tuple[str, str] | None = None  # a destination change asked on a connector: (poi id, profile)
        self._locating = self.route is None  # the start unknown: waiting for a marker
        self._stuck: StartPose | None = None  # no route under the profile from here: where the walker was
        self.no_route = ""
        if self.route is None:
            self._uncertain_t = -math.inf
            if mode != "pdr":
                from runtime.vision.pipeline import VisionPipeline

                self._evidence_vision = VisionPipeline(camera, venue, markers=True)
        else:
            self._start_leg(self._legs.pop(0), start_place=start)

    def _name(self, poi_id: str) -> str:
        """A POI's name as spoken in the walk's language (the venue's text in it, else its default)."""
        return next((p.name for p in self._spoken.pois if p.id == poi_id), poi_id)

    def _connector_name(self, k: Connector) -> str:
        """A connector's name as spoken in the walk's language ("the lift", the venue's name for it)."""
        return connector_name(spoken_connector(self._spoken, k), self._lang)

    def _level_name(self, level_id: str) -> str:
        """A level as spoken in the walk's language ("level 1, First floor")."""
        return level_phrase(self._spoken.level(level_id), self._lang)

    # ------------------------------------------------------------------ legs

    def _floor_plan(self, level: str, nxt: FloorLeg | ConnectorLeg | None) -> tuple[Venue, VenueGraph, str]:
        """The plan a floor leg on ``level`` is walked on, its graph and the leg's target: the door of
        ``nxt`` (a POI added to the plan) when the next leg is a connector, else the destination."""
        view = on_level(self.venue, level)
        if not isinstance(nxt, ConnectorLeg):
            return view, VenueGraph(view), self.destination
        # (the door resolved on the router's graph of the level: the same plan before the POI is added)
        poi = _connector_poi(view, self.router.graph(level), spoken_leg(self._spoken, nxt), self._lang)
        view = dataclasses.replace(view, pois=view.pois + (poi,))
        return view, VenueGraph(view), poi.id

    def _start_leg(self, leg: FloorLeg, *, start_place: str | None = None, pose: StartPose | None = None) -> None:
        from runtime.nav.navigator import Navigator

        view, graph, target = self._floor_plan(leg.level, self._legs[0] if self._legs else None)
        if pose is None:
            pose = start_from_place(graph, start_place, target)
        self._nav = Navigator.create(view, graph, target, self.camera, mode=self.mode, start=pose,
                                     guidance=self.guidance, tracker_config=self.tracker_config,
                                     keep_track=self.keep_track, language=self.language)
        self._view = view
        self.level = leg.level
        self._leg = leg
        self._approach_told = False

    def _start_text(self, ev: GuidanceEvent) -> GuidanceEvent:
        """"Route to the lift, 10 metres." names the person's destination and its level too:
        "Route to Map room, on level 1, First floor: first the lift, 10 metres." (the engine's
        sentence, in the walk's language, is recognised and said again as a whole)."""
        nxt = self._legs[0] if self._legs else None
        if not isinstance(nxt, ConnectorLeg):
            return ev
        t = self._t
        cname = self._connector_name(nxt.connector)
        before, _, after = t.gettext("Route to {destination}, {distance}.").partition("{distance}")
        head, tail = before.format(destination=cname), after.format(destination=cname)
        if not ev.text.startswith(head) or tail not in ev.text[len(head):]:
            return ev
        distance, _, rest = ev.text[len(head):].partition(tail)
        last = next(lg for lg in reversed(self.route.legs) if isinstance(lg, FloorLeg))
        name = self._name(self.destination)
        if last.level != self.level:
            text = t.gettext("Route to {destination}, on {level}: first {connector}, {distance}.").format(
                destination=name, level=self._level_name(last.level), connector=cname,
                distance=distance)
        else:
            text = t.gettext("Route to {destination}, first {connector}, {distance}.").format(
                destination=name, connector=cname, distance=distance)
        return dataclasses.replace(ev, text=text + rest)

    def _approach(self) -> list[GuidanceEvent]:
        """"In 5 metres, the lift. The tape ends at its door.", once, timed and worded as a turn
        prompt (:meth:`~runtime.guidance.engine.GuidanceEngine._turns`): due within ``turn_far_m``
        plus 1.645 sigmas of the along-route position, "about" from ``ABOUT_SIGMA_M``, and only
        once the walker is surely past the junction before the door (else it waits; never said of
        the wrong tape end)."""
        nxt = self._legs[0] if self._legs else None
        eng = self._nav.engine if self._nav is not None else None
        if self._approach_told or not isinstance(nxt, ConnectorLeg) or eng is None or eng.tracker is None or eng.arrived:
            return []
        tr, cfg, sigma = eng.tracker, eng.config, eng._sigma_a
        remaining = tr.residual_m
        if remaining > cfg.turn_far_m + Z_BEFORE * sigma:
            return []
        before = [t.at_m for t in tr.route.turns if t.at_m < tr.route.length_m - 1e-6]
        gap = tr.route.length_m - before[-1] if before else math.inf
        if p_between(remaining, gap, sigma) < cfg.p_right_junction:
            return []  # not sure the next tape end is this one yet
        if remaining <= cfg.arrive_m:
            self._approach_told = True  # at the door already: the door's text comes now
            return []
        self._approach_told = True
        last = eng.events[-1] if eng.events else None
        text = approach_text(nxt, remaining, about=sigma >= ABOUT_SIGMA_M, lang=self._lang, venue=self._spoken)
        pose = last.pose if last is not None else (math.nan,) * 3
        return [GuidanceEvent(self._last_t, "approach", text, (), remaining, last.edge if last else "",
                              last.offset_m if last else math.nan, pose, "turn",
                              {"connector": nxt.connector.id, "level": self.level})]

    def _arrived_at_connector(self, ev: GuidanceEvent) -> list[GuidanceEvent]:
        leg = self._legs.pop(0)
        assert isinstance(leg, ConnectorLeg)
        self._connector = leg
        self._nav = None
        self.level = ""
        texts = connector_texts(self._spoken, leg, next_bearing(self.router, [leg, *self._legs], 0), lang=self._lang)
        self._ride, self._lift_said = None, {}
        if leg.connector.kind == "lift":
            # At the door only the call: what to do inside is said once the rider is (likely) in the
            # car, the way out when the ride has ended (_lift_progress): ~20 s of speech at once is
            # not held in memory, and "Inside the lift" at its door is not true yet.
            self._ride = _LiftRide(ev.t_s)
            self._lift_said = {"inside": texts[1:-1], "leave": texts[-1:]}
            self._lift_ev = ev
            texts = texts[:1]
        out = [GuidanceEvent(ev.t_s, "connector", text, ev.haptic if i == 0 else (), ev.residual_m, ev.edge,
                             ev.offset_m, ev.pose, "arrive" if i == 0 else "",
                             {"connector": leg.connector.id, "to_level": leg.to_level, "stage": "door"})
               for i, text in enumerate(texts)]
        out.append(self._uncertain(ev.t_s))
        recent = [s.hpa for s in self._pressure if s.t_s >= ev.t_s - BARO_BASE_S]
        self._baseline_hpa = statistics.median(recent) if recent else None
        if self.mode != "pdr":
            from runtime.vision.pipeline import VisionPipeline

            self._evidence_vision = VisionPipeline(self.camera, self.venue, markers=True)  # every level's markers
        return out

    def _uncertain(self, t_s: float) -> GuidanceEvent:
        self._uncertain_t = t_s
        return GuidanceEvent(t_s, "uncertain", self._t.gettext(UNCERTAIN_TEXT), earcon="alert", extra={"level": ""})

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
        pending = self._lift_pending(t_s, level, how)
        where = self._level_name(level)
        said = (self._t.gettext("You are still on {level}.") if still else self._t.gettext("You are on {level}.")).format(level=where)
        out = [GuidanceEvent(t_s, "level", said,
                             earcon="info", extra={"level": level, "by": how})] + pending
        node = next((n for n in leg.connector.nodes if self.venue.node(n).level == level), None)
        pending, self._pending = self._pending, None
        if pending is not None:  # a destination (or needs) changed on the way: planned from the new floor
            self.destination, self.profile = pending
        if level == leg.to_level and self._legs and isinstance(self._legs[0], FloorLeg) and pending is None:
            place = node
        else:  # another level than planned (or back where it started, or a new destination): plan again from there
            start = node if pose is None else self.router.graph(level).nearest(pose.x_m, pose.y_m)
            try:
                self.route = self.router.route(start, self.destination, self.profile, start_level=level)
            except NoRoute as err:
                self._connector, self.level = None, level
                return out + self._no_route(t_s, err, level, pose, node)
            self._legs = list(self.route.legs)
            if pose is None and node is not None:
                place = node
            else:
                place = None
            if still or level != leg.to_level:
                out.append(GuidanceEvent(t_s, "reroute", self._t.gettext("New route from here.") if still else
                                         self._t.gettext("This is not the floor planned. New route from here."),
                                         extra={"level": level}))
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

    def _lift_event(self, t_s: float, text: str, stage: str) -> GuidanceEvent:
        leg = self._connector
        return GuidanceEvent(t_s, "connector", text, (), math.nan, "", math.nan, self._lift_ev.pose if self._lift_ev else (math.nan,) * 3,
                             "info", {"connector": leg.connector.id, "to_level": leg.to_level, "stage": stage})

    def _lift_progress(self, t_s: float) -> list[GuidanceEvent]:
        """The lift's inside text once the rider is likely in the car (turned after the wait, the ride
        started, or the expected wait long over), the way out once the ride has ended."""
        ride, leg = self._ride, self._connector
        if ride is None or leg is None:
            return []
        out = []
        if "inside" in self._lift_said:
            late = t_s - ride.t0 >= leg.connector.wait_s + INSIDE_AFTER_S
            if ride.started_t is not None or abs(ride.yaw_rad) >= INSIDE_TURN_RAD or late:
                texts = self._lift_said.pop("inside")
                if ride.started_t is None:  # not known to be inside yet: say it as a condition
                    texts = [texts[0].replace(inside_lift_lead(self._lang), inside_lift_lead(self._lang, sure=False), 1)] + texts[1:]
                out += [self._lift_event(t_s, x, "inside") for x in texts]
        if "leave" in self._lift_said and "inside" not in self._lift_said and ride.ended_t is not None:
            out += [self._lift_event(t_s, x, "leave") for x in self._lift_said.pop("leave")]
        return out

    def _lift_pending(self, t_s: float, level: str, how: str) -> list[GuidanceEvent]:
        """At the level's confirmation: the way out not said yet, when it is still news (the
        barometer, the rider possibly still in the car, at the planned level); a marker read means
        the rider is out already, and another level makes it false."""
        said, self._lift_said, self._ride = self._lift_said, {}, None
        leg = self._connector
        if not said.get("leave") or how != "barometer" or leg is None or level != leg.to_level:
            return []
        return [self._lift_event(t_s, x, "leave") for x in said["leave"]]

    def _no_route(self, t_s: float, err: NoRoute, level: str, pose: StartPose | None, node: str | None) -> list[GuidanceEvent]:
        """No route under the profile from where the walker now is: said once, plainly; nothing is
        guided until the visitor chooses other needs or another destination (:meth:`change_destination`)."""
        self._nav, self._legs, self._evidence_vision, self._waiting = None, [], None, None
        if pose is None:
            p = self.venue.node(node) if node is not None else None
            pose = StartPose(t_s, p.x_m if p else math.nan, p.y_m if p else math.nan, 0.0)
        self._stuck = pose
        self.level = level
        self.no_route = no_route_text(self._spoken, err, self._name(self.destination), self.profile, self._lang)
        return [GuidanceEvent(t_s, "no_route", self.no_route, earcon="alert", extra={"level": level})]

    def _locate(self, item: FrameSample) -> list[GuidanceEvent]:
        """The start unknown: the first marker read gives the level and the place; the route is planned from it."""
        vis = self._evidence_vision.process(item)
        fix = vis.fixes[0] if vis.fixes else None
        if fix is None:
            return []
        level = self.venue.landmark(fix.landmark_id).level
        pose = StartPose(item.t_s, fix.x_m, fix.y_m, fix.heading_rad)
        self._locating, self._evidence_vision = False, None
        self.confirmations.append((item.t_s, level, "marker"))
        out = [GuidanceEvent(item.t_s, "level",
                             self._t.gettext("You are on {level}.").format(level=self._level_name(level)),
                             earcon="info", extra={"level": level, "by": "marker"})]
        try:
            self.route = self.router.route(self.router.graph(level).nearest(pose.x_m, pose.y_m), self.destination,
                                           self.profile, start_level=level)
        except NoRoute as err:
            return out + self._no_route(item.t_s, err, level, pose, None)
        self._legs = list(self.route.legs)
        self._start_leg(self._legs.pop(0), pose=pose)
        return out

    # ------------------------------------------------------------------ the visitor's controls (live)

    @property
    def current(self):
        """The navigator of the floor leg being walked, None while the floor (or the place) is not known."""
        return self._nav

    @property
    def tape_after_m(self) -> float:
        """[m] of tape on the route's later floor legs (after the current one)."""
        return sum(leg.route.length_m for leg in self._legs if isinstance(leg, FloorLeg))

    def change_destination(self, destination: str, profile: str | None = None) -> str:
        """Guide to another POI (id or name), or with other needs (``profile``), from where the walker is.

        On a floor leg the tracker keeps its state and a new route is planned from the nearest tape
        (its start is said: "Route to ..."); on a connector (the floor not known) the change is made
        when the floor is confirmed, if a route exists from the connector's far end; after "no
        route", from where the walker was. Returns "" when done, else the sentence that says why no
        route meets the needs (nothing changes then).

        Raises:
            UsageError: an unknown POI or profile.
        """
        poi = find_poi(self.venue, destination)
        profile = profile or self.profile
        check_profile(profile)
        name = self._name(poi.id)
        if self._connector is not None:  # on the lift or stairs: planned when the floor is known
            leg = self._connector
            try:
                self.router.route(leg.leave, poi.id, profile, start_level=leg.to_level)
            except NoRoute as err:
                return no_route_text(self._spoken, err, name, profile, self._lang)
            self._pending = (poi.id, profile)
            return ""
        if self._locating or (self._nav is None and self._waiting is None and self._stuck is None):
            self.destination, self.profile = poi.id, profile
            return ""
        if self._waiting is not None:
            level, pose = self.level, self._waiting[1]
        elif self._stuck is not None:
            level, pose = self.level, self._stuck
        else:
            level = self.level
            rec = self._nav.track[-1] if self._nav.track else None
            pose = (StartPose(rec.pose.t_s, rec.pose.x_m, rec.pose.y_m, rec.pose.heading_rad) if rec is not None
                    else None)
        graph = self.router.graph(level)
        start = graph.nearest(pose.x_m, pose.y_m) if pose is not None else None
        if start is None:  # no pose yet on this leg: from where the leg starts
            start = self._leg.route.start
        try:
            route = self.router.route(start, poi.id, profile, start_level=level)
        except NoRoute as err:
            return no_route_text(self._spoken, err, name, profile, self._lang)
        self.destination, self.profile, self.route = poi.id, profile, route
        legs = list(route.legs)
        first = legs.pop(0)
        self._legs = legs
        if self._stuck is not None:
            pose, self._stuck, self.no_route = self._stuck, None, ""
            self._start_leg(first, pose=dataclasses.replace(pose, t_s=self._last_t))
            return ""
        if self._waiting is not None:
            self._waiting = (first, self._waiting[1])
            return ""
        view, graph, target = self._floor_plan(level, legs[0] if legs else None)
        self._nav.change_destination(target, graph=graph)
        self._view = view
        self._approach_told = False
        return ""

    def repeat_last(self, t_s: float) -> GuidanceEvent | None:
        """The last spoken instruction again (kind ``repeat``); right after a destination change on a
        floor leg, that the route is being planned (as the one-floor navigator says)."""
        if self._nav is not None and self._nav._planning():
            return self._nav.repeat_last(t_s)
        last = next((e for e in reversed(self.events) if e.text and e.kind != "repeat"), None)
        if last is None:
            return None
        ev = dataclasses.replace(last, t_s=t_s, kind="repeat", extra={**last.extra, "of": last.kind})
        self.events.append(ev)
        return ev

    def where_text(self) -> str:
        """What "where am I" says: on a floor leg the one-floor answer (to the connector's door, then
        which connector leads on to the destination's floor); on a connector that the floor is not
        confirmed yet and where the route goes; while the start is unknown, that it is."""
        dest = self._name(self.destination)
        if self._stuck is not None:
            return self.no_route
        t = self._t
        if self._locating:
            return t.gettext(LOCATING_TEXT)
        if self._connector is not None:
            leg = self._connector
            return t.gettext(UNCERTAIN_TEXT) + " " + t.gettext("The route takes {connector} to {level}, then on to {destination}.").format(
                connector=self._connector_name(leg.connector), level=self._level_name(leg.to_level),
                destination=dest)
        if self._waiting is not None:
            return t.gettext("You are on {level}. Guidance to {destination} goes on once the camera sees the tape.").format(
                level=self._level_name(self.level), destination=dest)
        text = self._nav.where_text() if self._nav is not None else ""
        nxt = self._legs[0] if self._legs else None
        if isinstance(nxt, ConnectorLeg):
            last = next(lg for lg in reversed(self._legs) if isinstance(lg, FloorLeg))
            fields = dict(connector=self._connector_name(nxt.connector), destination=dest,
                          level=self._level_name(nxt.to_level),
                          goal=self._level_name(last.level))
            text += " " + (t.gettext("There, {connector} to {level}; {destination} is on {goal}.") if last.level != nxt.to_level
                           else t.gettext("There, {connector} to {level}, then on to {destination}.")).format(**fields)
        return text.strip()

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
        medians = [statistics.median(part) for part in thirds]  # (the median of each third: a reading's noise cancels)
        if max(medians) - min(medians) > BARO_STEADY_M:
            return None
        dh = statistics.median(medians)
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
            if self._ride is not None and self._baseline_hpa is not None:
                self._ride.height(t, height_change_m(self._baseline_hpa, item.hpa))
                out += self._lift_progress(t)
            if self._connector is not None:
                level = self._barometer(t)
                if level is not None:
                    out += self._confirm(t, level, "barometer", None)
            self.events.extend(out)
            return out
        out: list[GuidanceEvent] = []
        if self._locating:
            if isinstance(item, FrameSample) and self._evidence_vision is not None:
                out.extend(self._locate(item))
            if self._locating and t - self._uncertain_t >= UNCERTAIN_REPEAT_S:
                self._uncertain_t = t
                out.append(GuidanceEvent(t, "uncertain", self._t.gettext(LOCATING_TEXT), earcon="alert", extra={"level": ""}))
        elif self._nav is not None:
            for ev in self._nav.feed(item):
                if ev.kind == "arrival" and self._legs and isinstance(self._legs[0], ConnectorLeg):
                    out.extend(self._arrived_at_connector(ev))
                    break
                if ev.kind == "start":
                    ev = self._start_text(ev)
                out.append(dataclasses.replace(ev, extra={**ev.extra, "level": self.level}))
            else:
                out.extend(self._approach())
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
            if self._ride is not None and isinstance(item, ImuSample):
                self._ride.imu(item)
                out.extend(self._lift_progress(t))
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
        """True once the final destination's arrival was said (and not undone by a new destination)."""
        nav = self._nav
        return (nav is not None and nav.engine.arrived and not self._legs and self._connector is None
                and self._waiting is None and self._stuck is None)

