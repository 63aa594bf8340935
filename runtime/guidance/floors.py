"""The spoken steps of a route across levels: the approach to a connector, what to do in it, leaving it.

Each tape leg is worded by :func:`~runtime.guidance.wording.route_instructions` on its level (the
one-floor wording, unchanged); a leg that ends at a connector does not "arrive" but approaches
it ("In 5 metres, the lift. The tape ends at its door."), said where its arrival would have been
announced (the last decision before it). At the connector (kind ``connector``, where the tape
ends) come what to do there and on leaving it:

- lift: its ``call`` text and the direction to call ("Press the up button."); inside, its
  ``buttons`` text and "Press the button for level 1, First floor."; leaving: the door's side.
- stairs: "18 steps up, handrail on your right." (the handrail side as walked; unknown counts
  and sides are not guessed: "the number of steps is not known").
- escalator, ramp: the direction, the level and the handrail.

What the phone says about the level it is on after a connector is the tracker's business (a
level is confirmed only by evidence); these are the route's instructions.

Example:
    >>> handrail_phrase("right", True), handrail_phrase("right", False), handrail_phrase("both", False)
    ('handrail on your right', 'handrail on your left', 'handrails on both sides')
"""

from __future__ import annotations

import dataclasses
import math

from runtime.guidance.i18n import tr
from runtime.guidance.wording import Instruction, route_instructions
from runtime.venue.levelroute import PROFILE_LABELS, ConnectorLeg, FloorLeg, LevelRoute, LevelRouter, NoRoute
from runtime.venue.i18n import localize
from runtime.venue.levels import level_phrase
from runtime.venue.model import Connector, Venue

__all__ = ["handrail_phrase", "approach_text", "connector_name", "connector_texts", "inside_lift_lead", "spoken_connector", "where_tape_starts", "next_bearing",
           "arrival_bearing", "facing_text", "no_route_text", "profile_label",
           "level_route_instructions", "MIN_RUN_M"]

MIN_RUN_M = 1.0  # [m] ends of stairs closer than this on the plan (a switchback stair): no direction said


def spoken_connector(venue: Venue | None, k: Connector) -> Connector:
    """``k`` as ``venue`` has it (a venue localized by :func:`runtime.venue.i18n.localize`: its
    texts in that language); ``k`` itself when the venue has none of that id."""
    if venue is None:
        return k
    return next((c for c in venue.connectors if c.id == k.id), k)


def connector_name(k: Connector, lang: str = "en") -> str:
    """The connector's name as spoken in ``lang``: the venue's name for it, else its kind's
    ("the lift", "l'ascensore")."""
    if k.name:
        return k.name
    t = tr(lang)
    return {"lift": t.gettext("the lift"), "stairs": t.gettext("the stairs"),
            "escalator": t.gettext("the escalator"), "ramp": t.gettext("the ramp")}.get(k.kind, k.kind)


def profile_label(profile: str, lang: str = "en") -> str:
    """How the page and the sentences name a route profile ("Lift only", "Solo ascensore")."""
    label = PROFILE_LABELS.get(profile)
    return tr(lang).gettext(label) if label else profile


def handrail_phrase(side: str, forward: bool, lang: str = "en") -> str:
    """The handrail as the walker has it ("" when the venue does not say)."""
    t = tr(lang)
    if side == "both":
        return t.gettext("handrails on both sides")
    if side == "none":
        return t.gettext("no handrail")
    if side in ("left", "right"):
        if not forward:
            side = "left" if side == "right" else "right"
        return t.gettext("handrail on your left") if side == "left" else t.gettext("handrail on your right")
    return ""


def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]


def approach_text(leg: ConnectorLeg, distance_m: float, about: bool = False, lang: str = "en",
                  venue: Venue | None = None) -> str:
    """"In 5 metres, the lift. The tape ends at its door." (its foot, for the others; "In about 5
    metres" when ``about``: the position is not known to a metre); the connector named as
    ``venue`` (localized to ``lang``) names it."""
    t = tr(lang)
    k = spoken_connector(venue, leg.connector)
    name = connector_name(k, lang)
    if k.kind == "lift":
        where = t.gettext("The tape ends at its door.")
    elif leg.rise_m > 0:
        where = t.gettext("The tape ends at its foot.")
    elif leg.rise_m < 0:
        where = t.gettext("The tape ends at its top.")
    else:
        where = t.gettext("The tape ends at it.")
    n = round(max(distance_m, 1.0) if about else distance_m)
    if n <= 0:
        lead = _cap(t.gettext("{name} is here.").format(name=name))
    elif about:
        lead = t.ngettext("In about {n} metre, {name}.", "In about {n} metres, {name}.", n).format(n=n, name=name)
    else:
        lead = t.ngettext("In {n} metre, {name}.", "In {n} metres, {name}.", n).format(n=n, name=name)
    return f"{lead} {where}"


def _or_list(names: list[str], lang: str) -> str:
    """"the stairs", "the stairs or the escalator", "a, b or c"."""
    if len(names) == 1:
        return names[0]
    return tr(lang).gettext("{some} or {last}").format(some=", ".join(names[:-1]), last=names[-1])


def no_route_text(venue: Venue, err: NoRoute, destination: str, profile: str, lang: str = "en") -> str:
    """What a visitor is told when no route meets their needs, and what they can do: "There is no
    route to Map room that meets your route needs, Lift only: Map room is on level 1, First floor,
    and from level 0, Ground floor, the only way up is by the stairs or the escalator. Choose
    other route needs or another destination, or ask the staff for help." (``destination``: its
    spoken name; ``profile``: the profile asked for, named as the page names it)."""
    t = tr(lang)
    if err.disconnected or not err.goal_level or not err.start_level:
        return t.gettext("There is no route along the tapes from here to {destination}. Choose another destination, "
                         "or ask the staff for help.").format(destination=destination)
    goal, start = venue.level(err.goal_level), venue.level(err.start_level)
    if not err.avoided:
        return t.gettext("There is no route to {destination}: {destination} is on {level}, and nothing leads to that "
                         "floor from here. Ask the staff for help.").format(destination=destination,
                                                                          level=level_phrase(goal, lang))
    names: list[str] = []
    for k in err.avoided:
        name = connector_name(spoken_connector(venue, k), lang)
        if name not in names:
            names.append(name)
    here = (t.gettext("from {level}").format(level=level_phrase(start, lang)) if len(err.reach) <= 1
            else t.gettext("from the floors it reaches"))
    fields = dict(destination=destination, needs=profile_label(profile, lang), level=level_phrase(goal, lang),
                  start=here, ways=_or_list(names, lang))
    if goal.ordinal > start.ordinal:
        text = t.gettext("There is no route to {destination} that meets your route needs, {needs}: {destination} is on "
                         "{level}, and {start}, the only way up is by {ways}.")
    else:
        text = t.gettext("There is no route to {destination} that meets your route needs, {needs}: {destination} is on "
                         "{level}, and {start}, the only way down is by {ways}.")
    tail = t.gettext("Choose other route needs or another destination, or ask the staff for help.")
    return f"{text.format(**fields)} {tail}"


def _way(leg: ConnectorLeg) -> str:
    return "up" if leg.levels > 0 or leg.rise_m > 0 else "down"


def where_tape_starts(venue: Venue, leg: ConnectorLeg, out_bearing_rad: float | None) -> str:
    """Where the tape is at the end of stairs, an escalator or a ramp, from the plan: "ahead",
    "behind", "left", "right", or "" when it cannot be told (no next tape, or ends closer than
    ``MIN_RUN_M`` on the plan, as a switchback stair's are)."""
    run = _run_bearing(venue, leg)
    if out_bearing_rad is None or run is None:
        return ""
    return _side(out_bearing_rad - run)


def _run_bearing(venue: Venue, leg: ConnectorLeg) -> float | None:
    """The bearing on the plan from the connector's entry end to its exit end; None when the ends
    are closer than ``MIN_RUN_M`` (a switchback stair: no direction can be told)."""
    a, b = venue.node(leg.enter), venue.node(leg.leave)
    if math.hypot(b.x_m - a.x_m, b.y_m - a.y_m) < MIN_RUN_M:
        return None
    return math.atan2(b.y_m - a.y_m, b.x_m - a.x_m)


def _side(turn_rad: float) -> str:
    """A turn as "ahead" (within 45 degrees), "behind" (beyond 135), "left" or "right"."""
    turn = math.remainder(turn_rad, 2.0 * math.pi)
    if abs(turn) <= math.radians(45.0):
        return "ahead"
    if abs(turn) >= math.radians(135.0):
        return "behind"
    return "left" if turn > 0 else "right"


def arrival_bearing(venue: Venue, node_id: str) -> float | None:
    """The walking direction on reaching ``node_id`` along its one tape (a connector's end is a tape
    end); None when it has no tape or several."""
    edges = [e for e in venue.edges if node_id in (e.from_node, e.to_node)]
    if len(edges) != 1:
        return None
    e = edges[0]
    other = e.to_node if e.from_node == node_id else e.from_node
    n, o = venue.node(node_id), venue.node(other)
    pts = [(o.x_m, o.y_m)] + list(e.points if e.to_node == node_id else reversed(e.points))
    px, py = pts[-1]
    if math.hypot(n.x_m - px, n.y_m - py) < 1e-9:
        return None
    return math.atan2(n.y_m - py, n.x_m - px)


def facing_text(venue: Venue, leg: ConnectorLeg, lang: str = "en") -> str:
    """Stairs, an escalator or a ramp not ahead of the walker at the tape's end, from the plan:
    "Turn around: the stairs go down behind you." (or on the left / right); "" when they are
    ahead, for a lift, or when it cannot be told (no single tape into the end, or ends closer
    than ``MIN_RUN_M`` on the plan)."""
    k = spoken_connector(venue, leg.connector)
    if k.kind == "lift":
        return ""
    into = arrival_bearing(venue, leg.enter)
    run = _run_bearing(venue, leg)
    if into is None or run is None:
        return ""
    side = _side(run - into)
    if side == "ahead":
        return ""
    t = tr(lang)
    up = _way(leg) == "up"
    if k.kind == "stairs":  # (English: "the stairs go", "the escalator goes")
        what = t.gettext("{name} go up") if up else t.gettext("{name} go down")
    else:
        what = t.gettext("{name} goes up") if up else t.gettext("{name} goes down")
    what = what.format(name=connector_name(k, lang))
    if side == "behind":
        return t.gettext("Turn around: {what} behind you.").format(what=what)
    if side == "left":
        return t.gettext("Turn left: {what} on your left.").format(what=what)
    return t.gettext("Turn right: {what} on your right.").format(what=what)


def _starts_again(where: str, lang: str) -> str:
    """"the tape starts again ahead of you" / "turn around: the tape starts again behind you" / ..."""
    t = tr(lang)
    if where == "ahead":
        return t.gettext("the tape starts again ahead of you")
    if where == "behind":
        return t.gettext("turn around: the tape starts again behind you")
    if where == "left":
        return t.gettext("the tape starts again on your left")
    if where == "right":
        return t.gettext("the tape starts again on your right")
    return t.gettext("the tape starts again")


def _lift_leave(door: str, lang: str) -> str:
    t = tr(lang)
    if door == "behind":
        return t.gettext("turn around and leave the lift by the door behind you")
    if door == "ahead":
        return t.gettext("leave the lift by the door ahead of you, opposite the one you came in by")
    if door == "left":
        return t.gettext("leave the lift by the door on your left")
    if door == "right":
        return t.gettext("leave the lift by the door on your right")
    return t.gettext("leave the lift")


def inside_lift_lead(lang: str = "en", sure: bool = True) -> str:
    """How the lift's inside text begins: "Inside the lift:", or "Once inside the lift:" when the
    rider is not known to be in the car yet."""
    t = tr(lang)
    return t.gettext("Inside the lift:") if sure else t.gettext("Once inside the lift:")


def connector_texts(venue: Venue, leg: ConnectorLeg, out_bearing_rad: float | None = None,
                    lang: str = "en") -> list[str]:
    """What is said at a connector, in order: at its start, inside it, on leaving it.

    ``out_bearing_rad``: the walking direction of the tape after it (stairs, escalator, ramp: where
    it starts is said, :func:`where_tape_starts`). ``venue`` localized to ``lang``
    (:func:`runtime.venue.i18n.localize`): the venue's own texts of the connector and the levels
    in that language where it has them."""
    t = tr(lang)
    k = spoken_connector(venue, leg.connector)
    name = connector_name(k, lang)
    there = where_tape_starts(venue, leg, out_bearing_rad) if k.kind != "lift" else ""
    to = level_phrase(venue.level(leg.to_level), lang)
    up = _way(leg) == "up"
    extra = [k.text.strip()] if k.text.strip() else []
    if k.kind == "lift":
        call = t.gettext("Press the up button to call it.") if up else t.gettext("Press the down button to call it.")
        at = _cap(t.gettext("At {name}.").format(name=name))
        out = [" ".join(x for x in (at, k.call.strip(), call) if x)]
        press = t.gettext("Press the button for {level}.").format(level=to)
        out.append(" ".join(x for x in (inside_lift_lead(lang), k.buttons.strip(), press) if x))
        out.extend(extra)
        # The way out first, then "leave": said the other way round ("leave the lift; turn around")
        # a rider who follows it in order steps out and then faces back into the car.
        out.append(t.gettext("When the doors open at {level}, {leave}. The tape starts at the door.").format(
            level=to, leave=_lift_leave(k.door, lang)))
        return out
    forward = leg.enter == k.nodes[0]
    rail = handrail_phrase(k.handrail, forward, lang)
    face = facing_text(venue, leg, lang)
    face = face + " " if face else ""
    again = _starts_again(there, lang)
    if k.kind == "stairs":
        if k.steps:
            count = (t.ngettext("{n} step up", "{n} steps up", k.steps) if up
                     else t.ngettext("{n} step down", "{n} steps down", k.steps)).format(n=k.steps)
        else:
            count = (t.gettext("the stairs go up; the number of steps is not known") if up
                     else t.gettext("the stairs go down; the number of steps is not known"))
        what = ", ".join(x for x in (count, rail) if x)
        out = [face + _cap(t.gettext("{name} to {level}: {what}.").format(name=name, level=to, what=what))]
        out.extend(extra)
        out.append(t.gettext("At the top of the stairs, {then}.").format(then=again) if up
                   else t.gettext("At the bottom of the stairs, {then}.").format(then=again))
        return out
    rail = t.gettext(", {handrail}").format(handrail=rail) if rail else ""
    if k.kind == "escalator":
        head = (t.gettext("{name}, going up to {level}{handrail}.") if up
                else t.gettext("{name}, going down to {level}{handrail}."))
        out = [face + _cap(head.format(name=name, level=to, handrail=rail)) + " "
               + t.gettext("Step on when you feel the steps moving.")]
        out.extend(extra)
        out.append(t.gettext("Step off at the top; {then}.").format(then=again) if up
                   else t.gettext("Step off at the bottom; {then}.").format(then=again))
        return out
    head = t.gettext("{name}, up to {level}{handrail}.") if up else t.gettext("{name}, down to {level}{handrail}.")
    out = [face + _cap(head.format(name=name, level=to, handrail=rail))]
    out.extend(extra)
    out.append(t.gettext("At the top of the ramp, {then}.").format(then=again) if up
               else t.gettext("At the bottom of the ramp, {then}.").format(then=again))
    return out


def next_bearing(router: LevelRouter, legs, i: int) -> float | None:
    """The walking direction where the tape leg after ``legs[i]`` (a connector) starts, None without one."""
    nxt = legs[i + 1] if i + 1 < len(legs) else None
    if not isinstance(nxt, FloorLeg) or nxt.route.length_m <= 0.0:
        return None
    return router.graph(nxt.level).route_point(nxt.route, 0.0).bearing_rad


def level_route_instructions(router: LevelRouter, route: LevelRoute, goal_ref: str | None = None,
                             lang: str = "en") -> list[Instruction]:
    """Every instruction of a route across levels, in walking order, in ``lang``; ``at_m`` counts
    tape metres from the start (a connector adds none)."""
    venue = localize(router.venue, lang)
    out: list[Instruction] = []
    legs = route.legs
    for i, leg in enumerate(legs):
        if isinstance(leg, FloorLeg):
            view = router.graph(leg.level).venue
            last = i == len(legs) - 1
            steps = route_instructions(router.graph(leg.level), leg.route, view, goal_ref=goal_ref if last else None,
                                       lang=lang)
            for s in steps:
                if s.kind == "arrive" and not last:
                    nxt = legs[i + 1]
                    assert isinstance(nxt, ConnectorLeg)
                    out.append(Instruction(leg.start_m + s.at_m, "approach", approach_text(nxt, s.distance_m, lang=lang, venue=venue),
                                           nxt.enter, 0.0, s.distance_m))
                    continue
                out.append(dataclasses.replace(s, at_m=s.at_m + leg.start_m))
        else:
            assert isinstance(leg, ConnectorLeg)
            for text in connector_texts(venue, leg, next_bearing(router, legs, i), lang=lang):
                out.append(Instruction(leg.at_m, "connector", text, leg.enter))
    return out
