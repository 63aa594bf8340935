"""Routes across levels, for the person's needs: a profile says which connectors they take.

A route in a venue with levels is a list of legs: tape on one level (a
:class:`~runtime.venue.graph.Route` on that level's view, with its turns), then a connector
(lift, stairs, escalator, ramp), then tape on the next level, and so on. Each level's tape is
routed by its own :class:`~runtime.venue.graph.VenueGraph` (the one-floor router, unchanged);
this module searches (Dijkstra) over the connector ends with costs in seconds, so that
"shortest" weighs a lift's wait and a flight of stairs against metres of tape:

- tape: ``length / WALK_MPS``;
- lift: ``wait_s`` (the connector's, default 30 s) + ``LIFT_BOARD_S`` (finding the call button,
  boarding, finding the floor button, leaving) + ``LIFT_LEVEL_S`` per level travelled;
- stairs: ``STAIRS_EXTRA_S`` (finding the handrail, first and last step) + ``STAIR_STEP_S`` per
  step (counted steps; a known height over 0.17 m a step when ``steps`` is not given);
- escalator: ``ESCALATOR_BOARD_S`` + its length (given, else twice the rise: 30 degrees) at
  ``ESCALATOR_MPS``;
- ramp: its length (given, else the rise at a 1:12 slope) at ``RAMP_MPS``.

Profiles (:data:`PROFILES`): ``shortest`` takes any connector; ``avoid-stairs`` no stairs;
``avoid-escalators`` no escalators; ``lift-only`` lifts only (no stairs, escalators or ramps).
When no route exists under the profile, :class:`NoRoute` says why: which levels the profile
cannot reach and which connectors (that it avoids) would have led there.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from itertools import count

from runtime.errors import UsageError
from runtime.guidance.i18n import N_  # (marks the profile names for the catalogues; a leaf module)
from runtime.venue.graph import Route, TapePosition, VenueGraph
from runtime.venue.levels import connector_ends, level_of_node, on_level
from runtime.venue.model import CONNECTOR_KINDS, Connector, Venue

__all__ = ["PROFILES", "PROFILE_LABELS", "PROFILE_HELP", "WALK_MPS", "FloorLeg", "ConnectorLeg", "LevelRoute", "NoRoute",
           "LevelRouter", "connector_cost_s", "check_profile"]

#: profile -> the connector kinds it takes
PROFILES: dict[str, frozenset[str]] = {
    "shortest": frozenset(CONNECTOR_KINDS),
    "avoid-stairs": frozenset({"lift", "escalator", "ramp"}),
    "avoid-escalators": frozenset({"lift", "stairs", "ramp"}),
    "lift-only": frozenset({"lift"}),
}
#: profile -> how a visitor's page names it (the choice of route needs) and how a sentence says it
#: (English; :func:`runtime.guidance.floors.profile_label` gives them in a language)
PROFILE_LABELS: dict[str, str] = {
    "shortest": N_("Quickest way: any lift, stairs or escalator"),
    "avoid-stairs": N_("No stairs"),
    "avoid-escalators": N_("No escalators"),
    "lift-only": N_("Lift only"),
}
PROFILE_HELP = ("shortest: any lift, stairs, escalator or ramp, the quickest (a lift's wait counted); "
                "avoid-stairs: no stairs; avoid-escalators: no escalators; lift-only: lifts only")
WALK_MPS = 1.0  # [m/s] following the tape
LIFT_BOARD_S = 20.0  # [s] call button, boarding, floor button, leaving
LIFT_LEVEL_S = 4.0  # [s] per level travelled
STAIR_STEP_S = 1.0  # [s] per step, counted
STAIRS_EXTRA_S = 5.0  # [s] finding the handrail, the first and last step
STEP_RISE_M = 0.17  # [m] rise of a step when ``steps`` is not given
ESCALATOR_MPS = 0.5  # [m/s]
ESCALATOR_BOARD_S = 8.0  # [s] stepping on and off
RAMP_MPS = 0.8  # [m/s]
RAMP_SLOPE = 1.0 / 12.0


def check_profile(name: str) -> frozenset[str]:
    """The connector kinds of a profile; UsageError (exit 2) for an unknown name."""
    try:
        return PROFILES[name]
    except KeyError:
        raise UsageError(f"unknown route profile {name!r}", hint=f"profiles: {PROFILE_HELP}") from None


@dataclass(frozen=True, slots=True)
class FloorLeg:
    """Tape on one level: ``route`` on the level's view; ``start_m``: tape metres walked before it."""

    level: str
    route: Route
    start_m: float


@dataclass(frozen=True, slots=True)
class ConnectorLeg:
    """A ride or climb: enter ``connector`` at node ``enter`` (level ``from_level``), leave at ``leave``.

    Attributes:
        at_m: tape metres walked before it; cost_s: its routing cost [s];
        rise_m: height gained (negative going down), from the levels' heights [m];
        levels: ordinal difference (+ up).
    """

    connector: Connector
    enter: str
    leave: str
    from_level: str
    to_level: str
    at_m: float
    cost_s: float
    rise_m: float
    levels: int


@dataclass(frozen=True, slots=True)
class LevelRoute:
    """A route across levels: legs in walking order, the profile, tape metres and cost [s]."""

    legs: tuple[FloorLeg | ConnectorLeg, ...]
    profile: str
    length_m: float
    cost_s: float

    @property
    def connectors(self) -> tuple[ConnectorLeg, ...]:
        """The connector legs."""
        return tuple(leg for leg in self.legs if isinstance(leg, ConnectorLeg))

    @property
    def floors(self) -> tuple[FloorLeg, ...]:
        """The tape legs."""
        return tuple(leg for leg in self.legs if isinstance(leg, FloorLeg))


class NoRoute(UsageError):
    """No route under the profile; the message says why.

    Attributes (for a sentence to a visitor, :func:`runtime.guidance.floors.no_route_text`):
        start_level, goal_level: the level ids; reach: the levels the profile reaches from the
        start; avoided: the connectors (that the profile does not take) that lead on from there,
        empty when the tapes themselves are not connected (``disconnected``).
    """

    def __init__(self, message: str, *, hint: str | None = None, start_level: str = "", goal_level: str = "",
                 reach: tuple[str, ...] = (), avoided: tuple[Connector, ...] = (), disconnected: bool = False) -> None:
        super().__init__(message, hint=hint)
        self.start_level = start_level
        self.goal_level = goal_level
        self.reach = reach
        self.avoided = avoided
        self.disconnected = disconnected


def connector_cost_s(venue: Venue, k: Connector, enter: str, leave: str) -> float:
    """The routing cost of taking ``k`` from node ``enter`` to node ``leave`` [s]."""
    a, b = venue.level(level_of_node(venue, enter)), venue.level(level_of_node(venue, leave))
    rise = abs(b.height_m - a.height_m)
    if k.kind == "lift":
        return k.wait_s + LIFT_BOARD_S + LIFT_LEVEL_S * abs(b.ordinal - a.ordinal)
    if k.kind == "stairs":
        steps = k.steps or math.ceil(rise / STEP_RISE_M)
        return STAIRS_EXTRA_S + STAIR_STEP_S * steps
    if k.kind == "escalator":
        return ESCALATOR_BOARD_S + (k.length_m or 2.0 * rise) / ESCALATOR_MPS
    return (k.length_m or rise / RAMP_SLOPE) / RAMP_MPS


_START, _GOAL = "\x00start", "\x00goal"


class LevelRouter:
    """Routes in a venue with levels (or one plane: then one floor leg, the one-floor route)."""

    def __init__(self, venue: Venue, graph: VenueGraph | None = None) -> None:
        self.venue = venue
        self._graphs: dict[str, VenueGraph] = {}
        if graph is not None and not venue.levels:
            self._graphs[""] = graph

    def graph(self, level_id: str) -> VenueGraph:
        """The one-floor graph of a level (of the venue when it has no levels)."""
        key = level_id if self.venue.levels else ""
        if key not in self._graphs:
            self._graphs[key] = VenueGraph(on_level(self.venue, key) if key else self.venue)
        return self._graphs[key]

    def level_of(self, ref: str) -> str:
        """The level of a named place (node id or name, POI id or name, landmark id); "" without levels.

        Raises:
            UsageError: unknown name.
        """
        v = self.venue
        if not v.levels:
            return ""
        folded = ref.casefold()
        for n in v.nodes:
            if n.id == ref:
                return n.level
        for p in v.pois:
            if p.id == ref:
                return p.level
        for m in v.landmarks:
            if m.id == ref:
                return m.level
        # by name: POIs first, then nodes (as before); a name that places on several levels share is not
        # guessed (both lift doors called "Lift door": the person's floor cannot be told from it)
        for named in ([p for p in v.pois if p.name.casefold() == folded],
                      [n for n in v.nodes if n.name and n.name.casefold() == folded]):
            levels = {x.level for x in named}
            if len(levels) > 1:
                raise UsageError(f"{ref!r} names places on several levels: "
                                 + ", ".join(f"{x.id} (level {x.level})" for x in named),
                                 hint="give the id of the one meant")
            if named:
                return named[0].level
        raise UsageError(f"no node, point of interest or landmark called {ref!r} in venue {v.id!r}",
                         hint="nodes: " + ", ".join(n.id for n in v.nodes[:30]) + "; points of interest: "
                         + ", ".join(f"{p.id} ({p.name})" for p in v.pois[:30]))

    def route(self, start: str, goal: str, profile: str = "shortest",
              start_level: str | None = None) -> LevelRoute:
        """The cheapest route from ``start`` to ``goal`` under ``profile``.

        ``start`` may be a place name or, with ``start_level``, a :class:`TapePosition` on that level.

        Raises:
            NoRoute: none under the profile (the message says why); UsageError: unknown place or profile.
        """
        kinds = check_profile(profile)
        s_level = start_level if start_level is not None else self.level_of(start)
        g_level = self.level_of(goal)
        s_pos = self.graph(s_level).resolve(start) if isinstance(start, str) else start
        g_pos = self.graph(g_level).resolve(goal)
        found = self._search(s_level, s_pos, g_level, g_pos, kinds)
        if found is None:
            raise self._why(start, goal, s_level, g_level, profile, kinds)
        return self._assemble(found, profile)

    # ------------------------------------------------------------------ search

    def _walk(self, level: str, a: TapePosition | str, b: TapePosition | str) -> Route | None:
        try:
            return self.graph(level).route(a, b)
        except UsageError:
            return None

    def _search(self, s_level: str, s_pos: TapePosition, g_level: str, g_pos: TapePosition,
                kinds: frozenset[str]) -> list | None:
        v = self.venue
        usable = [k for k in v.connectors if k.kind in kinds]
        ends: dict[str, list[tuple[Connector, str]]] = {}  # node -> (connector, the node it leads to)
        for k in usable:
            for a, b in connector_ends(k):
                ends.setdefault(a, []).append((k, b))
        order = {n.id: i for i, n in enumerate(v.nodes)}
        by_level: dict[str, list[str]] = {}
        for node in sorted({n for k in usable for n in k.nodes if n in order}, key=order.__getitem__):
            by_level.setdefault(level_of_node(v, node), []).append(node)
        walks: dict[tuple, Route | None] = {}

        def walk(level: str, a, b, key) -> Route | None:
            if key not in walks:
                walks[key] = self._walk(level, a, b)
            return walks[key]

        c = count()
        best = {_START: 0.0}
        prev: dict[str, tuple] = {}
        heap = [(0.0, next(c), _START)]
        done: set[str] = set()
        while heap:
            d, _, u = heapq.heappop(heap)
            if u in done:
                continue
            done.add(u)
            if u == _GOAL:
                break
            hops: list[tuple[str, float, tuple]] = []
            if u.endswith("\x00in"):  # at a connector's door: ride it
                node = u[:-3]
                for k, other in ends.get(node, ()):
                    hops.append((other, connector_cost_s(v, k, node, other), ("ride", k, node, other)))
            else:  # at the start, or just off a connector: walk this level's tape
                level = s_level if u == _START else level_of_node(v, u)
                here = s_pos if u == _START else u
                if level == g_level:
                    r = walk(level, here, g_pos, (u, _GOAL))
                    if r is not None:
                        hops.append((_GOAL, r.length_m / WALK_MPS, ("walk", level, r)))
                for node in by_level.get(level, ()):
                    if node == u:
                        continue
                    r = walk(level, here, node, (u, node))
                    if r is not None:
                        hops.append((node + "\x00in", r.length_m / WALK_MPS, ("walk", level, r)))
            for w, cost, how in hops:
                nd = d + cost
                if w not in done and nd < best.get(w, math.inf):
                    best[w] = nd
                    prev[w] = (u, how)
                    heapq.heappush(heap, (nd, next(c), w))
        if _GOAL not in done:
            return None
        path, node = [], _GOAL
        while node != _START:
            node, how = prev[node]
            path.append(how)
        return [best[_GOAL], *path[::-1]]

    def _assemble(self, found: list, profile: str) -> LevelRoute:
        v = self.venue
        cost, hops = found[0], found[1:]
        legs: list = []
        at = 0.0
        for how in hops:
            if how[0] == "walk":
                _, level, r = how
                legs.append(FloorLeg(level, r, at))
                at += r.length_m
            else:
                _, k, a, b = how
                la, lb = v.level(level_of_node(v, a)), v.level(level_of_node(v, b))
                legs.append(ConnectorLeg(k, a, b, la.id, lb.id, at, connector_cost_s(v, k, a, b),
                                         lb.height_m - la.height_m, lb.ordinal - la.ordinal))
        return LevelRoute(tuple(legs), profile, at, cost)

    # ------------------------------------------------------------------ why not

    def _why(self, start: str, goal: str, s_level: str, g_level: str, profile: str,
             kinds: frozenset[str]) -> NoRoute:
        v = self.venue
        names = {lv.id: lv.name for lv in v.levels}
        reach = {s_level}
        grew = True
        while grew:
            grew = False
            for k in v.connectors:
                if k.kind not in kinds:
                    continue
                for a, b in connector_ends(k):
                    if level_of_node(v, a) in reach and level_of_node(v, b) not in reach:
                        reach.add(level_of_node(v, b))
                        grew = True
        place = f"from {start!r} to {goal!r}"
        if g_level not in reach:
            leading = [k for k in v.connectors if k.kind not in kinds
                       and any(level_of_node(v, a) in reach and level_of_node(v, b) not in reach
                               for a, b in connector_ends(k))]
            avoided = sorted({f"{k.kind} {k.id!r}" for k in leading})
            others = [p for p, ks in PROFILES.items() if p != profile and ks - kinds]
            return NoRoute(
                f"no route {place} with profile {profile}: {goal!r} is on level {g_level!r} ({names.get(g_level)}), "
                f"and from level {s_level!r} ({names.get(s_level)}) the profile reaches only level(s) "
                f"{', '.join(repr(x) for x in sorted(reach))}; the way on is by "
                f"{', '.join(avoided) or 'no connector at all'}, which {profile} does not take",
                hint=(f"ask for help at the venue, or choose another profile ({', '.join(others)})" if avoided
                      else "the venue has no connector to that level; tell the venue's staff"),
                start_level=s_level, goal_level=g_level, reach=tuple(sorted(reach)), avoided=tuple(leading))
        return NoRoute(f"no route {place} with profile {profile}: the tapes that lead there are not connected "
                       "to the start (or one-way tapes point the other way)",
                       hint="run `arianna validate` on the venue; choose another start or destination",
                       start_level=s_level, goal_level=g_level, reach=tuple(sorted(reach)), disconnected=True)


def one_plane(venue: Venue, places: list[str], what: str) -> Venue:
    """The one-floor venue a walk through ``places`` happens on: the venue itself when it has no
    levels, else the view of the one level they are all on.

    Raises:
        UsageError: the places lie on several levels (``what`` names the command in the message).
    """
    if not venue.levels:
        return venue
    router = LevelRouter(venue)
    found = {p: router.level_of(p) for p in places}
    levels = sorted(set(found.values()))
    if len(levels) == 1:
        return on_level(venue, levels[0])
    where = ", ".join(f"{p!r} (level {lv})" for p, lv in found.items())
    raise UsageError(f"{what} walks one level at a time, but {where} are on different levels of {venue.id!r}",
                     hint="`arianna route VENUE --from A --to B --profile P` gives the route and its steps across "
                          "levels; walk each level's part on its own")
