"""Server -> client messages of protocol 1 built from the runtime's values (PROTOCOL.md).

A guidance event becomes an ``event``: its Android haptic timings (off, on, off, ... ms) become a
``navigator.vibrate`` pattern (on, off, on, ... ms) with the name and loop index of the pattern.
"""

from __future__ import annotations

import math
from typing import Any

from runtime.guidance.haptics import PATTERNS
from runtime.values import GuidanceEvent

__all__ = ["event_message", "haptic_message", "priority_of", "HIGH_KINDS", "LOW_KINDS"]

# (across levels: the connector's texts come with "Position uncertain" right after them; as "normal"
# the page would cut the lift's call text for it: a high message never cuts another high one)
HIGH_KINDS = frozenset({"turn", "arrival", "off_tape", "wrong_way", "reroute", "uncertain", "hold_upright",
                        "approach", "connector", "level", "no_route"})
LOW_KINDS = frozenset({"poi", "progress"})
_BY_TIMINGS = {p.timings_ms: p for p in PATTERNS.values()}


def priority_of(kind: str) -> str:
    """``high`` (interrupts speech), ``low`` (may wait) or ``normal``."""
    return "high" if kind in HIGH_KINDS else "low" if kind in LOW_KINDS else "normal"


def haptic_message(timings_ms: tuple[int, ...]) -> dict[str, Any] | None:
    """``{name, pattern_ms, repeat}`` for ``navigator.vibrate``, or None for no vibration."""
    if not timings_ms or not any(timings_ms[1::2]):
        return None
    known = _BY_TIMINGS.get(tuple(timings_ms))
    repeat = known.repeat if known is not None else -1
    if timings_ms[0] == 0:
        pattern = list(timings_ms[1:])
        repeat = max(repeat - 1, 0) if repeat >= 0 else -1
    else:  # a leading pause: vibrate for 0 ms first
        pattern = [0, *timings_ms]
        repeat = repeat + 1 if repeat >= 0 else -1
    return {"name": known.name if known is not None else "custom", "pattern_ms": [int(v) for v in pattern],
            "repeat": repeat}


def event_message(ev: GuidanceEvent) -> dict[str, Any]:
    """The ``event`` message of one guidance event."""
    return {"type": "event", "t_s": round(ev.t_s, 3), "kind": ev.kind, "text": ev.text,
            "priority": priority_of(ev.extra.get("of", ev.kind) if ev.kind == "repeat" else ev.kind),
            "haptic": haptic_message(ev.haptic), "earcon": ev.earcon or None,
            "distance_left_m": round(ev.residual_m, 2) if math.isfinite(ev.residual_m) else None,
            "edge": ev.edge or None}
