"""PDR scored on real recordings with truth: ``arianna eval --recording REC... [--beta-from-first]``.

For each recording, the PDR stage (:class:`runtime.pdr.Pdr`) runs over ``imu.csv`` and is compared
with what the recording knows:

* **steps**, when ``extra.csv`` has a cumulative true count (``gt_steps``): the steps counted
  between its first and last sample against the count's increase;
* **distance**, when ``truth.csv`` has at least two points: the polyline through the truth points
  (their straight legs; a walker's real path between two points is a little longer) against the
  sum of the Weinberg step lengths ``beta * u2`` of the steps between the first and the last
  point's times;
* **position error after aligning the start**: the dead-reckoned track starts at the first truth
  point, its heading turned so that the steps of the first leg point, on average, along it (the
  phone's axes and the map's are not otherwise related); the error is the distance between the
  track (its last step before the truth time) and each truth point: the mean over the points and
  the last one's ("end").

``beta`` is ``--beta`` (default: the step-length profile or the height default, see
:mod:`runtime.pdr.profile`), or with ``--beta-from-first`` the least-squares fit on the first
recording's distance (:func:`runtime.pdr.weinberg.fit_beta`), applied to the others; the first is
then listed as "fit" and left out of the summary. Recordings whose truth distance is shorter than
``--min-distance-m`` are listed and left out of the summary too (their relative error is noise).
Exit 1 when a bound given as an option (``--max-distance-error-pct`` on the median absolute
distance error, ``--max-end-error-pct`` on the median end error as % of the distance) is missed.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from dataclasses import asdict, dataclass
from pathlib import Path

from runtime.errors import UsageError
from runtime.pdr import Pdr
from runtime.pdr.weinberg import fit_beta
from runtime.values import StepEvent

__all__ = ["WalkScore", "score_recording", "run_recording_eval"]


@dataclass(frozen=True)
class WalkScore:
    """Scores of one recording (NaN where the recording has no such truth)."""

    name: str
    truth_points: int
    duration_s: float
    steps: int
    truth_steps: float
    truth_m: float
    pdr_m: float
    distance_error_pct: float
    mean_position_error_m: float
    end_position_error_m: float
    u2_sum: float
    note: str = ""

    @property
    def step_error_pct(self) -> float:
        return 100.0 * (self.steps - self.truth_steps) / self.truth_steps if self.truth_steps > 0 else math.nan


@dataclass(frozen=True)
class _Run:
    steps: list[StepEvent]
    headings: list[float]  # [rad] gyro heading at each step, unwrapped, arbitrary origin


def _run_pdr(rec) -> _Run:
    pdr = Pdr()
    heading = 0.0
    steps: list[StepEvent] = []
    headings: list[float] = []
    for sample in rec.imu():
        events = pdr.update(sample)
        heading += pdr.pop_heading_change_rad()
        for ev in events:
            if isinstance(ev, StepEvent):
                steps.append(ev)
                headings.append(heading)
    return _Run(steps, headings)


def _truth_steps(rec, run: _Run) -> tuple[float, int]:
    """(true steps, counted steps) over the span of ``extra.csv``'s ``gt_steps``; (NaN, all) without."""
    from runtime.recording import read_extra

    extra = read_extra(rec)
    gt = extra.get("gt_steps")
    if gt is None or gt.size < 2:
        return math.nan, len(run.steps)
    t = extra["t_s"]
    return float(gt[-1] - gt[0]), sum(1 for s in run.steps if t[0] <= s.t_s <= t[-1])


def score_recording(path: str | Path, beta_m: float, min_distance_m: float = 0.0) -> WalkScore:
    """Run the PDR over a recording and score it (see the module docstring)."""
    from runtime.recording import open_recording

    rec = open_recording(path)
    run = _run_pdr(rec)
    truth = rec.truth()
    truth_steps, counted = _truth_steps(rec, run)
    name = Path(path).name
    if len(truth) < 2:
        nan = math.nan
        return WalkScore(name, len(truth), nan, counted, truth_steps, nan, nan, nan, nan, nan, nan, "no position truth")
    t0, t1 = truth[0].t_s, truth[-1].t_s
    inside = [(s, h) for s, h in zip(run.steps, run.headings) if t0 <= s.t_s <= t1]
    truth_m = math.fsum(math.hypot(b.x_m - a.x_m, b.y_m - a.y_m) for a, b in zip(truth, truth[1:]))
    u2_sum = math.fsum(s.u2 for s, _ in inside)
    pdr_m = beta_m * u2_sum
    err = 100.0 * (pdr_m - truth_m) / truth_m if truth_m > 0 else math.nan
    pos = _position_errors(truth, inside, beta_m)
    note = "short" if truth_m < min_distance_m else ""
    if not math.isfinite(truth_steps):
        counted = len(inside)
    return WalkScore(name, len(truth), t1 - t0, counted, truth_steps, truth_m, pdr_m, err,
                     statistics.fmean(pos) if pos else math.nan, pos[-1] if pos else math.nan, u2_sum, note)


def _position_errors(truth, inside: list[tuple[StepEvent, float]], beta_m: float) -> list[float]:
    """Error at each truth point of the track started at the first one, aligned on the first leg."""
    first_leg = [h for s, h in inside if s.t_s <= truth[1].t_s] or [h for _, h in inside[:3]]
    if not first_leg:
        return [math.hypot(p.x_m - truth[0].x_m, p.y_m - truth[0].y_m) for p in truth]
    mean_h = math.atan2(sum(math.sin(h) for h in first_leg), sum(math.cos(h) for h in first_leg))
    offset = truth[0].heading_rad - mean_h
    x, y = truth[0].x_m, truth[0].y_m
    track = [(truth[0].t_s, x, y)]
    for s, h in inside:
        length = beta_m * s.u2
        x += length * math.cos(h + offset)
        y += length * math.sin(h + offset)
        track.append((s.t_s, x, y))
    out, k = [], 0
    for p in truth:
        while k + 1 < len(track) and track[k + 1][0] <= p.t_s:
            k += 1
        out.append(math.hypot(track[k][1] - p.x_m, track[k][2] - p.y_m))
    return out


def _fmt(v: float, spec: str) -> str:
    return format(v, spec) if math.isfinite(v) else "-".rjust(len(format(0.0, spec)))


def format_walks(scores: list[WalkScore]) -> str:
    head = (f"{'recording':28s} {'pts':>4s} {'dur s':>6s} {'steps':>6s} {'true st':>7s} {'truth m':>8s} "
            f"{'pdr m':>8s} {'dist %':>7s} {'mean pos m':>10s} {'end pos m':>9s}  note")
    lines = [head, "-" * len(head)]
    for s in scores:
        lines.append(f"{s.name[:28]:28s} {s.truth_points:4d} {_fmt(s.duration_s, '6.1f')} {s.steps:6d} "
                     f"{_fmt(s.truth_steps, '7.0f')} {_fmt(s.truth_m, '8.1f')} {_fmt(s.pdr_m, '8.1f')} "
                     f"{_fmt(s.distance_error_pct, '+7.1f')} {_fmt(s.mean_position_error_m, '10.2f')} "
                     f"{_fmt(s.end_position_error_m, '9.2f')}  {s.note}")
    return "\n".join(lines)


def summarize(scores: list[WalkScore]) -> dict:
    """Summary over the scored walks (those without a note)."""
    used = [s for s in scores if not s.note and math.isfinite(s.distance_error_pct)]
    dist = [abs(s.distance_error_pct) for s in used]
    end_pct = [100.0 * s.end_position_error_m / s.truth_m for s in used if math.isfinite(s.end_position_error_m)]
    steps = [abs(s.step_error_pct) for s in scores if math.isfinite(s.step_error_pct)]
    med = (lambda v: statistics.median(v) if v else math.nan)
    return {
        "kind": "summary", "walks": len(used), "listed": len(scores),
        "median_abs_distance_error_pct": round(med(dist), 2), "mean_abs_distance_error_pct":
            round(statistics.fmean(dist), 2) if dist else math.nan,
        "worst_abs_distance_error_pct": round(max(dist), 2) if dist else math.nan,
        "median_signed_distance_error_pct": round(med([s.distance_error_pct for s in used]), 2),
        "median_mean_position_error_m": round(med([s.mean_position_error_m for s in used]), 2),
        "median_end_position_error_m": round(med([s.end_position_error_m for s in used]), 2),
        "median_end_position_error_pct": round(med(end_pct), 2),
        "step_files": len(steps), "mean_abs_step_error_pct": round(statistics.fmean(steps), 2) if steps else math.nan,
    }


def run_recording_eval(args: argparse.Namespace) -> int:
    """The ``--recording`` mode of ``arianna eval``."""
    paths = [Path(p) for p in args.recording]
    for p in paths:
        if not (p / "meta.yaml").is_file():
            raise UsageError(f"{p} is not a recording folder (no meta.yaml)", hint="import it first: arianna import ...")
    beta = args.beta if args.beta is not None else _default_beta(args)
    fit_note = ""
    scores: list[WalkScore] = []
    if args.beta_from_first:
        first = score_recording(paths[0], 1.0)
        beta = fit_beta(first.truth_m, [first.u2_sum]) if math.isfinite(first.truth_m) else math.nan
        if not (beta > 0.0):
            raise UsageError(f"{paths[0]}: no distance to fit beta on (needs truth points and steps)")
        scores.append(score_recording(paths[0], beta, args.min_distance_m))
        scores[0] = WalkScore(**{**asdict(scores[0]), "note": "fit"})
        fit_note = f"beta {beta:.4f} fitted on {paths[0].name} ({first.truth_m:.1f} m, {first.steps} steps)"
        paths = paths[1:]
    scores += [score_recording(p, beta, args.min_distance_m) for p in paths]
    summary = {**summarize(scores), "beta_m": round(beta, 4)}
    failed = _bounds(args, summary)
    summary["ok"] = not failed
    if args.json:
        for s in scores:
            print(json.dumps({"kind": "walk", **asdict(s), "step_error_pct": s.step_error_pct}))
        print(json.dumps(summary))
    else:
        print(f"PDR on {len(scores)} recording(s) with truth, beta {beta:.4f} m"
              + (f" ({fit_note})" if fit_note else ""))
        print(format_walks(scores))
        print("truth m: the straight legs between consecutive truth points (a lower bound: a walker who does not "
              "walk straight between them walks more); pdr m: beta x the Weinberg inputs of the steps counted "
              "between the first and the last truth point's times")
        print(f"summary over {summary['walks']} walks (not 'fit' or 'short' <{args.min_distance_m:g} m): "
              f"distance error median {summary['median_abs_distance_error_pct']:.1f} % "
              f"(signed {summary['median_signed_distance_error_pct']:+.1f} %, mean {summary['mean_abs_distance_error_pct']:.1f} %, "
              f"worst {summary['worst_abs_distance_error_pct']:.1f} %); position error after aligning the start: "
              f"median of the means {summary['median_mean_position_error_m']:.2f} m, "
              f"median end {summary['median_end_position_error_m']:.2f} m ({summary['median_end_position_error_pct']:.1f} %)")
        if summary["step_files"]:
            print(f"step count: mean absolute error {summary['mean_abs_step_error_pct']:.2f} % over {summary['step_files']} recordings")
        print(("PASS" if not failed else "FAIL: " + "; ".join(failed)) if _any_bound(args) else "no bounds given")
    return 1 if failed else 0


def _default_beta(args: argparse.Namespace) -> float:
    from runtime.pdr.profile import default_beta

    return default_beta()


def _any_bound(args: argparse.Namespace) -> bool:
    return args.max_distance_error_pct is not None or args.max_end_error_pct is not None


def _bounds(args: argparse.Namespace, summary: dict) -> list[str]:
    failed = []
    if args.max_distance_error_pct is not None and not (summary["median_abs_distance_error_pct"] <= args.max_distance_error_pct):
        failed.append(f"median distance error {summary['median_abs_distance_error_pct']} % > {args.max_distance_error_pct} %")
    if args.max_end_error_pct is not None and not (summary["median_end_position_error_pct"] <= args.max_end_error_pct):
        failed.append(f"median end error {summary['median_end_position_error_pct']} % > {args.max_end_error_pct} %")
    return failed
