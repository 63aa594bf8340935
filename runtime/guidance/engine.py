"""The guidance engine: map-matched poses in, GuidanceEvents (text, haptic, earcon) out.

Per update (one fused pose, its map match, whether the camera sees the tape, marker fixes):

1. route: planned from the first match to the destination POI; re-planned from the match when the
   walker is on another branch farther than ``reroute_m`` from the route (event ``reroute``);
2. arrival when the residual distance along the route is within ``arrive_m``; nothing after it but
   marker read-outs;
3. the tape (:mod:`runtime.guidance.tape`): a haptic-only ``on_tape`` / ``tape_lost`` event when
   the camera's visibility changes (debounced; the phone loops the on-tape pattern until told to
   stop); after ``off_tape_after_s`` without the tape, ``off_tape``: the tape's distance and side
   only from an offset the camera measured in the last second, else "Tape lost: sweep slowly left
   and right", the pose giving only the side to sweep first; ``back_on_tape`` after;
4. wrong way: heading against the route by more than ``wrong_way_deg`` for ``wrong_way_m`` walked;
5. turn prompts (:mod:`runtime.guidance.turns`), brought forward by the along-route sigma and
   worded "about N metres" when it is large, replaced by ``uncertain`` when the walker is not
   before the right junction with probability ``p_right_junction``
   (:mod:`runtime.guidance.uncertainty`); arrival needs ``p_arrived`` of being within
   ``arrive_m``, else ``near_goal`` ("X should be close, about 2 metres"); when the camera sees a junction ahead and the tracker puts the next
   turn within ``JUNCTION_SEEN_M``, the seen distance counts (the tracker may lag behind); the venue's per-edge messages on entering an edge of the route;
6. POIs within their radius, once each, no sooner than ``poi_min_interval_s`` after the previous
   callout nor while another message is being spoken (queued until then), with the side taken from
   the route's geometry at that moment and held back through a turn (:mod:`runtime.guidance.pois`);
   :meth:`GuidanceEngine.repeat_last` repeats the last callout;
7. progress every ``progress_every_m`` with the residual distance; marker read-outs.

Besides: :meth:`GuidanceEngine.device_hint` says "Hold the phone upright, camera towards the
floor" when the screen orientation has been unknown for ``HOLD_HINT_AFTER_S`` because the phone is
held between two orientations or keeps turning (the camera is not looked at then; a flat phone is
still looked at and gets no hint), again every ``HOLD_HINT_REPEAT_S`` while it stays so.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

from runtime.errors import UsageError
from runtime.guidance import haptics, phrases
from runtime.guidance.config import GuidanceConfig
from runtime.guidance.i18n import check_language
from runtime.guidance.pois import PoiCallouts, bends_along
from runtime.guidance.progress import OFF_ROUTE, ON_ROUTE, RouteTracker, markers_along
from runtime.guidance.turns import FAR, NEAR, TurnPrompter
from runtime.guidance.wording import place_name
from runtime.pdr.orientation import HELD_REASONS
from runtime.guidance.tape import SWEEP_HINT_M, TapeGuide, tape_side
from runtime.guidance.uncertainty import ABOUT_SIGMA_M, Z_BEFORE, along_sigma_m, p_between, p_within
from runtime.values import GuidanceEvent, JunctionObservation, MapMatch, MarkerFix, Pose, TapeObservation
from runtime.venue.graph import TapePosition, VenueGraph
from runtime.venue.i18n import localize, names_of
from runtime.venue.model import Poi, Venue

__all__ = ["GuidanceEngine", "TurnPass", "find_poi"]

UNCERTAIN_REPEAT_S = 10.0  # [s] between two "position uncertain" messages
PROGRESS_QUIET_S = 2.0  # [s] no progress prompt this soon after another message
MESSAGE_AFTER_M = 1.0  # [m] an edge's message is spoken this far into it (not on a brush at a junction)
JUNCTION_SEEN_M = 4.0  # [m] a junction seen ahead is the next turn's if the tracker puts it this close
START_POI_M = 1.0  # [m] a POI this close to where the walk starts is not called out (the walker is leaving it)
POI_QUIET_S = 1.5  # [s] no POI callout this soon after another message (let it finish)
EPS_S = 1e-6  # [s] timing tolerance of sample clocks
HOLD_HINT_AFTER_S = 5.0  # [s] screen orientation unknown (phone held between two ways, or turning) this long: hint
EPS_M = 0.05  # [m] a node this close to the route's start is its start
WHERE_AT_M = 1.0  # [m] "where" says the walker is at a turn's junction when sure to be this close to it
HOLD_HINT_REPEAT_S = 20.0  # [s] between two such hints

_EARCON = {"turn": "turn", "arrival": "arrive", "off_tape": "alert", "wrong_way": "alert", "uncertain": "alert",
           "reroute": "alert", "hold_upright": "alert"}
_HAPTIC = {"arrival": haptics.ARRIVAL, "off_tape": haptics.OFF_TAPE, "back_on_tape": haptics.ON_TAPE,
           "on_tape": haptics.ON_TAPE, "start": haptics.ON_TAPE}


@dataclass(frozen=True, slots=True)
class TurnPass:
    """A prompted turn the walker went through, with when it was prompted (NaN: never)."""

    node_id: str
    at_m: float
    t_s: float
    angle_rad: float
    far_t_s: float
    near_t_s: float
    near_text: str


def find_poi(venue: Venue, ref: str) -> Poi:
    """The POI with id ``ref``, or else with that name in any of the venue's languages (case-insensitive).

    Raises:
        UsageError: no such POI; the message lists the destinations (or all POIs).
    """
    for p in venue.pois:
        if p.id == ref:
            return p
    key = ref.strip().casefold()
    for p in venue.pois:
        if any(n.casefold() == key for n in names_of(p)):
            return p
    choices = venue.destinations or venue.pois
    listing = ", ".join(f"{p.id} ({p.name})" for p in choices) or "none"
    raise UsageError(f"no point of interest {ref!r} in venue {venue.id!r}", hint=f"destinations: {listing}")


class GuidanceEngine:
    """Turns a time-ordered stream of (pose, match) into guidance events towards one destination.

    Attributes:
        destination: the POI; goal: its tape position.
        events: every event emitted so far; turn_passes: prompted turns walked through.
        arrived: True after the arrival event; reroutes: number of new routes after the first.
    """

    def __init__(self, graph: VenueGraph, destination: str, config: GuidanceConfig | None = None,
                 language: str | None = None) -> None:
        self.graph = graph
        #: the language spoken: ``language``, else the venue's default (:mod:`runtime.guidance.i18n`)
        # (a venue in a language without a catalogue: its own texts, the navigator's in English,
        # as the validator warns)
        self.language = check_language(language, where="language") if language else graph.venue.language
        # the venue's texts (names, descriptions, messages, marker texts) in that language
        self.venue = localize(graph.venue, self.language)
        self.config = config or GuidanceConfig()
        self.destination = find_poi(self.venue, destination)
        self.goal: TapePosition = graph.resolve(self.destination.id)
        self.events: list[GuidanceEvent] = []
        self.turn_passes: list[TurnPass] = []
        self.arrived = False
        self.reroutes = 0
        self.tracker: RouteTracker | None = None
        self.prompter: TurnPrompter | None = None
        self._prompt_t: dict[tuple[int, str], tuple[float, str]] = {}
        self._passed: set[int] = set()
        # POIs not called out yet, in venue order (the destination is announced by the arrival)
        self._poi_calls = PoiCallouts([p for p in self.venue.pois if p.id != self.destination.id])
        self._route_status = ON_ROUTE
        self._bends: tuple[float, ...] = ()
        self._last_spoken: GuidanceEvent | None = None
        self._last_poi: GuidanceEvent | None = None
        self._tape_guide = TapeGuide(self.config, self.language)
        self._seen: TapeObservation | None = None
        self._wrong_m = 0.0
        self._wrong_told = False
        self._prev_xy: tuple[float, float] | None = None
        self._marker_t: dict[str, float] = {}
        self._uncertain_t = -math.inf
        self._markers_at_m: tuple[float, ...] = ()  # the route's markers, as distances along it [m]
        self._sigma_a = 0.0  # [m] the position's sigma along the route, at the last update
        self._near_told = False
        self._progress_along_m = 0.0
        self._pieces_told = 0
        self._junction: JunctionObservation | None = None
        self._hold_hint_t = -math.inf

    # ------------------------------------------------------------------ public API

    @property
    def residual_m(self) -> float:
        """Distance left along the route [m]; NaN before the first match."""
        return self.tracker.residual_m if self.tracker else math.nan

    @property
    def route(self):
        """The current route (None before the first match)."""
        return self.tracker.route if self.tracker else None

    def update(self, pose: Pose, match: MapMatch | None, tape_visible: bool | None,
               fixes: Sequence[MarkerFix] = (), junction: JunctionObservation | None = None,
               tape: TapeObservation | None = None) -> list[GuidanceEvent]:
        """The events due at ``pose.t_s`` (often none).

        ``tape_visible``: the camera sees the tape (None: no camera, as in PDR-only tracking: no
        tape vibration, no off-tape hints). ``tape``: the camera's last tape observation (its
        measured offset is what an off-tape distance is spoken from). ``junction``: a junction or
        corner the camera sees now; when the next prompted turn is plausibly that one, its distance
        ahead replaces the tracked distance for the turn prompt.
        """
        out: list[GuidanceEvent] = []
        self._junction = junction
        self._seen = tape
        if match is not None and not self.arrived:
            self._guide(pose, match, tape_visible, out)
        self._markers(pose, match, fixes, out)
        self._prev_xy = (pose.x_m, pose.y_m)
        return out

    def device_hint(self, pose: Pose, orientation: object) -> list[GuidanceEvent]:
        """The ``hold_upright`` hint when due (see the module docstring), else nothing.

        ``orientation``: the tracking pipeline's screen-orientation estimate (``known``, ``reason``
        and ``unknown_since_s``, as :class:`runtime.pdr.orientation.OrientationEstimate`).
        """
        since_s = getattr(orientation, "unknown_since_s", math.nan)
        if (getattr(orientation, "known", True) or getattr(orientation, "reason", "") not in HELD_REASONS
                or not pose.t_s - since_s >= HOLD_HINT_AFTER_S or pose.t_s - self._hold_hint_t < HOLD_HINT_REPEAT_S):
            return []
        self._hold_hint_t = pose.t_s
        out: list[GuidanceEvent] = []
        self._emit(out, "hold_upright", phrases.say(phrases.HOLD_UPRIGHT, self.language), pose, None, haptic=haptics.ATTENTION)
        return out

    def repeat_last(self, t_s: float, kind: str | None = "poi") -> GuidanceEvent | None:
        """Repeat the last POI callout (``kind=None``: the last spoken message), as a ``repeat`` event."""
        last = self._last_poi if kind == "poi" else self._last_spoken
        if last is None:
            return None
        ev = replace(last, t_s=t_s, kind="repeat", extra={**last.extra, "of": last.kind})
        self.events.append(ev)
        return ev

    def _uncertain_text(self, along_m: float) -> str:
        """"Position uncertain": with "walk on to the next marker" only when a marker lies on the route
        ahead of the estimate (one not read yet: a read one would have pinned the position), else
        "keep following the tape" (past the last marker, or none on the route)."""
        ahead = any(at_m > along_m for at_m in self._markers_at_m)
        return phrases.say(phrases.UNCERTAIN if ahead else phrases.UNCERTAIN_NO_MARKER, self.language)

    def where_text(self, tape_visible: bool | None = None) -> str:
        """What "where am I" says now, from the last update, under the prompts' own uncertainty rule.

        ``tape_visible``: what the camera's latest frame showed (None: no camera, or no recent frame).
        When known it is said first ("The camera sees the tape." / "The camera does not see the
        tape now."), and with the tape not seen the walker is "near" the tape's piece, not "on" it.

        The tape's two named ends, when the walker is on that piece of the route with probability
        ``p_right_junction`` (given the along-route sigma); the next prompted turn with its distance
        under the same rule (else :data:`~runtime.guidance.phrases.UNCERTAIN`), or "no more turns"
        once past the last one by that rule ("you are at" the turn's junction when sure to be within
        ``WHERE_AT_M`` of it but not which side); the distance left, "about" from ``ABOUT_SIGMA_M``. A
        node without a name is never named (no id is spoken): the sentence then leaves it out.
        """
        dest = self.destination.name
        if self.arrived:
            return phrases.arrival_text(dest, "", lang=self.language)
        tape = phrases.where_tape_text(tape_visible, self.language)
        parts = [tape] if tape else []
        tr = self.tracker
        if tr is None:
            return " ".join([*parts, phrases.say(phrases.WHERE_UNKNOWN, self.language)])
        if self._route_status == OFF_ROUTE:
            return " ".join([*parts, phrases.say(phrases.WHERE_OFF_ROUTE, self.language)])
        sigma, along, p_min = self._sigma_a, tr.along_m, self.config.p_right_junction
        about = sigma >= ABOUT_SIGMA_M
        pieces = tr.route.pieces
        if pieces:
            piece = pieces[min(tr.piece_index, len(pieces) - 1)]
            edge = self.venue.edge(piece.edge_id)
            a, b = (edge.from_node, edge.to_node) if piece.forward else (edge.to_node, edge.from_node)
            names = place_name(self.venue, a), place_name(self.venue, b)
            end_m = piece.start_m + piece.length_m
            if all(names) and p_between(end_m - along, piece.length_m, sigma) >= p_min:
                parts.append(phrases.where_between_text(*names, lang=self.language, on_tape=tape_visible is not False))
        turns = self.prompter.turns if self.prompter is not None else []
        ahead = [t for t in turns if t.turn.at_m > along]
        if ahead:
            nxt = ahead[0]
            # past the node before it (a node at the route's very start is where the route was planned
            # from the walker's own match: no other junction to mistake it for)
            before = [t.at_m for t in tr.route.turns if EPS_M < t.at_m < nxt.turn.at_m - 1e-6]
            gap_m = nxt.turn.at_m - before[-1] if before else math.inf
            if p_between(nxt.turn.at_m - along, gap_m, sigma) >= p_min:
                parts.append(phrases.where_next_text(nxt.turn.at_m - along, nxt.phrase, nxt.landmark, about,
                                                     straight=nxt.near_only, lang=self.language))
            elif p_within(nxt.turn.at_m - along, WHERE_AT_M, sigma) >= p_min:  # standing at it: before or just past
                parts.append(phrases.where_at_turn_text(nxt.phrase, nxt.landmark, straight=nxt.near_only,
                                                        lang=self.language))
            else:
                parts.append(self._uncertain_text(along))
        elif turns and p_between(tr.route.length_m - along, tr.route.length_m - turns[-1].turn.at_m, sigma) < p_min:
            parts.append(self._uncertain_text(along))  # maybe not past the last turn yet
        else:
            parts.append(phrases.where_no_more_turns_text(dest, lang=self.language))
        parts.append(phrases.where_left_text(tr.residual_m, dest, about, lang=self.language))
        return " ".join(parts)

    # ------------------------------------------------------------------ the steps

    def _guide(self, pose: Pose, match: MapMatch, tape_visible: bool | None, out: list[GuidanceEvent]) -> None:
        if self.tracker is None:
            self._plan(pose, match, "start" if tape_visible is not None else "start_no_camera", out)
        else:
            prev_along = self.tracker.along_m
            self._route_status = self.tracker.update(match)
            if self._route_status == OFF_ROUTE and self._plan(pose, match, "reroute", out):
                prev_along = 0.0
            self._record_passes(pose.t_s, prev_along)
        self._sigma_a = along_sigma_m(pose, self.tracker.bearing_rad())
        if self.tracker.residual_m <= self.config.arrive_m:
            if p_within(self.tracker.residual_m, self.config.arrive_m, self._sigma_a) >= self.config.p_arrived:
                self._arrive(pose, match, out)
                return
            sure_at_goal = p_within(0.0, self.config.arrive_m, self._sigma_a) >= self.config.p_arrived
            if not self._near_told and not sure_at_goal:  # close, and "arrived" cannot be said at this sigma
                self._near_told = True
                self._emit(out, "near_goal", phrases.near_goal_text(self.tracker.residual_m, self.destination.name, lang=self.language),
                           pose, match, sigma_m=self._sigma_a)
        self._tape(pose, match, tape_visible, out)
        self._wrong_way(pose, match, out)
        self._turns(pose, match, out)
        self._edge_messages(pose, match, out)
        self._pois(pose, match, out)
        self._progress(pose, match, out)

    def _emit(self, out: list[GuidanceEvent], kind: str, text: str, pose: Pose, match: MapMatch | None,
              haptic: haptics.HapticPattern | None = None, **extra: object) -> GuidanceEvent:
        pattern = haptic if haptic is not None else _HAPTIC.get(kind, haptics.ATTENTION if text else None)
        ev = GuidanceEvent(
            t_s=pose.t_s, kind=kind, text=text, haptic=pattern.timings_ms if pattern else (),
            residual_m=self.residual_m, edge=match.edge_id if match else "",
            offset_m=match.offset_m if match else math.nan, pose=(pose.x_m, pose.y_m, pose.heading_rad),
            earcon=_EARCON.get(kind, "info") if text else "", extra=dict(extra),
        )
        out.append(ev)
        self.events.append(ev)
        if text:
            self._last_spoken = ev
        return ev

    def _quiet_for_s(self, t_s: float) -> float:
        return math.inf if self._last_spoken is None else t_s - self._last_spoken.t_s

    def _plan(self, pose: Pose, match: MapMatch, kind: str, out: list[GuidanceEvent]) -> bool:
        start = TapePosition(match.edge_id, match.offset_m, match.x_m, match.y_m, match.bearing_rad)
        try:
            route = self.graph.route(start, self.goal)
        except UsageError:
            if kind.startswith("start"):
                raise
            return False  # no way from this branch (one-way tape): keep the old route
        self.tracker = RouteTracker(self.graph, route, self.config.reroute_m)
        self._markers_at_m = markers_along(self.venue, self.tracker.polyline)
        self.prompter = TurnPrompter(self.venue, route, self.config, self.language)
        self._route_status = ON_ROUTE
        self._bends = bends_along(self.tracker.polyline, self.config.straight_rad)
        self._prompt_t = {}
        self._passed: set[int] = set()
        self._progress_along_m = 0.0
        self._pieces_told = 0 if self._starts_at_node(route) else 1
        self._wrong_m, self._wrong_told = 0.0, False
        name = self.destination.name
        if kind.startswith("start"):
            self._poi_calls.skip_near(pose.x_m, pose.y_m, START_POI_M)
            against = RouteTracker.heading_against(pose.heading_rad, self.tracker.bearing_rad())
            first = phrases.turn_around_text(self.language) if against > self.config.wrong_way_rad else ""
            # the on-tape buzz starts with the route only when a camera can tell it is on the tape
            self._emit(out, "start", phrases.start_text(route.length_m, name, first, lang=self.language), pose, match,
                       haptic=haptics.ON_TAPE if kind == "start" else haptics.ATTENTION, route_m=route.length_m)
        else:
            self.reroutes += 1
            against = RouteTracker.heading_against(pose.heading_rad, self.tracker.bearing_rad()) > self.config.wrong_way_rad
            self._emit(out, "reroute", phrases.reroute_text(route.length_m, name, against, lang=self.language), pose, match,
                       route_m=route.length_m)
        return True

    def _starts_at_node(self, route) -> bool:
        """True when the route begins at (within half a metre of) the first edge's end node."""
        if not route.pieces:
            return False
        first = route.pieces[0]
        end_m = 0.0 if first.forward else self.graph.length(first.edge_id)
        return abs(first.start_offset_m - end_m) <= 0.5

    def _record_passes(self, t_s: float, prev_along_m: float) -> None:
        along = self.tracker.along_m
        for i, pt in enumerate(self.prompter.turns):
            if prev_along_m < pt.turn.at_m <= along and i not in self._passed:
                self._passed.add(i)
                far_t, _ = self._prompt_t.get((i, FAR), (math.nan, ""))
                near_t, near_text = self._prompt_t.get((i, NEAR), (math.nan, ""))
                self.turn_passes.append(TurnPass(pt.turn.node_id, pt.turn.at_m, t_s, pt.turn.angle_rad,
                                                 far_t, near_t, near_text))

    def _arrive(self, pose: Pose, match: MapMatch, out: list[GuidanceEvent]) -> None:
        p = self.destination
        goal_pt = self.tracker.point(self.tracker.route.length_m)
        side = phrases.lateral_side(goal_pt.bearing_rad, (goal_pt.x_m, goal_pt.y_m), (p.x_m, p.y_m))
        side = side or (p.side if p.side in ("left", "right") else "ahead")
        self.arrived = True
        self._emit(out, "arrival", phrases.arrival_text(p.name, side, lang=self.language), pose, match, poi_id=p.id, side=side)

    def _tape(self, pose: Pose, match: MapMatch, visible: bool | None, out: list[GuidanceEvent]) -> None:
        side = tape_side(pose, match) if abs(match.cross_track_m) >= SWEEP_HINT_M else ""
        for kind, text, extra in self._tape_guide.update(pose.t_s, visible, self._seen, side if side in ("left", "right") else ""):
            self._emit(out, kind, text, pose, match, **extra)

    def _wrong_way(self, pose: Pose, match: MapMatch, out: list[GuidanceEvent]) -> None:
        moved = 0.0 if self._prev_xy is None else math.hypot(pose.x_m - self._prev_xy[0], pose.y_m - self._prev_xy[1])
        if RouteTracker.heading_against(pose.heading_rad, self.tracker.bearing_rad()) > self.config.wrong_way_rad:
            self._wrong_m += moved
        else:
            self._wrong_m, self._wrong_told = 0.0, False
        if self._wrong_m >= self.config.wrong_way_m and not self._wrong_told:
            self._wrong_told = True
            self._emit(out, "wrong_way", phrases.wrong_way_text(self.destination.name, lang=self.language), pose, match)

    def _prompt_along_m(self) -> float:
        """Along-route distance for turn prompts: the tracked one, or later when the camera sees the
        next turn's junction closer than the tracker thinks it is."""
        along = self.tracker.along_m
        jn = self._junction
        if jn is None or not math.isfinite(jn.fwd_m) or jn.fwd_m < -0.5:
            return along
        for t in self.prompter.turns:
            gap_m = t.turn.at_m - along
            if gap_m >= -0.5:
                if gap_m <= JUNCTION_SEEN_M and jn.fwd_m < gap_m:
                    return max(along, t.turn.at_m - max(jn.fwd_m, 0.0))
                break
        return along

    def _turns(self, pose: Pose, match: MapMatch, out: list[GuidanceEvent]) -> None:
        sigma = self._sigma_a
        along = self._prompt_along_m()
        for prompt in self.prompter.due(along, Z_BEFORE * sigma, about=sigma >= ABOUT_SIGMA_M):
            before = [t.at_m for t in self.tracker.route.turns if t.at_m < prompt.turn.at_m - 1e-6]
            gap_m = prompt.turn.at_m - before[-1] if before else math.inf
            remaining_m = prompt.turn.at_m - along
            if p_between(remaining_m, gap_m, sigma) < self.config.p_right_junction:
                if (math.isfinite(gap_m) and remaining_m > gap_m / 2
                        and p_between(gap_m / 2, gap_m, sigma) >= self.config.p_right_junction):
                    # Not yet past the junction before this turn, with a position good enough to
                    # be sure once it is: the prompt is not due yet. (Junctions 5 m apart made
                    # this "Position uncertain" to a walker known to centimetres, and the prompt
                    # was lost.) It comes once that junction is behind.
                    self.prompter.done.discard((prompt.index, prompt.stage))
                    continue
                if pose.t_s - self._uncertain_t >= UNCERTAIN_REPEAT_S:
                    self._uncertain_t = pose.t_s
                    self._emit(out, "uncertain", self._uncertain_text(along), pose, match,
                               node_id=prompt.turn.node_id)
                continue
            self._prompt_t[(prompt.index, prompt.stage)] = (pose.t_s, prompt.text)
            pattern = haptics.TURN_AHEAD if prompt.stage == FAR else haptics.TURN_NOW
            self._emit(out, "turn", prompt.text, pose, match, haptic=pattern, node_id=prompt.turn.node_id,
                       stage=prompt.stage, angle_rad=prompt.turn.angle_rad, at_m=prompt.turn.at_m)

    def _edge_messages(self, pose: Pose, match: MapMatch, out: list[GuidanceEvent]) -> None:
        pieces = self.tracker.route.pieces
        while self._pieces_told <= self.tracker.piece_index and self._pieces_told < len(pieces):
            piece = pieces[self._pieces_told]
            if self._pieces_told > 0 and self.tracker.along_m < piece.start_m + min(MESSAGE_AFTER_M, piece.length_m / 2):
                return
            self._pieces_told += 1
            msgs = self.venue.edge(piece.edge_id).messages
            text = msgs.forward if piece.forward else msgs.backward
            if text.strip():
                self._emit(out, "message", text.strip(), pose, match, edge_id=piece.edge_id)

    def _pois(self, pose: Pose, match: MapMatch, out: list[GuidanceEvent]) -> None:
        calls = self._poi_calls
        calls.reach(pose.x_m, pose.y_m)
        if not calls.queue or self._quiet_for_s(pose.t_s) < POI_QUIET_S:
            return
        if self._last_poi is not None and pose.t_s - self._last_poi.t_s < self.config.poi_min_interval_s - EPS_S:
            return
        tr = self.tracker
        along_route = RouteTracker.heading_against(pose.heading_rad, tr.bearing_rad()) < math.pi / 2
        on_route = along_route and self._route_status != OFF_ROUTE and tr.along_m >= 0.0
        found = calls.next(tr.polyline, self._bearing_at, self._bends, tr.along_m, on_route, pose.pos_sigma_m)
        if found is None:
            return
        p, side = found
        text = (phrases.at_poi_text(p.name, p.description, self.language) if side == "here"
                else phrases.poi_text(p.name, side, p.description, self.language))
        self._last_poi = self._emit(out, "poi", text, pose, match, poi_id=p.id, side=side)

    def _bearing_at(self, along_m: float) -> float:
        return self.graph.route_bearing(self.tracker.route, along_m)

    def _progress(self, pose: Pose, match: MapMatch, out: list[GuidanceEvent]) -> None:
        cfg, tr = self.config, self.tracker
        if tr.along_m - self._progress_along_m < cfg.progress_every_m or tr.residual_m < cfg.progress_min_residual_m:
            return
        upcoming = [t for t in self.prompter.turns if 0.0 <= t.turn.at_m - tr.along_m <= cfg.turn_far_m]
        if upcoming or self._quiet_for_s(pose.t_s) < PROGRESS_QUIET_S:
            return
        self._progress_along_m = tr.along_m
        about = self._sigma_a >= ABOUT_SIGMA_M
        self._emit(out, "progress", phrases.progress_text(tr.residual_m, self.destination.name, about, lang=self.language), pose, match)

    def _markers(self, pose: Pose, match: MapMatch | None, fixes: Sequence[MarkerFix], out: list[GuidanceEvent]) -> None:
        for fix in fixes:
            try:
                lm = self.venue.landmark(fix.landmark_id)
            except KeyError:
                continue
            if not lm.text.strip() or pose.t_s - self._marker_t.get(lm.id, -math.inf) < self.config.marker_repeat_s:
                continue
            self._marker_t[lm.id] = pose.t_s
            self._emit(out, "marker", lm.text.strip(), pose, match, landmark_id=lm.id)
