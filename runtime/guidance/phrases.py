"""The navigator's spoken sentences, apart from the turn wording (that is :mod:`wording`'s).

Every message is verb + direction + landmark where there is one ("Turn left now at Cafe";
"The tape is 40 centimetres to your left"). Distances are spoken in whole metres from 1 m up and in
tens of centimetres below. Sides are taken relative to the walker's heading h: with v the vector
from the walker to the thing, a = wrap(atan2(v) - h); |a| <= 45 deg is ahead, |a| >= 135 deg
behind, a > 0 left, a < 0 right.

Every sentence takes ``lang`` (default English) and is translated through the gettext catalogues
of :mod:`runtime.guidance.i18n`: whole sentences with named placeholders, plurals with
``ngettext``, so that a translation reads as that language is spoken ("Il nastro è a 40
centimetri alla tua sinistra.").

Example::

    >>> distance_words(0.43), distance_words(1.0), distance_words(6.4)
    ('40 centimetres', '1 metre', '6 metres')
    >>> off_tape_text("left", 0.4)
    'The tape is 40 centimetres to your left.'
    >>> off_tape_text("left", 0.4, lang="it")
    'Il nastro è a 40 centimetri alla tua sinistra.'
"""

from __future__ import annotations

import math

from runtime.guidance import wording
from runtime.guidance.i18n import N_, tr

__all__ = [
    "BACK_ON_TAPE",
    "HOLD_UPRIGHT",
    "UNCERTAIN",
    "UNCERTAIN_NO_MARKER",
    "WHERE_OFF_ROUTE",
    "WHERE_TAPE_NOT_SEEN",
    "WHERE_TAPE_SEEN",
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
    "say",
    "side_of",
    "start_text",
    "straight_text",
    "tape_lost_text",
    "turn_around_text",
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

# constant sentences, in English; :func:`say` gives them in a language
BACK_ON_TAPE = N_("You are back on the tape.")
UNCERTAIN = N_("Position uncertain, walk on to the next marker.")
# said instead of UNCERTAIN when no marker is surely ahead on the route (after the last one, or a
# venue without markers): the walker is never sent looking for a marker that is not there
UNCERTAIN_NO_MARKER = N_("Position uncertain, keep following the tape.")
HOLD_UPRIGHT = N_("Hold the phone upright, camera towards the floor.")
WHERE_UNKNOWN = N_("Your position is not known yet. Keep following the tape.")
WHERE_OFF_ROUTE = N_("You are off the route.")
#: "where am I": what the camera's last frame showed (only said when that frame is recent)
WHERE_TAPE_SEEN = N_("The camera sees the tape.")
WHERE_TAPE_NOT_SEEN = N_("The camera does not see the tape now.")
UNDER_YOU_M = 0.1  # [m] closer than this the tape is "right under the phone"
AHEAD_RAD = math.radians(45.0)  # [rad] within this of the heading: ahead
BEHIND_RAD = math.radians(135.0)  # [rad] beyond this from the heading: behind


def say(message: str, lang: str = "en") -> str:
    """One of the constant sentences of this module (``UNCERTAIN``, ...) in ``lang``."""
    return tr(lang).gettext(message)


def distance_words(distance_m: float, lang: str = "en") -> str:
    """A spoken distance: '40 centimetres', '1 metre', '12 metres'."""
    t = tr(lang)
    d = abs(float(distance_m))
    if d < 0.95:
        cm = max(10, int(round(d * 10.0)) * 10)
        return t.ngettext("{n} centimetre", "{n} centimetres", cm).format(n=cm)
    m = int(round(d))
    return t.ngettext("{n} metre", "{n} metres", m).format(n=m)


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


def _sentence(text: str) -> str:
    text = text.strip()
    return text[:1].upper() + text[1:] + ("" if text.endswith((".", "!", "?")) else ".")


def turn_far_text(distance_m: float, phrase: str, landmark: str = "", then: str = "", about: bool = False,
                  lang: str = "en") -> str:
    """'In 6 metres, turn left at Cafe, then bear right.' ('In about 6 metres' when ``about``).

    ``phrase`` and ``then`` are turn phrases in ``lang`` (:func:`wording.turn_phrase`).
    """
    t = tr(lang)
    place = wording.place_words(landmark, lang)
    tail = t.gettext(", then {turn}").format(turn=then) if then else ""
    if about:
        text = t.gettext("In about {distance}, {turn}{place}{then}.")
    else:
        text = t.gettext("In {distance}, {turn}{place}{then}.")
    dist = distance_words(max(distance_m, 1.0) if about else distance_m, lang)
    return _sentence(text.format(distance=dist, turn=phrase, place=place, then=tail))


def turn_near_text(phrase: str, landmark: str = "", then: str = "", then_m: float = math.nan,
                   lang: str = "en") -> str:
    """'Turn left now at Cafe, then in 3 metres bear right.'"""
    t = tr(lang)
    tail = ""
    if then:
        tail = (t.gettext(", then in {distance} {turn}").format(distance=distance_words(then_m, lang), turn=then)
                if math.isfinite(then_m) else t.gettext(", then {turn}").format(turn=then))
    text = t.gettext("{turn} now{place}{then}.")
    return _sentence(text.format(turn=phrase, place=wording.place_words(landmark, lang), then=tail))


def straight_text(phrase: str, landmark: str = "", lang: str = "en") -> str:
    """Through a junction without turning: 'Continue straight on at Hall.'"""
    text = tr(lang).gettext("{turn} on{place}.")
    return _sentence(text.format(turn=phrase, place=wording.place_words(landmark, lang)))


def off_tape_text(side: str, distance_m: float, lang: str = "en") -> str:
    """Where the tape is: 'The tape is 40 centimetres to your left.'"""
    t = tr(lang)
    if distance_m < UNDER_YOU_M:
        return t.gettext("The tape is right under you: sweep the phone slowly left and right.")
    text = {"left": t.gettext("The tape is {distance} to your left."),
            "right": t.gettext("The tape is {distance} to your right."),
            "ahead": t.gettext("The tape is {distance} ahead of you."),
            "behind": t.gettext("The tape is {distance} behind you.")}[side]
    return text.format(distance=distance_words(distance_m, lang))


def tape_lost_text(side: str = "", lang: str = "en") -> str:
    """'Tape lost: sweep slowly left and right.' (+ ', starting to your left.' with a side)."""
    t = tr(lang)
    if side == "left":
        return t.gettext("Tape lost: sweep slowly left and right, starting to your left.")
    if side == "right":
        return t.gettext("Tape lost: sweep slowly left and right, starting to your right.")
    return t.gettext("Tape lost: sweep slowly left and right.")


def arrival_text(name: str, side: str, lang: str = "en") -> str:
    """'You have arrived at <name>, on your <side>.' ('straight ahead' when it is ahead).

    The wording is :func:`runtime.guidance.wording.arrival_text`, the same sentence the route
    preview and ``arianna route`` print; a destination just behind the walker counts as ahead.
    """
    return wording.arrival_text(name, "ahead" if side == "behind" else side, lang=lang)


def _with_description(text: str, description: str) -> str:
    return f"{text} {_sentence(description)}" if description.strip() else text


def poi_text(name: str, side: str, description: str = "", lang: str = "en") -> str:
    """'You are passing <name>, on your left. <description>' (``side`` "" : no side is sure)."""
    t = tr(lang)
    if side == "behind":
        text = t.gettext("You have just passed {name}, behind you.")
    elif side == "ahead":
        text = t.gettext("{name} is straight ahead.")
    elif side == "left":
        text = t.gettext("You are passing {name}, on your left.")
    elif side == "right":
        text = t.gettext("You are passing {name}, on your right.")
    else:
        text = t.gettext("You are near {name}.")
    return _with_description(text.format(name=name), description)


def at_poi_text(name: str, description: str = "", lang: str = "en") -> str:
    """'You are at <name>. <description>'"""
    return _with_description(tr(lang).gettext("You are at {name}.").format(name=name), description)


def progress_text(residual_m: float, destination: str, about: bool = False, lang: str = "en") -> str:
    """'Keep walking straight on, 24 metres to <destination>.' ('about 24 metres' when ``about``)."""
    t = tr(lang)
    text = (t.gettext("Keep walking straight on, about {distance} to {destination}.") if about
            else t.gettext("Keep walking straight on, {distance} to {destination}."))
    return text.format(distance=distance_words(residual_m, lang), destination=destination)


def near_goal_text(residual_m: float, destination: str, lang: str = "en") -> str:
    """'<destination> should be close, about 2 metres.' (arrival not sure enough to be said)."""
    text = tr(lang).gettext("{destination} should be close, about {distance}.")
    return _sentence(text.format(destination=destination, distance=distance_words(max(residual_m, 1.0), lang)))


def turn_around_text(lang: str = "en") -> str:
    """The first instruction when the walker starts facing away from the route."""
    return tr(lang).gettext("Turn around, then walk along the tape.")


def start_text(length_m: float, destination: str, first: str = "", lang: str = "en") -> str:
    """'Route to <destination>, 35 metres. Walk straight on along the tape.'"""
    t = tr(lang)
    lead = first or t.gettext("Walk straight on along the tape.")
    head = t.gettext("Route to {destination}, {distance}.").format(destination=destination,
                                                                 distance=distance_words(length_m, lang))
    return f"{head} {_sentence(lead)}"


def reroute_text(length_m: float, destination: str, turn_around: bool = False, lang: str = "en") -> str:
    """'You have left the route. New route to <destination>, 18 metres.' (+ 'Turn around.')"""
    t = tr(lang)
    text = t.gettext("You have left the route. New route to {destination}, {distance}.").format(
        destination=destination, distance=distance_words(length_m, lang))
    if not turn_around:
        return text
    return text + " " + t.gettext("Turn around.")


def wrong_way_text(destination: str, lang: str = "en") -> str:
    """'You are walking away from <destination>. Turn around.'"""
    return tr(lang).gettext("You are walking away from {destination}. Turn around.").format(destination=destination)


# ---------------------------------------------------------------- "where am I" (the live page's button)
# The engine puts these together (GuidanceEngine.where_text) from what it is sure of under its own
# uncertainty rule; a place without a name is never named (no node id is ever spoken).


def where_between_text(from_name: str, to_name: str, lang: str = "en", on_tape: bool = True) -> str:
    """'You are on the tape between Entrance hall and East corridor.'; ``on_tape`` False (the camera
    does not see the tape now): 'You are near the tape between ...' (the tracker puts the walker on
    that piece of the route, not necessarily on the tape itself)."""
    t = tr(lang)
    text = (t.gettext("You are on the tape between {start} and {end}.") if on_tape
            else t.gettext("You are near the tape between {start} and {end}."))
    return text.format(start=from_name, end=to_name)


def where_tape_text(tape_visible: bool | None, lang: str = "en") -> str:
    """'The camera sees the tape.' / 'The camera does not see the tape now.'; '' when not known
    (no camera, or no recent frame: nothing is claimed)."""
    if tape_visible is None:
        return ""
    return say(WHERE_TAPE_SEEN if tape_visible else WHERE_TAPE_NOT_SEEN, lang)


def where_next_text(distance_m: float, phrase: str, landmark: str = "", about: bool = False,
                    straight: bool = False, lang: str = "en") -> str:
    """The next turn: 'Next, in 6 metres, turn left at Cafe.'; a junction passed straight on:
    'Next, in 6 metres, a junction at Hall: continue straight on.' (``about``: 'in about 6 metres')."""
    t = tr(lang)
    if straight:
        text = (t.gettext("Next, in about {distance}, a junction{place}: {turn} on.") if about
                else t.gettext("Next, in {distance}, a junction{place}: {turn} on."))
    else:
        text = (t.gettext("Next, in about {distance}, {turn}{place}.") if about
                else t.gettext("Next, in {distance}, {turn}{place}."))
    dist = distance_words(max(distance_m, 1.0) if about else distance_m, lang)
    return _sentence(text.format(distance=dist, turn=phrase, place=wording.place_words(landmark, lang)))


def where_at_turn_text(phrase: str, landmark: str = "", straight: bool = False, lang: str = "en") -> str:
    """At the next turn's junction: 'You are at Hall: turn left.' ('You are at a junction: ...' unnamed)."""
    t = tr(lang)
    if landmark:
        text = t.gettext("You are at {place}: {turn} on.") if straight else t.gettext("You are at {place}: {turn}.")
    else:
        text = t.gettext("You are at a junction: {turn} on.") if straight else t.gettext("You are at a junction: {turn}.")
    return text.format(place=landmark, turn=phrase)


def where_planning_text(destination: str, lang: str = "en") -> str:
    """A destination just chosen, its route not planned yet (it is at the next pose): 'Planning the route to Cafe.'"""
    return tr(lang).gettext("Planning the route to {destination}.").format(destination=destination)


def where_no_more_turns_text(destination: str, lang: str = "en") -> str:
    """'No more turns before Cafe.'"""
    return tr(lang).gettext("No more turns before {destination}.").format(destination=destination)


def where_left_text(residual_m: float, destination: str, about: bool = False, lang: str = "en") -> str:
    """'16 metres to Cafe.' ('About 16 metres to Cafe.' when ``about``)."""
    t = tr(lang)
    text = t.gettext("About {distance} to {destination}.") if about else t.gettext("{distance} to {destination}.")
    return _sentence(text.format(distance=distance_words(residual_m, lang), destination=destination))
