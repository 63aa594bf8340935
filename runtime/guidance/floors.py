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

from runtime.guidance.wording import Instruction, distance_phrase, route_instructions
from runtime.venue.levelroute import PROFILE_LABELS, ConnectorLeg, FloorLeg, LevelRoute, LevelRouter, NoRoute
from runtime.venue.levels import level_phrase
from runtime.venue.model import Venue

__all__ = ["handrail_phrase", "approach_text", "connector_texts", "where_tape_starts", "next_bearing", "arrival_bearing",
           "facing_text", "no_route_text",
           "level_route_instructions", "MIN_RUN_M"]

MIN_RUN_M = 1.0  # [m] ends of stairs closer than this on the plan (a switchback stair): no direction said


def handrail_phrase(side: str, forward: bool) -> str:
    """The handrail as the walker has it ("" when the venue does not say)."""
    if side == "both":
        return "handrails on both sides"
    if side == "none":
        return "no handrail"
    if side in ("left", "right"):
        if not forward:
            side = "left" if side == "right" else "right"
        return f"handrail on your {side}"
    return ""


def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]


def approach_text(leg: ConnectorLeg, distance_m: float, about: bool = False) -> str:
    """"In 5 metres, the lift. The tape ends at its door." (its foot, for the others; "In about 5
    metres" when ``about``: the position is not known to a metre)."""
    k = leg.connector
    where = "its door" if k.kind == "lift" else "its foot" if leg.rise_m > 0 else "its top" if leg.rise_m < 0 else "it"
    head = distance_phrase(max(distance_m, 1.0) if about else distance_m)
    if about and head.startswith("In "):
        head = "In about " + head[3:]
    lead = f"{head}, {k.spoken_name}" if head != "Now" else _cap(k.spoken_name) + " is here"
    return f"{lead}. The tape ends at {where}."


def no_route_text(venue: Venue, err: NoRoute, destination: str, profile: str) -> str:
    """What a visitor is told when no route meets their needs, and what they can do: "There is no
    route to Map room that meets your route needs, Lift only: Map room is on level 1, First floor,
    and from level 0, Ground floor, the only way up is by the stairs or the escalator. Choose
    other route needs or another destination, or ask the staff for help." (``destination``: its
    spoken name; ``profile``: the profile asked for, named as the page names it)."""
    label = PROFILE_LABELS.get(profile, profile)
    tail = "Choose other route needs or another destination, or ask the staff for help."
    if err.disconnected or not err.goal_level or not err.start_level:
        return f"There is no route along the tapes from here to {destination}. Choose another destination, or ask the staff for help."
    goal, start = venue.level(err.goal_level), venue.level(err.start_level)
    where = f"{destination} is on {level_phrase(goal)}"
    if not err.avoided:
        return (f"There is no route to {destination}: {where}, and nothing leads to that floor from here. "
                "Ask the staff for help.")
    names: list[str] = []
    for k in err.avoided:
        if k.spoken_name not in names:
            names.append(k.spoken_name)
    ways = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]
    way = "up" if goal.ordinal > start.ordinal else "down"
    here = f"from {level_phrase(start)}" if len(err.reach) <= 1 else "from the floors it reaches"
    return (f"There is no route to {destination} that meets your route needs, {label}: {where}, and {here}, "
            f"the only way {way} is by {ways}. {tail}")


def _way(leg: ConnectorLeg) -> str:
    return "up" if leg.levels > 0 or leg.rise_m > 0 else "down"


def where_tape_starts(venue: Venue, leg: ConnectorLeg, out_bearing_rad: float | None) -> str:
    """Where the tape is at the end of stairs, an escalator or a ramp, from the plan: "ahead",
    "behind", "left", "right", or "" when it cannot be told (no next tape, or ends closer than
    ``MIN_RUN_M`` on the plan, as a switchback stair's are)."""
    a, b = venue.node(leg.enter), venue.node(leg.leave)
    if out_bearing_rad is None or math.hypot(b.x_m - a.x_m, b.y_m - a.y_m) < MIN_RUN_M:
        return ""
    turn = math.remainder(out_bearing_rad - math.atan2(b.y_m - a.y_m, b.x_m - a.x_m), 2.0 * math.pi)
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


def facing_text(venue: Venue, leg: ConnectorLeg) -> str:
    """Stairs, an escalator or a ramp not ahead of the walker at the tape's end, from the plan:
    "Turn around: the stairs go down behind you." (or on the left / right); "" when they are
    ahead, for a lift, or when it cannot be told (no single tape into the end, or ends closer
    than ``MIN_RUN_M`` on the plan)."""
    k = leg.connector
    if k.kind == "lift":
        return ""
    a, b = venue.node(leg.enter), venue.node(leg.leave)
    into = arrival_bearing(venue, leg.enter)
    if into is None or math.hypot(b.x_m - a.x_m, b.y_m - a.y_m) < MIN_RUN_M:
        return ""
    turn = math.remainder(math.atan2(b.y_m - a.y_m, b.x_m - a.x_m) - into, 2.0 * math.pi)
    verb = "go" if k.kind == "stairs" else "goes"
    what = f"{k.spoken_name} {verb} {_way(leg)}"
    if abs(turn) <= math.radians(45.0):
        return ""
    if abs(turn) >= math.radians(135.0):
        return f"Turn around: {what} behind you."
    return f"Turn left: {what} on your left." if turn > 0 else f"Turn right: {what} on your right."


def _starts_again(where: str) -> str:
    """"the tape starts again ahead of you" / "turn around: the tape starts again behind you" / ..."""
    return {"ahead": "the tape starts again ahead of you", "behind": "turn around: the tape starts again behind you",
            "left": "the tape starts again on your left", "right": "the tape starts again on your right"}.get(
        where, "the tape starts again")


def connector_texts(venue: Venue, leg: ConnectorLeg, out_bearing_rad: float | None = None) -> list[str]:
    """What is said at a connector, in order: at its start, inside it, on leaving it.

    ``out_bearing_rad``: the walking direction of the tape after it (stairs, escalator, ramp: where
    it starts is said, :func:`where_tape_starts`)."""
    k = leg.connector
    there = where_tape_starts(venue, leg, out_bearing_rad) if k.kind != "lift" else ""
    to = level_phrase(venue.level(leg.to_level))
    way = _way(leg)
    extra = [k.text.strip()] if k.text.strip() else []
    if k.kind == "lift":
        out = [" ".join(x for x in (f"At {k.spoken_name}.", k.call.strip(), f"Press the {way} button to call it.") if x)]
        out.append(" ".join(x for x in ("Inside the lift:", k.buttons.strip(), f"Press the button for {to}.") if x))
        out.extend(extra)
        # The way out first, then "leave": said the other way round ("leave the lift; turn around")
        # a rider who follows it in order steps out and then faces back into the car.
        leave = {"behind": "turn around and leave the lift by the door behind you",
                 "ahead": "leave the lift by the door ahead of you, opposite the one you came in by",
                 "left": "leave the lift by the door on your left",
                 "right": "leave the lift by the door on your right"}.get(k.door, "leave the lift")
        out.append(f"When the doors open at {to}, {leave}. The tape starts at the door.")
        return out
    forward = leg.enter == k.nodes[0]
    rail = handrail_phrase(k.handrail, forward)
    face = facing_text(venue, leg)
    face = face + " " if face else ""
    if k.kind == "stairs":
        count = f"{k.steps} steps {way}" if k.steps else f"the stairs go {way}; the number of steps is not known"
        out = [face + f"{_cap(k.spoken_name)} to {to}: " + ", ".join(x for x in (count, rail) if x) + "."]
        end = "top" if way == "up" else "bottom"
        out.extend(extra)
        out.append(f"At the {end} of the stairs, {_starts_again(there)}.")
        return out
    if k.kind == "escalator":
        out = [face + f"{_cap(k.spoken_name)}, going {way} to {to}" + (f", {rail}" if rail else "")
               + ". Step on when you feel the steps moving."]
        out.extend(extra)
        out.append(f"Step off at the {'top' if way == 'up' else 'bottom'}; {_starts_again(there)}.")
        return out
    out = [face + f"{_cap(k.spoken_name)}, {way} to {to}" + (f", {rail}" if rail else "") + "."]
    out.extend(extra)
    out.append(f"At the {'top' if way == 'up' else 'bottom'} of the ramp, {_starts_again(there)}.")
    return out


def next_bearing(router: LevelRouter, legs, i: int) -> float | None:
    """The walking direction where the tape leg after ``legs[i]`` (a connector) starts, None without one."""
    nxt = legs[i + 1] if i + 1 < len(legs) else None
    if not isinstance(nxt, FloorLeg) or nxt.route.length_m <= 0.0:
        return None
    return router.graph(nxt.level).route_point(nxt.route, 0.0).bearing_rad


def level_route_instructions(router: LevelRouter, route: LevelRoute, goal_ref: str | None = None) -> list[Instruction]:
    """Every instruction of a route across levels, in walking order; ``at_m`` counts tape metres
    from the start (a connector adds none)."""
    venue = router.venue
    out: list[Instruction] = []
    legs = route.legs
    for i, leg in enumerate(legs):
        if isinstance(leg, FloorLeg):
            view = router.graph(leg.level).venue
            last = i == len(legs) - 1
            steps = route_instructions(router.graph(leg.level), leg.route, view, goal_ref=goal_ref if last else None)
            for s in steps:
                if s.kind == "arrive" and not last:
                    nxt = legs[i + 1]
                    assert isinstance(nxt, ConnectorLeg)
                    out.append(Instruction(leg.start_m + s.at_m, "approach", approach_text(nxt, s.distance_m),
                                           nxt.enter, 0.0, s.distance_m))
                    continue
                out.append(dataclasses.replace(s, at_m=s.at_m + leg.start_m))
        else:
            assert isinstance(leg, ConnectorLeg)
            for text in connector_texts(venue, leg, next_bearing(router, legs, i)):
                out.append(Instruction(leg.at_m, "connector", text, leg.enter))
    return out
