"""Turn prompts along a route: "In 6 metres, turn left" and "Turn left now", combined when close.

Every node the route passes with |angle| >= ``straight_deg`` gets a far prompt once the remaining
distance r = at_m - along_m is within ``turn_far_m`` (spoken with r rounded to whole metres) and a
near prompt within ``turn_near_m``; a junction passed straight on (more than two branches) gets a
near prompt only. If the next prompted turn follows within ``combine_turns_m``, it is said in the
same sentence ("..., then bear right") and its own far prompt is dropped; its near prompt stays.
Wording of the turn itself: :func:`runtime.guidance.wording.turn_phrase`, the one place for it.
The landmark spoken with a turn is the node's name, else the POI the author tied to the node
(``landmark``); a POI that merely lies near never names a turn ("turn right at Reading room" at an
unnamed corner, then "You have arrived at Reading room" 3 m later, misled).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from runtime.guidance import phrases
from runtime.guidance.config import GuidanceConfig
from runtime.guidance.wording import place_name, turn_phrase
from runtime.venue.graph import Route, Turn
from runtime.venue.model import Venue

__all__ = ["FAR", "NEAR", "Prompt", "PromptedTurn", "TurnPrompter"]

FAR, NEAR = "far", "near"
MISSED_M = 0.5  # [m] a turn this far behind the walker is no longer prompted


@dataclass(frozen=True, slots=True)
class PromptedTurn:
    """A turn of the route that is prompted, with its wording."""

    turn: Turn
    phrase: str
    landmark: str
    near_only: bool


@dataclass(frozen=True, slots=True)
class Prompt:
    """A prompt due now: which turn, which stage, and the sentence."""

    index: int
    stage: str
    text: str
    turn: Turn


def _landmark(venue: Venue, turn: Turn) -> str:
    """The node's own name, else the name of the POI the author tied to it (``landmark``), else ""."""
    return place_name(venue, turn.node_id)


def prompted_turns(venue: Venue, route: Route, config: GuidanceConfig, lang: str = "en") -> list[PromptedTurn]:
    """The turns of ``route`` that get prompts, in route order, worded in ``lang``."""
    out = []
    for turn in route.turns:
        straight = abs(turn.angle_rad) < config.straight_rad
        if straight and turn.branches <= 2:
            continue
        out.append(PromptedTurn(turn, turn_phrase(turn.angle_rad, lang), _landmark(venue, turn), near_only=straight))
    return out


class TurnPrompter:
    """Which turn prompts are due as the walker advances along one route."""

    def __init__(self, venue: Venue, route: Route, config: GuidanceConfig, lang: str = "en") -> None:
        self.config = config
        self.lang = lang
        self.turns = prompted_turns(venue, route, config, lang)
        self.done: set[tuple[int, str]] = set()

    def _then(self, i: int) -> tuple[str, float]:
        """The phrase and gap [m] of the turn following turn ``i`` closely, ('', nan) if none."""
        if i + 1 >= len(self.turns):
            return "", math.nan
        gap_m = self.turns[i + 1].turn.at_m - self.turns[i].turn.at_m
        if gap_m > self.config.combine_turns_m:
            return "", math.nan
        return self.turns[i + 1].phrase, gap_m

    def _text(self, i: int, stage: str, remaining_m: float, about: bool) -> str:
        t = self.turns[i]
        if t.near_only:
            return phrases.straight_text(t.phrase, t.landmark, lang=self.lang)
        then, gap_m = self._then(i)
        if then:
            self.done.add((i + 1, FAR))
        if stage == FAR or about:  # unsure where the walker is: never "now", a distance "about"
            return phrases.turn_far_text(remaining_m, t.phrase, t.landmark, then, about=about, lang=self.lang)
        return phrases.turn_near_text(t.phrase, t.landmark, then, gap_m, lang=self.lang)

    def due(self, along_m: float, lead_m: float = 0.0, about: bool = False) -> list[Prompt]:
        """Prompts to give at ``along_m``; each is returned once (then marked done).

        ``lead_m``: every prompt this much earlier (the position's uncertainty); ``about``: the
        distances are spoken "about N metres" and the near prompt is no "now".
        """
        out: list[Prompt] = []
        cfg = self.config
        for i, t in enumerate(self.turns):
            remaining_m = t.turn.at_m - along_m
            if remaining_m > cfg.turn_far_m + lead_m:
                break
            if remaining_m < -MISSED_M:
                self.done.update({(i, FAR), (i, NEAR)})
                continue
            if remaining_m <= cfg.turn_near_m + lead_m:
                stage = NEAR
                self.done.add((i, FAR))
            elif t.near_only:
                continue
            else:
                stage = FAR
            if (i, stage) in self.done:
                continue
            self.done.add((i, stage))
            out.append(Prompt(i, stage, self._text(i, stage, remaining_m, about), t.turn))
        return out
