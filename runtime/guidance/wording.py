"""The one place the spoken turn wording lives (navigator, ``arianna route``, the TUI preview).

Turn classes by the absolute turn angle |a| (+ left, - right, as in :class:`runtime.venue.graph.Turn`):
straight |a| <= 22.5 deg, slight 22.5-60, turn 60-120, sharp 120-180. Instructions are verb +
direction (+ place): "In 6 metres, turn left at Entrance hall." Two turns closer than
``COMBINE_M`` are spoken as one ("turn left, then right"). Distances are rounded to whole metres.
Every phrase takes ``lang`` and is translated through the gettext catalogues of
:mod:`runtime.guidance.i18n` ("Tra 6 metri, gira a destra.").

Example:
    >>> import math
    >>> turn_phrase(math.radians(90)), turn_phrase(math.radians(-40)), turn_phrase(0.1)
    ('turn left', 'bear right', 'continue straight')
    >>> turn_phrase(math.radians(-90), lang="it")
    'gira a destra'
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from runtime.guidance.i18n import tr
from runtime.venue.graph import Route, Turn, VenueGraph
from runtime.venue.model import Poi, Venue

__all__ = [
    "STRAIGHT_DEG", "SLIGHT_DEG", "TURN_DEG", "COMBINE_M",
    "Instruction", "place_name", "place_words", "turn_class", "turn_phrase", "distance_phrase", "arrival_text", "route_instructions",
]

STRAIGHT_DEG = 22.5  # [deg] |angle| up to this is straight on
SLIGHT_DEG = 60.0  # [deg] up to this is a slight turn ("bear")
TURN_DEG = 120.0  # [deg] up to this is a turn; beyond, sharp
COMBINE_M = 2.0  # [m] turns closer than this are spoken together


@dataclass(frozen=True, slots=True)
class Instruction:
    """One spoken instruction of a route.

    Attributes:
        at_m: where along the route it applies [m] (the node of a turn, 0 for the start).
        kind: "start", "turn", "straight" (through a junction), "message" (the venue's text for
            the edge being entered), "arrive"; across levels also "approach" (a connector ahead)
            and "connector" (what to do in it, :mod:`runtime.guidance.floors`).
        text: what is spoken.
        node_id: the node concerned ("" for none).
        angle_rad: the turn angle (+ left), 0 when not a turn.
        distance_m: distance from the previous start/turn instruction [m].
    """

    at_m: float
    kind: str
    text: str
    node_id: str = ""
    angle_rad: float = 0.0
    distance_m: float = 0.0

    @property
    def spoken_at_m(self) -> float:
        """Where along the route the text is said [m]: "In 10 metres, turn right" at the previous
        instruction, 10 m before its turn (an ``approach`` to a lift or stairs likewise); everything else
        where it applies."""
        return self.at_m - self.distance_m if self.kind in ("turn", "straight", "approach") else self.at_m


def turn_class(angle_rad: float) -> str:
    """"straight", "slight", "turn" or "sharp" for a turn angle."""
    a = abs(math.degrees(angle_rad))
    if a <= STRAIGHT_DEG:
        return "straight"
    if a <= SLIGHT_DEG:
        return "slight"
    return "turn" if a <= TURN_DEG else "sharp"


def _side(angle_rad: float) -> str:
    return "left" if angle_rad > 0 else "right"


def turn_phrase(angle_rad: float, lang: str = "en") -> str:
    """"continue straight", "bear left", "turn left" or "turn sharp left" (right for negative)."""
    t = tr(lang)
    cls = turn_class(angle_rad)
    if cls == "straight":
        return t.gettext("continue straight")
    left = angle_rad > 0
    if cls == "slight":
        return t.gettext("bear left") if left else t.gettext("bear right")
    if cls == "turn":
        return t.gettext("turn left") if left else t.gettext("turn right")
    return t.gettext("turn sharp left") if left else t.gettext("turn sharp right")


def _then_phrase(angle_rad: float, lang: str = "en") -> str:
    """The second of two close turns, after "then": "straight on", "bear left", "left", "sharp left"."""
    t = tr(lang)
    cls = turn_class(angle_rad)
    left = angle_rad > 0
    if cls == "straight":
        return t.pgettext("then", "straight on")
    if cls == "slight":
        return t.pgettext("then", "bear left") if left else t.pgettext("then", "bear right")
    if cls == "turn":
        return t.pgettext("then", "left") if left else t.pgettext("then", "right")
    return t.pgettext("then", "sharp left") if left else t.pgettext("then", "sharp right")


def distance_phrase(distance_m: float, lang: str = "en") -> str:
    """"In 6 metres", "In 1 metre" or "Now" (under half a metre)."""
    t = tr(lang)
    d = round(distance_m)
    if d <= 0:
        return t.gettext("Now")
    return t.ngettext("In {n} metre", "In {n} metres", d).format(n=d)


def place_words(name: str, lang: str = "en") -> str:
    """" at Cafe" (with its leading space) for a turn's place, "" for none."""
    return tr(lang).gettext(" at {place}").format(place=name) if name else ""


def arrival_text(name: str, side: str = "", lang: str = "en") -> str:
    """"You have arrived at Cafe, on your left." (``side`` left/right/ahead, or "" for none)."""
    t = tr(lang)
    if side == "left":
        text = t.gettext("You have arrived at {name}, on your left.")
    elif side == "right":
        text = t.gettext("You have arrived at {name}, on your right.")
    elif side == "ahead":
        text = t.gettext("You have arrived at {name}, straight ahead.")
    else:
        text = t.gettext("You have arrived at {name}.")
    return text.format(name=name)


def _decisions(route: Route) -> list[tuple[Turn, Turn | None]]:
    """Turns worth speaking, with the turn combined into each (or None)."""
    spoken = [t for t in route.turns if turn_class(t.angle_rad) != "straight" or t.branches > 2]
    out: list[tuple[Turn, Turn | None]] = []
    i = 0
    while i < len(spoken):
        t = spoken[i]
        nxt = spoken[i + 1] if i + 1 < len(spoken) else None
        if (nxt is not None and nxt.at_m - t.at_m < COMBINE_M
                and turn_class(t.angle_rad) != "straight" and turn_class(nxt.angle_rad) != "straight"):
            out.append((t, nxt))
            i += 2
        else:
            out.append((t, None))
            i += 1
    return out


def place_name(venue: Venue, node_id: str) -> str:
    """What a turn at ``node_id`` is spoken "at": the node's own name, else the name of the POI the
    author tied to it (the node's ``landmark``), else "". A POI that merely lies near never counts."""
    try:
        node = venue.node(node_id)
    except KeyError:
        return ""
    if node.name or not node.landmark:
        return node.name
    try:
        return venue.poi(node.landmark).name
    except KeyError:
        return ""


def _goal_poi(graph: VenueGraph, route: Route, venue: Venue, goal_ref: str | None) -> Poi | None:
    if goal_ref is not None:
        from runtime.venue.i18n import names_of

        ref = goal_ref.casefold()
        # (``venue`` may be localized: its POIs' names in one language, their i18n the others and
        # not the default's; the graph's venue has the default's)
        default = {p.id: p.name for p in graph.venue.pois}
        found = [p for p in venue.pois if p.id == goal_ref or ref in (n.casefold() for n in names_of(p))
                 or default.get(p.id, "").casefold() == ref]
        return found[0] if found else None
    for p in venue.pois:
        pos = graph.resolve(p.id)
        if pos.edge_id == route.goal.edge_id and abs(pos.offset_m - route.goal.offset_m) < 0.01:
            return p
    return None


def _walker_side(graph: VenueGraph, route: Route, poi: Poi) -> str:
    """The POI's side for the walker arriving: from where it lies when it is off the tape, else
    its declared side (relative to its edge walked from->to), flipped when that edge is walked
    backwards at the end of the route."""
    if poi.side not in ("left", "right"):
        return poi.side
    end = graph.route_point(route, route.length_m)
    dx, dy = poi.x_m - end.x_m, poi.y_m - end.y_m
    if math.hypot(dx, dy) >= 0.05:
        cross = math.cos(end.bearing_rad) * dy - math.sin(end.bearing_rad) * dx
        return "left" if cross > 0 else "right"
    last = route.pieces[-1] if route.pieces else None
    if last is not None and not last.forward and last.edge_id == graph.resolve(poi.id).edge_id:
        return "right" if poi.side == "left" else "left"
    return poi.side


def _arrival(graph: VenueGraph, route: Route, venue: Venue, goal_ref: str | None, lang: str) -> str:
    poi = _goal_poi(graph, route, venue, goal_ref)
    if poi is not None:
        return arrival_text(poi.name, _walker_side(graph, route, poi), lang=lang)
    at_node = route.goal.offset_m in (0.0, graph.length(route.goal.edge_id))
    node = route.nodes[-1] if route.nodes and at_node else ""
    name = (place_name(venue, node) or node) if node else ""
    return arrival_text(name, lang=lang) if name else tr(lang).gettext("You have arrived at your destination.")


def _messages(graph: VenueGraph, route: Route, venue: Venue) -> list[Instruction]:
    out = []
    for p in route.pieces:
        edge = venue.edge(p.edge_id)
        at_node = p.start_offset_m == 0.0 if p.forward else p.start_offset_m == graph.length(p.edge_id)
        text = edge.messages.forward if p.forward else edge.messages.backward
        if at_node and text:
            node = edge.from_node if p.forward else edge.to_node
            out.append(Instruction(p.start_m, "message", text, node))
    return out


def route_instructions(graph: VenueGraph, route: Route, venue: Venue | None = None,
                       goal_ref: str | None = None, lang: str | None = None) -> list[Instruction]:
    """The instructions for walking ``route``, in order along it.

    Args:
        graph: the venue's graph; route: the route; venue: defaults to ``graph.venue``.
        goal_ref: the place the user asked for (a POI id or name gives "on your left"); when
            None, a POI at the route's goal is found by position.
        lang: the language spoken (default: the venue's); the venue's own texts (names, messages)
            in it where the venue gives them (:func:`runtime.venue.i18n.localize`).
    """
    from runtime.venue.i18n import localize

    venue = venue or graph.venue
    lang = lang or venue.language
    venue = localize(venue, lang)
    t_ = tr(lang)
    out: list[Instruction] = []
    last_m = 0.0
    decisions = _decisions(route)
    for t, then in decisions:
        d = t.at_m - last_m
        place = place_words(place_name(venue, t.node_id), lang)
        if then is not None:
            phrase = turn_phrase(t.angle_rad, lang) + place + t_.gettext(", then {turn}").format(
                turn=_then_phrase(then.angle_rad, lang))
        elif turn_class(t.angle_rad) == "straight":
            phrase = t_.gettext("continue straight through the junction{place}").format(place=place)
        else:
            phrase = turn_phrase(t.angle_rad, lang) + place
        kind = "straight" if turn_class(t.angle_rad) == "straight" and then is None else "turn"
        text = t_.gettext("{when}, {instruction}.").format(when=distance_phrase(d, lang), instruction=phrase)
        out.append(Instruction(t.at_m, kind, text, t.node_id, t.angle_rad, d))
        last_m = (then or t).at_m
    first = round(decisions[0][0].at_m if decisions else route.length_m)
    start_text = (t_.ngettext("Follow the tape for {n} metre.", "Follow the tape for {n} metres.", first).format(n=first)
                  if first >= 1 else t_.gettext("Follow the tape."))
    start = Instruction(0.0, "start", start_text, route.nodes[0] if route.nodes else "")
    arrive = Instruction(route.length_m, "arrive", _arrival(graph, route, venue, goal_ref, lang),
                         route.nodes[-1] if route.nodes else "", 0.0, route.length_m - last_m)
    rank = {"start": 0, "turn": 1, "straight": 1, "message": 2, "arrive": 3}
    events = [start, *out, *_messages(graph, route, venue), arrive]
    return sorted(events, key=lambda i: (i.at_m if i.kind != "arrive" else math.inf, rank[i.kind]))
