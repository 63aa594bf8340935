"""The navigator's spoken sentences, apart from the turn wording (that is :mod:`wording`'s).

Every message is verb + direction + landmark where there is one ("Turn left now at Cafe";
"The tape is 40 centimetres to your left"). Distances are spoken in whole metres from 1 m up and in
tens of centimetres below. Sides are taken relative to the walker's heading h: with v the vector
from the walker to the thing, a = wrap(atan2(v) - h); |a| <= 45 deg is ahead, |a| >= 135 deg
behind, a > 0 left, a < 0 right.

Example::

    >>> distance_words(0.43), distance_words(1.0), distance_words(6.4)
    ('40 centimetres', '1 metre', '6 metres')
    >>> off_tape_text("left", 0.4)
    'The tape is 40 centimetres to your left.'
"""

from __future__ import annotations

import math

from runtime.guidance import wording

__all__ = [
    "BACK_ON_TAPE",
    "HOLD_UPRIGHT",
    "UNCERTAIN",
    "WHERE_OFF_ROUTE",
    "WHERE_UNKNOWN",
    "arrival_text",
    "at_poi_text",
    "distance_words",
    "lateral_side",
    "near_goal_text",
    "off_tape_text",
    "poi_text",
    "progress_text",
    "reroute_text",
    "side_of",
    "start_text",
    "straight_text",
    "tape_lost_text",
    "turn_far_text",
    "turn_near_text",
    "where_at_turn_text",
    "where_between_text",
    "where_left_text",
    "where_next_text",
    "where_no_more_turns_text",
    "where_planning_text",
    "wrong_way_text",
]

BACK_ON_TAPE = "You are back on the tape."
UNCERTAIN = "Position uncertain, walk on to the next marker."
HOLD_UPRIGHT = "Hold the phone upright, camera towards the floor."
WHERE_UNKNOWN = "Your position is not known yet. Keep following the tape."
WHERE_OFF_ROUTE = "You are off the route."
UNDER_YOU_M = 0.1  # [m] closer than this the tape is "right under the phone"
AHEAD_RAD = math.radians(45.0)  # [rad] within this of the heading: ahead
BEHIND_RAD = math.radians(135.0)  # [rad] beyond this from the heading: behind


def distance_words(distance_m: float) -> str:
    """A spoken distance: '40 centimetres', '1 metre', '12 metres'."""
    d = abs(float(distance_m))
    if d < 0.95:
        cm = max(10, int(round(d * 10.0)) * 10)
        return f"{cm} centimetres"
    m = int(round(d))
    return "1 metre" if m == 1 else f"{m} metres"


def side_of(heading_rad: float, from_xy: tuple[float, float], to_xy: tuple[float, float]) -> str:
    """Where ``to_xy`` is for a walker at ``from_xy`` facing ``heading_rad``: left/right/ahead/behind."""
    dx, dy = to_xy[0] - from_xy[0], to_xy[1] - from_xy[1]
    if math.hypot(dx, dy) < 1e-9:
        return "ahead"
    a = math.remainder(math.atan2(dy, dx) - heading_rad, 2.0 * math.pi)
    if abs(a) <= AHEAD_RAD:
        return "ahead"
    if abs(a) >= BEHIND_RAD:
        return "behind"
    return "left" if a > 0 else "right"


def lateral_side(bearing_rad: float, on_line_xy: tuple[float, float], thing_xy: tuple[float, float],
                 min_m: float = 0.3) -> str | None:
    """'left' or 'right' of a line walked along ``bearing_rad``; None when within ``min_m`` of it."""
    dx, dy = thing_xy[0] - on_line_xy[0], thing_xy[1] - on_line_xy[1]
    lateral = math.cos(bearing_rad) * dy - math.sin(bearing_rad) * dx  # + left
    if abs(lateral) < min_m:
        return None
    return "left" if lateral > 0 else "right"


def _at(landmark: str) -> str:
    return f" at {landmark}" if landmark else ""


def _sentence(text: str) -> str:
    text = text.strip()
    return text[:1].upper() + text[1:] + ("" if text.endswith((".", "!", "?")) else ".")


def turn_far_text(distance_m: float, phrase: str, landmark: str = "", then: str = "", about: bool = False) -> str:
    """'In 6 metres, turn left at Cafe, then bear right.' ('In about 6 metres' when ``about``)."""
    tail = f", then {then}" if then else ""
    return _sentence(f"In {'about ' if about else ''}{distance_words(max(distance_m, 1.0) if about else distance_m)}, "
                     f"{phrase}{_at(landmark)}{tail}")


def turn_near_text(phrase: str, landmark: str = "", then: str = "", then_m: float = math.nan) -> str:
    """'Turn left now at Cafe, then in 3 metres bear right.'"""
    tail = ""
    if then:
        tail = f", then in {distance_words(then_m)} {then}" if math.isfinite(then_m) else f", then {then}"
    return _sentence(f"{phrase} now{_at(landmark)}{tail}")


def straight_text(phrase: str, landmark: str = "") -> str:
    """Through a junction without turning: 'Continue straight on at Hall.'"""
    return _sentence(f"{phrase} on{_at(landmark)}")


def off_tape_text(side: str, distance_m: float) -> str:
    """Where the tape is: 'The tape is 40 centimetres to your left.'"""
    if distance_m < UNDER_YOU_M:
        return "The tape is right under you: sweep the phone slowly left and right."
    where = {"left": "to your left", "right": "to your right", "ahead": "ahead of you", "behind": "behind you"}[side]
    return f"The tape is {distance_words(distance_m)} {where}."


def tape_lost_text(side: str = "") -> str:
    """'Tape lost: sweep slowly left and right.' (+ ', starting to your left.' with a side)."""
    if side in ("left", "right"):
        return f"Tape lost: sweep slowly left and right, starting to your {side}."
    return "Tape lost: sweep slowly left and right."


def arrival_text(name: str, side: str) -> str:
    """'You have arrived at <name>, on your <side>.' ('straight ahead' when it is ahead).

    The wording is :func:`runtime.guidance.wording.arrival_text`, the same sentence the route
    preview and ``arianna route`` print; a destination just behind the walker counts as ahead.
    """
    return wording.arrival_text(name, "ahead" if side == "behind" else side)


def poi_text(name: str, side: str, description: str = "") -> str:
    """'You are passing <name>, on your left. <description>' (``side`` "" : no side is sure)."""
    if side == "behind":
        text = f"You have just passed {name}, behind you."
    elif side == "ahead":
        text = f"{name} is straight ahead."
    elif side in ("left", "right"):
        text = f"You are passing {name}, on your {side}."
    else:
        text = f"You are near {name}."
    return f"{text} {_sentence(description)}" if description.strip() else text


def at_poi_text(name: str, description: str = "") -> str:
    """'You are at <name>. <description>'"""
    text = f"You are at {name}."
    return f"{text} {_sentence(description)}" if description.strip() else text


def progress_text(residual_m: float, destination: str, about: bool = False) -> str:
    """'Keep walking straight on, 24 metres to <destination>.' ('about 24 metres' when ``about``)."""
    return f"Keep walking straight on, {'about ' if about else ''}{distance_words(residual_m)} to {destination}."


def near_goal_text(residual_m: float, destination: str) -> str:
    """'<destination> should be close, about 2 metres.' (arrival not sure enough to be said)."""
    return f"{_sentence(destination)[:-1]} should be close, about {distance_words(max(residual_m, 1.0))}."


def start_text(length_m: float, destination: str, first: str = "") -> str:
    """'Route to <destination>, 35 metres. Walk straight on along the tape.'"""
    lead = first or "Walk straight on along the tape."
    return f"Route to {destination}, {distance_words(length_m)}. {_sentence(lead)}"


def reroute_text(length_m: float, destination: str, turn_around: bool = False) -> str:
    """'You have left the route. New route to <destination>, 18 metres.' (+ 'Turn around.')"""
    text = f"You have left the route. New route to {destination}, {distance_words(length_m)}."
    return text + " Turn around." if turn_around else text


def wrong_way_text(destination: str) -> str:
    """'You are walking away from <destination>. Turn around.'"""
    return f"You are walking away from {destination}. Turn around."


# ---------------------------------------------------------------- "where am I" (the live page's button)
# The engine puts these together (GuidanceEngine.where_text) from what it is sure of under its own
# uncertainty rule; a place without a name is never named (no node id is ever spoken).


def where_between_text(from_name: str, to_name: str) -> str:
    """'You are on the tape between Entrance hall and East corridor.'"""
    return f"You are on the tape between {from_name} and {to_name}."


def where_next_text(distance_m: float, phrase: str, landmark: str = "", about: bool = False,
                    straight: bool = False) -> str:
    """The next turn: 'Next, in 6 metres, turn left at Cafe.'; a junction passed straight on:
    'Next, in 6 metres, a junction at Hall: continue straight on.' (``about``: 'in about 6 metres')."""
    dist = f"in {'about ' if about else ''}{distance_words(max(distance_m, 1.0) if about else distance_m)}"
    if straight:
        return f"Next, {dist}, a junction{_at(landmark)}: {phrase} on."
    return f"Next, {dist}, {phrase}{_at(landmark)}."


def where_at_turn_text(phrase: str, landmark: str = "", straight: bool = False) -> str:
    """At the next turn's junction: 'You are at Hall: turn left.' ('You are at a junction: ...' unnamed)."""
    where = landmark or "a junction"
    return f"You are at {where}: {phrase}{' on' if straight else ''}."


def where_planning_text(destination: str) -> str:
    """A destination just chosen, its route not planned yet (it is at the next pose): 'Planning the route to Cafe.'"""
    return f"Planning the route to {destination}."


def where_no_more_turns_text(destination: str) -> str:
    """'No more turns before Cafe.'"""
    return f"No more turns before {destination}."


def where_left_text(residual_m: float, destination: str, about: bool = False) -> str:
    """'16 metres to Cafe.' ('About 16 metres to Cafe.' when ``about``)."""
    return _sentence(f"{'about ' if about else ''}{distance_words(residual_m)} to {destination}")
