"""The table and the targets of ``arianna bench --venue-size`` (figures of :mod:`bench_venue`).

Targets (issue 23), judged on what was measured: on a venue of 50 000 edges or more, load +
validate < 10 s (judged twice: validated in full, as the first command after an edit pays it, and
from the validation cache, as every later command does), graph build < 5 s, map-matcher build < 5 s, update p99 < 1 ms, peak memory
< 500 MB; on a 1 000-edge campus, every figure within 1.5x of the demo museum's (memory, whose
floor is the interpreter and its imports, too; "candidates per pose" describes the venue's density
and is not judged). The stages linear in the venue (load, validate, graph, route, matcher build:
``bench_venue.PER_EDGE``) are compared per 1 000 edges, the per-query figures and memory as they
are. A target whose figure is missing fails.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from runtime.evaluation.bench_venue import DEMO, FIGURES, PER_EDGE, VenueCost, growth_order

__all__ = ["VenueTarget", "venue_table", "venue_targets"]

BIG_EDGES = 50_000
BIG_LIMITS = {"load+validate_s": 10.0, "load+validate_cached_s": 10.0, "graph_s": 5.0, "matcher_s": 5.0, "update_p99_us": 1000.0,
              "peak_rss_mb": 500.0}
SMALL_EDGES, SMALL_RATIO = 1_000, 1.5
CONTEXT = {"cands_mean"}  # figures that describe the venue, not a cost: not judged


@dataclass(frozen=True, slots=True)
class VenueTarget:
    """One judged target."""

    name: str
    value: float
    limit: float
    ok: bool

    def as_dict(self) -> dict:
        """For JSON lines."""
        return {"kind": "venue_target", "name": self.name, "value": _round(self.value), "limit": self.limit,
                "ok": self.ok}


def _round(v: float) -> float | None:
    return round(v, 6) if math.isfinite(v) else None


def _cell(value: float | None, unit: str) -> str:
    if value is None or not math.isfinite(value):
        return "-"
    if unit == "-":
        return f"{value:.2f}"
    if unit == "s":
        return f"{value:.5f}" if value < 0.01 else f"{value:.3f}" if value < 10 else f"{value:.1f}"
    return f"{value:.0f}" if value >= 100 else f"{value:.1f}"


def venue_table(costs: list[VenueCost]) -> str:
    """Figures by size (columns) with the fitted growth order of each."""
    head = ["figure"] + [f"{c.size if c.size == DEMO else c.edges or c.size} e" if c.size != DEMO
                         else f"demo ({c.edges} e)" for c in costs] + ["order"]
    rows = [head]
    for name, (label, unit) in FIGURES.items():
        order = growth_order(costs, name)
        rows.append([label if unit == "-" else f"{label} [{unit}]"] + [_cell(c.figures.get(name), unit) for c in costs]
                    + ["-" if not math.isfinite(order) else f"n^{order:.2f}"])
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    lines = ["  ".join(v.ljust(w) if i == 0 else v.rjust(w) for i, (v, w) in enumerate(zip(r, widths))) for r in rows]
    for c in costs:
        if c.stopped:
            lines.append(f"  {c.size}: stopped in {c.stopped}; later figures not measured")
        if c.error:
            lines.append(f"  {c.size}: FAILED: {c.error}")
    return "\n".join(lines)


def _load_validate(c: VenueCost, validate: str = "validate_s") -> float:
    f = c.figures
    return f["load_s"] + f[validate] if "load_s" in f and validate in f else math.nan


def venue_targets(costs: list[VenueCost]) -> list[VenueTarget]:
    """The targets the measured sizes allow judging (none when neither a big campus nor 1 000 + demo ran)."""
    out = []
    for c in costs:
        if c.size == DEMO or c.edges < BIG_EDGES:
            continue
        for name, limit in BIG_LIMITS.items():
            if name.startswith("load+validate"):
                value = _load_validate(c, "validate_cached_s" if "cached" in name else "validate_s")
            else:
                value = c.figures.get(name, math.nan)
            out.append(VenueTarget(f"{c.edges} edges: {name}", value, limit, math.isfinite(value) and value < limit))
    demo = next((c for c in costs if c.size == DEMO), None)
    small = next((c for c in costs if c.size != DEMO and c.edges == SMALL_EDGES), None)
    if demo is not None and small is not None:
        for name in FIGURES:
            if name in CONTEXT or name in PER_EDGE:  # (the linear stages: judged per 1 000 edges)
                continue
            ref, value = demo.figures.get(name, math.nan), small.figures.get(name, math.nan)
            limit = SMALL_RATIO * ref
            ok = math.isfinite(value) and math.isfinite(limit) and value <= limit
            out.append(VenueTarget(f"1000 edges vs demo: {name} <= {SMALL_RATIO}x", value, limit, ok))
    return out
