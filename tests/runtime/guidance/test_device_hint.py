"""The "hold the phone upright" hint: said when the screen orientation stays unknown while the phone is
held between two ways or keeps turning (the camera is not looked at then), not for a flat phone."""

from __future__ import annotations

import math

from guidance_helpers import pose_at

from runtime.guidance.engine import HOLD_HINT_AFTER_S, HOLD_HINT_REPEAT_S, GuidanceEngine
from runtime.pdr.orientation import OrientationEstimate


def _hints(graph, estimates):
    engine = GuidanceEngine(graph, "cafe")
    out = []
    for t_s, est in estimates:
        out += engine.device_hint(pose_at(t_s, 0.0, 1.0, math.pi / 2, 0.2), est)
    return out


def test_a_phone_held_between_two_ways_is_told_to_hold_it_upright_and_reminded(hall):
    est = OrientationEstimate(2.0, "unknown", 0, "turning", unknown_since_s=2.0)
    hints = _hints(hall, [(2.0 + 0.1 * i, est) for i in range(400)])  # 40 s
    assert [h.text for h in hints] == ["Hold the phone upright, camera towards the floor."] * 2
    assert hints[0].t_s >= 2.0 + HOLD_HINT_AFTER_S - 1e-9 and hints[0].t_s < 2.0 + HOLD_HINT_AFTER_S + 0.15
    assert hints[1].t_s - hints[0].t_s >= HOLD_HINT_REPEAT_S - 1e-9
    assert hints[0].kind == "hold_upright" and hints[0].earcon == "alert" and hints[0].haptic


def test_no_hint_when_known_flat_or_only_briefly_unknown(hall):
    known = OrientationEstimate(0.0, "upside-down", 2)
    flat = OrientationEstimate(0.0, "unknown", 2, "flat", unknown_since_s=0.0)
    brief = OrientationEstimate(0.0, "unknown", 0, "turning", unknown_since_s=0.0)
    assert _hints(hall, [(0.1 * i, known) for i in range(300)]) == []
    assert _hints(hall, [(0.1 * i, flat) for i in range(300)]) == []
    assert _hints(hall, [(0.1 * i, brief) for i in range(int(HOLD_HINT_AFTER_S * 10) - 2)]) == []
