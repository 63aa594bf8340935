"""Aggregation over seeds and the plain-text tables that ``arianna eval`` prints."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from runtime.evaluation.experiments import RunScores

__all__ = ["ModeSummary", "summarize", "format_table", "format_coverage", "END_ERROR_BOUND_PCT"]

END_ERROR_BOUND_PCT = 1.0  # [% of distance] fused end error bound (the paper: 0.41 m of 76 m)

_FIELDS = ("checkpoint_mean_m", "checkpoint_max_m", "end_error_m", "end_error_pct", "along_rms_m", "right_edge_pct")


@dataclass(frozen=True)
class ModeSummary:
    """Median and worst over seeds of every figure, for one scenario and mode."""

    scenario: str
    mode: str
    seeds: int
    distance_m: float
    median: dict[str, float]
    worst: dict[str, float]
    realtime_factor: float  # seconds of walk per second spent in this mode's runtime

    def as_dict(self) -> dict:
        """Plain dict for ``--json``."""
        def r(d: dict) -> dict:
            return {k: round(v, 4) for k, v in d.items()}

        return {"scenario": self.scenario, "mode": self.mode, "seeds": self.seeds,
                "distance_m": round(self.distance_m, 2), "median": r(self.median), "worst": r(self.worst),
                "realtime_factor": round(self.realtime_factor, 1)}


def _nanmax(a: np.ndarray) -> float:
    return float(np.nanmax(a)) if np.isfinite(a).any() else math.nan


def summarize(runs: Sequence[RunScores]) -> list[ModeSummary]:
    """One summary per (scenario, mode), in the order first seen."""
    keys: list[tuple[str, str]] = []
    for r in runs:
        if (r.scenario, r.mode) not in keys:
            keys.append((r.scenario, r.mode))
    out = []
    for sc, mode in keys:
        group = [r for r in runs if r.scenario == sc and r.mode == mode]
        med, worst = {}, {}
        for f in _FIELDS:
            a = np.array([getattr(r, f) for r in group], float)
            med[f] = float(np.nanmedian(a)) if np.isfinite(a).any() else math.nan
            worst[f] = _nanmax(a)
        walk_s = sum(r.duration_s for r in group)
        cpu_s = sum(r.cpu_s for r in group)
        out.append(ModeSummary(sc, mode, len(group), float(np.median([r.distance_m for r in group])), med, worst,
                               walk_s / cpu_s if cpu_s > 0 else math.inf))
    return out


def _f(v: float, digits: int = 2) -> str:
    return "  n/a" if not math.isfinite(v) else f"{v:.{digits}f}"


def format_table(summaries: Sequence[ModeSummary]) -> str:
    """The accuracy table: median (worst) over seeds for every scenario and mode."""
    head = (f"{'scenario':<9} {'mode':<10} {'dist m':>7} {'seeds':>5}  {'checkpoint mean m':>17}  "
            f"{'checkpoint max m':>16}  {'end error m':>12}  {'end error %':>12}  {'along RMS m':>13}  {'RTF':>6}")
    lines = [head, "-" * len(head)]
    def cell(s: ModeSummary, f: str, w: int, d: int = 2) -> str:
        return f"{_f(s.median[f], d)} ({_f(s.worst[f], d)})".rjust(w)

    for s in summaries:
        lines.append(
            f"{s.scenario:<9} {s.mode:<10} {s.distance_m:>7.1f} {s.seeds:>5}  {cell(s, 'checkpoint_mean_m', 17)}  "
            f"{cell(s, 'checkpoint_max_m', 16)}  {cell(s, 'end_error_m', 12)}  {cell(s, 'end_error_pct', 12)}  "
            f"{cell(s, 'along_rms_m', 13)}  {s.realtime_factor:>6.0f}"
        )
    lines.append("figures: median (worst) over seeds; along RMS = map-matched along-track error on the path walked "
                 "(every sample); RTF = seconds of walk per CPU second of runtime")
    return "\n".join(lines)


NEES68_2D = 2.30  # [-] the 68.3rd percentile of chi-square with 2 degrees of freedom (a consistent filter's NEES)


def format_coverage(runs: Sequence[RunScores]) -> str:
    """How often the stated position sigma covers the true error, per mode over every walk."""
    parts = []
    for mode in dict.fromkeys(r.mode for r in runs):
        group = [r for r in runs if r.mode == mode and math.isfinite(r.sigma1_pct)]
        if not group:
            continue
        w = np.array([max(r.n_poses, 1) for r in group], float)  # pooled over poses
        c1 = float(np.average([r.sigma1_pct for r in group], weights=w))
        c2 = float(np.average([r.sigma2_pct for r in group], weights=w))
        n68 = [(r.nees68, wi) for r, wi in zip(group, w) if math.isfinite(r.nees68)]
        scale = (f", sigma off by x{math.sqrt(np.average([n for n, _ in n68], weights=[wi for _, wi in n68]) / NEES68_2D):.2f}"
                 if n68 else "")
        parts.append(f"{mode} {c1:.0f}% / {c2:.0f}%{scale}")
    return ("sigma coverage (share of poses with the true error within 1 / 2 stated sigmas; calibrated: "
            "about 68% / 95%, target 60-75% at 1 sigma; 'off by': sqrt of the NEES 68th percentile over "
            f"{NEES68_2D}): " + ", ".join(parts))
