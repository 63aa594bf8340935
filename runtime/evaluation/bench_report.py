"""Tables and targets of ``arianna bench``: Table 1 at two sizes, the walks, the CPU breakdown, PASS/FAIL.

Targets (issue 8):

* real-time factor of the whole runtime on the ten-minute walk >= ``RTF_TARGET``;
* the mixed scheme's cost <= ``MIXED_TARGET`` of the geometric scheme on every frame (measured on
  the breakdown walk's continuous frames, path detection against path detection: the mixed
  detector's junction search is shown apart and with it, see :mod:`bench_breakdown`; the Table-1
  frames' ratio is shown beside it);
* peak memory of the one-hour walk within ``MEMORY_TARGET`` of the ten-minute walk's;
* (issue 18) the colour scheme's per-frame cost, as the runtime runs it (every 2nd row and the band
  evidence that keeps floors and screens from passing for tape), <= ``COLOR_TARGET_S`` at 192x144
  (Table 1's frames, median pass);
* (issue 23) the real-time factor on the ten-minute walk >= ``RTF_SCALE_TARGET``.

A measurement that is missing (the bench was stopped, or a measurement crashed) misses its target
and says so; the memory target is not judged when either walk was stopped early. A fourth line
checks that ``Navigator.feed`` raised on no item of the walks (the bench counts and skips those).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from runtime.evaluation.bench_breakdown import Breakdown
from runtime.evaluation.bench_realtime import WalkCost
from runtime.evaluation.bench_stages import SIZES, StageCost

__all__ = [
    "COLOR_TARGET_S",
    "MEMORY_TARGET",
    "MIXED_TARGET",
    "RTF_SCALE_TARGET",
    "RTF_TARGET",
    "Target",
    "breakdown_table",
    "format_duration",
    "stage_table",
    "target_lines",
    "targets",
    "walk_table",
]

RTF_TARGET = 100.0  # [s of recording per CPU s]
MIXED_TARGET = 0.25  # [-] mixed / geometric-every-frame
MEMORY_TARGET = 0.10  # [-] long walk's peak RSS over the short walk's, minus 1
COLOR_TARGET_S = 150e-6  # [s] the colour scheme per frame at 192x144, as run (issue 18)
RTF_SCALE_TARGET = 200.0  # [s of recording per CPU s] the real-time factor issue 23 asks for


@dataclass(frozen=True)
class Target:
    """One target: what, the measured figure, the bound, met or not."""

    name: str
    value: float
    bound: float
    ok: bool
    text: str

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {"kind": "target", "name": self.name, "value": round(self.value, 4), "bound": self.bound,
                "ok": self.ok, "text": self.text}


def format_duration(seconds: float) -> str:
    """``12.3 us`` below a millisecond, ``1.23 ms`` below a second, else ``1.23 s``."""
    if not math.isfinite(seconds):
        return "n/a"
    if seconds < 1e-3:
        return f"{1e6 * seconds:.1f} us"
    if seconds < 1.0:
        return f"{1e3 * seconds:.2f} ms"
    return f"{seconds:.2f} s"


def _cell(row: StageCost | None) -> str:
    return "–" if row is None else f"{format_duration(row.median_s)} / {format_duration(row.best_s)}"


def stage_table(rows: list[StageCost]) -> str:
    """Markdown table: one line per stage, median / best per call at each size."""
    sizes = [f"{w}x{h}" for w, h in SIZES]
    order: list[str] = []
    for r in rows:
        if r.stage not in order:
            order.append(r.stage)
    by = {(r.stage, r.size): r for r in rows}
    head = "| stage (per call, one thread) | " + " | ".join(f"{s} median / best" for s in sizes) + " |"
    lines = [head, "|---|" + "---:|" * len(sizes)]
    for stage in order:
        if (stage, "-") in by:
            cells = [_cell(by[(stage, "-")]), "(any size)"]
        else:
            cells = [_cell(by.get((stage, s))) for s in sizes]
        lines.append(f"| {stage} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def walk_table(walks: list[WalkCost]) -> str:
    """Markdown table of the walks: duration, CPU, real-time factor, memory."""
    lines = [("| walk | distance | IMU / frames | runtime CPU | real-time factor | per IMU sample | per frame "
              "| RSS at start | peak RSS | RSS growth |"),
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for w in walks:
        growth = f"{w.growth_mb_per_h:+.1f} MB/h" if math.isfinite(w.growth_mb_per_h) else "n/a"
        name = f"{w.duration_s / 60:.0f} min" if w.complete else f"{w.duration_s / 60:.1f} of {w.planned_s / 60:.0f} min"
        lines.append(f"| {name} | {w.distance_m:.0f} m | {w.imu_samples} / {w.frames} "
                     f"| {w.cpu_s:.1f} s | {w.rtf:.1f}x | {format_duration(w.us_per_imu * 1e-6)} "
                     f"| {format_duration(w.us_per_frame * 1e-6)} | {w.rss_start_mb:.0f} MB | {w.peak_rss_mb:.0f} MB "
                     f"| {growth} |")
    return "\n".join(lines)


def breakdown_table(b: Breakdown) -> str:
    """Markdown table of the runtime's CPU by stage over the breakdown walk, per second of walk too,
    and what the real-time factors of issue 8 and issue 23 allow per second (where the time goes,
    stage by stage, against the budget)."""
    per_s = 1e3 / b.duration_s if b.duration_s > 0 else math.nan  # [ms of CPU per s of walk] per s of CPU
    lines = [f"| stage ({b.duration_s:.0f} s walk, tape detector on {b.frames} frames) | CPU | per s of walk | share "
             "| calls | per call |",
             "|---|---:|---:|---:|---:|---:|"]
    for s in b.shares:
        lines.append(f"| {s.stage} | {s.cpu_s:.2f} s | {s.cpu_s * per_s:.2f} ms | {s.share_pct:.1f}% | {s.calls} "
                     f"| {format_duration(s.us_per_call * 1e-6)} |")
    total = b.stages_s
    if total > 0 and b.duration_s > 0:
        lines.append(f"| all stages | {total:.2f} s | {total * per_s:.2f} ms | 100% | | "
                     f"{b.duration_s / total:.0f}x real time |")
        untimed = (f"; the same walk without timers {b.untimed_cpu_s:.2f} s ({b.duration_s / b.untimed_cpu_s:.0f}x)"
                   if b.untimed_cpu_s > 0 else "")
        lines.append(f"  the timers' own cost is taken out of every stage: {b.timers_s:.2f} s over {b.timed_calls} "
                     f"timed calls ({1e6 * b.timer_own_s:.1f} us to a call's own stage, "
                     f"{1e6 * b.timer_parent_s:.1f} us to the stage it runs in){untimed}")
        lines.append(f"  {RTF_TARGET:.0f}x allows {1e3 / RTF_TARGET:.2f} ms of CPU per s of walk, "
                     f"{RTF_SCALE_TARGET:.0f}x (issue 23) {1e3 / RTF_SCALE_TARGET:.2f} ms: this walk takes "
                     f"{total * per_s:.2f} ms ({total * per_s - 1e3 / RTF_SCALE_TARGET:+.2f} ms against {RTF_SCALE_TARGET:.0f}x)")
    return "\n".join(lines)


def _walk_name(w: WalkCost) -> str:
    if w.complete:
        return f"{w.planned_s / 60:.0f}-min walk"
    return f"{w.planned_s / 60:.0f}-min walk stopped after {w.duration_s / 60:.1f} min"


def _rtf_target(short: WalkCost | None, long: WalkCost | None, bound: float = RTF_TARGET,
                name: str = "real_time_factor", issue: str = "") -> Target:
    if short is None or not short.duration_s > 0:
        return Target(name, math.nan, bound, False, f"real-time factor not measured (walk stopped){issue}")
    other = f" ({long.rtf:.1f}x on the {_walk_name(long)})" if long is not None and long.duration_s > 0 else ""
    replays = short.replay_rtfs
    median = (f", the median of {len(replays)} replays: " + ", ".join(f"{r:.1f}x" for r in replays)
              if len(replays) > 1 else "")
    return Target(name, short.rtf, bound, short.rtf >= bound,
                  f"real-time factor {short.rtf:.1f}x on the {_walk_name(short)}{median}{other}; "
                  f"target >= {bound:.0f}x{issue}")


def _color_target(color_s: float) -> Target:
    if not math.isfinite(color_s):
        return Target("color_scheme", math.nan, COLOR_TARGET_S, False, "colour scheme as run not measured (Table 1)")
    return Target("color_scheme", color_s, COLOR_TARGET_S, color_s <= COLOR_TARGET_S,
                  f"colour scheme as run (every 2nd row, tape evidence) {format_duration(color_s)} per frame at "
                  f"192x144 (Table 1, median pass); target <= {format_duration(COLOR_TARGET_S)} (issue 18)")


def _mixed_target(breakdown: Breakdown | None, table_ratio: float) -> Target:
    table = (f"{100 * table_ratio:.0f}% on the Table-1 frames, scattered over the walk: a fresh detector's start"
             if math.isfinite(table_ratio) else "Table 1 not measured")
    if breakdown is None:
        return Target("mixed_vs_geometric", math.nan, MIXED_TARGET, False,
                      f"mixed scheme against geometric not measured on a walk ({table})")
    ratio = breakdown.mixed_ratio
    return Target("mixed_vs_geometric", ratio, MIXED_TARGET, math.isfinite(ratio) and ratio <= MIXED_TARGET,
                  f"mixed scheme {100 * ratio:.0f}% of geometric-every-frame on the walk "
                  f"({format_duration(breakdown.mixed_s)} vs {format_duration(breakdown.geometric_s)} per frame, "
                  f"path detection only; its junction search, which the geometric scheme does not do, adds "
                  f"{format_duration(breakdown.junction_s)} per frame: {100 * breakdown.mixed_with_junction_ratio:.0f}% "
                  f"with it; {table}); target <= {100 * MIXED_TARGET:.0f}%")


def _memory_target(short: WalkCost | None, long: WalkCost | None) -> Target:
    if short is None or long is None or not short.peak_rss_mb > 0:
        return Target("memory_flat", math.nan, MEMORY_TARGET, False, "memory of the two walks not measured")
    growth = long.peak_rss_mb / short.peak_rss_mb - 1.0
    text = (f"peak RSS {long.peak_rss_mb:.0f} MB on the {_walk_name(long)} vs {short.peak_rss_mb:.0f} MB on the "
            f"{_walk_name(short)} ({100 * growth:+.1f}%); target within +{100 * MEMORY_TARGET:.0f}%")
    if not (long.complete and short.complete):
        return Target("memory_flat", growth, MEMORY_TARGET, False, "not judged, a walk was stopped: " + text)
    return Target("memory_flat", growth, MEMORY_TARGET, growth <= MEMORY_TARGET, text)


def _errors_target(short: WalkCost | None, long: WalkCost | None, breakdown: Breakdown | None) -> Target:
    runs = [r for r in (short, long, breakdown) if r is not None]
    n = sum(r.errors for r in runs)
    first = next((e for r in runs for e in r.first_errors), "")
    text = "the runtime raised on no item" if n == 0 else f"the runtime raised on {n} items (first: {first})"
    return Target("runtime_errors", float(n), 0.0, n == 0 and bool(runs), text if runs else "runtime errors not measured (no walk)")


def targets(short: WalkCost | None, long: WalkCost | None, breakdown: Breakdown | None,
            table_ratio: float, color_s: float | None = None) -> list[Target]:
    """The three targets of issue 8, measured, that the runtime never raised on the walks, and (with
    ``color_s``, Table 1's colour scheme as run [s]) issue 18's colour-scheme cost and issue 23's
    real-time factor.

    A missing measurement is a miss that says so.
    """
    ts = [_rtf_target(short, long), _mixed_target(breakdown, table_ratio), _memory_target(short, long),
          _errors_target(short, long, breakdown)]
    if color_s is not None:
        ts += [_color_target(color_s),
               _rtf_target(short, long, RTF_SCALE_TARGET, "real_time_factor_200", " (issue 23)")]
    return ts


def target_lines(ts: list[Target]) -> list[str]:
    """``PASS: ...`` / ``FAIL: ...`` per target."""
    return [f"{'PASS' if t.ok else 'FAIL'}: {t.text}" for t in ts]
