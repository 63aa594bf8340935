"""``arianna steps PATH``: step detection on an IMU file or a recording folder.

Prints the steps found, their times, the cadence and the walked distance for a Weinberg ``beta``.
``PATH`` is a recording folder (``meta.yaml`` + ``imu.csv``) or a CSV file read with a column map,
e.g. the Oxford step-counter files::

    arianna steps user1_hand.csv --format csv --columns t_ns,ax,ay,az,_,_,_ --no-header

With several paths and ``--truth NAME`` (a column of the map holding a cumulative true step count,
e.g. the Oxford foot switch), it prints one line per file with the step error and a summary of
the mean absolute and the worst error; exit 1 when they exceed ``--max-mean-pct`` /
``--max-worst-pct``::

    arianna steps user1_*.csv --columns t_ns,ax,ay,az,_,gt_steps,_ --truth gt_steps
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from collections.abc import Callable, Iterable
from pathlib import Path


from runtime.errors import UsageError
from runtime.pdr import Pdr, PdrConfig
from runtime.values import ImuSample, StepEvent

__all__ = ["add_arguments", "run", "summarize"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``arianna steps``."""
    parser.add_argument("path", nargs="+", help="recording folders or IMU CSV files")
    parser.add_argument("--truth", metavar="NAME",
                        help="a --columns name holding the true cumulative step count: print the error table")
    parser.add_argument("--max-mean-pct", type=float, default=1.0,
                        help="with --truth: exit 1 when the mean absolute step error exceeds this [%%] (default 1)")
    parser.add_argument("--max-worst-pct", type=float, default=2.0,
                        help="with --truth: exit 1 when any file's step error exceeds this [%%] (default 2)")
    parser.add_argument("--format", choices=("auto", "recording", "csv"), default="auto",
                        help="how to read PATH (auto: a folder is a recording, a file is CSV)")
    parser.add_argument("--columns", default="t_s,ax,ay,az,gx,gy,gz",
                        help="CSV column map: t_ns|t_ms|t_s, ax..gz, mx..mz, _ to skip (default %(default)s)")
    parser.add_argument("--no-header", action="store_true", help="the CSV has no header line")
    parser.add_argument("--beta", type=float, default=0.5,
                        help="Weinberg coefficient: step length = beta * (a_max - a_min)^(1/4) [m] (default %(default)s)")
    parser.add_argument("--list", action="store_true", help="print every step, not only the summary")
    parser.add_argument("--json", action="store_true", help="one JSON object per step, then a summary line")


def _load(args: argparse.Namespace, path_text: str) -> tuple[Iterable[ImuSample], Callable[[], list[str]]]:
    """The samples of PATH (streamed, never all in memory: a recording's or a CSV's) and its problems once read."""
    path = Path(path_text)
    if not path.exists():
        raise UsageError(f"no such file or folder: {path}", hint="give a recording folder or an IMU CSV file")
    fmt = args.format
    if fmt == "auto":
        fmt = "recording" if path.is_dir() else "csv"
    if fmt == "recording":
        from runtime.recording import open_recording

        rec = open_recording(path)
        return rec.imu(), lambda: list(rec.problems)
    if path.is_dir():
        raise UsageError(f"{path} is a folder", hint="use --format recording (or auto) for a recording folder")
    columns = [c.strip() for c in args.columns.split(",")]
    from runtime.recording.importers import iter_csv_imu

    samples, problems = iter_csv_imu(path, columns, header=not args.no_header)
    return samples, lambda: [str(p) for p in problems]


def _run_pdr(samples: Iterable[ImuSample]) -> tuple[list[StepEvent], float, float]:
    """The steps, the time classified as walking [s] and the time spanned by the samples [s] (NaN: none)."""
    pdr = Pdr(PdrConfig())
    steps: list[StepEvent] = []
    walking_s, last_t, first_t = 0.0, None, None
    for s in samples:
        if first_t is None:
            first_t = s.t_s
        was_walking = pdr.walking
        for ev in pdr.update(s):
            if isinstance(ev, StepEvent):
                steps.append(ev)
        if last_t is not None and was_walking and s.t_s > last_t:
            walking_s += min(s.t_s - last_t, pdr.config.max_gap_s)
        last_t = s.t_s if last_t is None else max(last_t, s.t_s)
    return steps, walking_s, (last_t - first_t) if first_t is not None else math.nan


def summarize(steps: list[StepEvent], duration_s: float, walking_s: float, beta_m: float) -> dict:
    """The summary figures of a step list (JSON-ready)."""
    periods = [s.period_s for s in steps if math.isfinite(s.period_s) and s.period_s <= 2.0]
    distance = beta_m * math.fsum(s.u2 for s in steps)
    median_period = statistics.median(periods) if periods else math.nan
    return {
        "kind": "summary",
        "steps": len(steps),
        "duration_s": round(duration_s, 3),
        "walking_s": round(walking_s, 3),
        "first_step_s": round(steps[0].t_s, 3) if steps else None,
        "last_step_s": round(steps[-1].t_s, 3) if steps else None,
        "median_period_s": round(median_period, 4) if periods else None,
        "cadence_steps_per_min": round(60.0 / median_period, 2) if periods else None,
        "beta_m": beta_m,
        "distance_m": round(distance, 3),
        "mean_step_m": round(distance / len(steps), 4) if steps else None,
    }


def _truth_steps(args: argparse.Namespace, path_text: str) -> int:
    """The true step count of a CSV: last minus first value of the ``--truth`` column (one streamed pass)."""
    from runtime.recording.importers import csv_column_ends

    columns = [c.strip() for c in args.columns.split(",")]
    ends = csv_column_ends(path_text, columns, args.truth, header=not args.no_header)
    if ends is None:
        raise UsageError(f"{path_text}: the --truth column {args.truth!r} holds no numbers")
    return int(round(ends[1] - ends[0]))


def _run_table(args: argparse.Namespace) -> int:
    """One line per file: steps found, truth, error; then the mean absolute and worst error."""
    rows = []
    for path_text in args.path:
        samples, _ = _load(args, path_text)
        found_steps, _, span_s = _run_pdr(samples)
        if math.isnan(span_s):
            raise UsageError(f"{path_text}: no usable IMU samples", hint="check --columns and --no-header")
        found = len(found_steps)
        truth = _truth_steps(args, path_text)
        err = 100.0 * (found - truth) / truth if truth else math.nan
        rows.append({"kind": "file", "path": path_text, "steps": found, "truth": truth, "error_pct": round(err, 3)})
    errors = [abs(r["error_pct"]) for r in rows]
    mean, worst = statistics.fmean(errors), max(errors)
    ok = mean <= args.max_mean_pct and worst <= args.max_worst_pct
    summary = {"kind": "summary", "files": len(rows), "mean_abs_error_pct": round(mean, 3),
               "worst_abs_error_pct": round(worst, 3), "ok": ok}
    if args.json:
        for r in rows:
            print(json.dumps(r))
        print(json.dumps(summary))
    else:
        print(f"{'file':48s} {'steps':>6s} {'truth':>6s} {'error %':>8s}")
        for r in rows:
            print(f"{Path(r['path']).name[:48]:48s} {r['steps']:6d} {r['truth']:6d} {r['error_pct']:+8.2f}")
        print(f"mean absolute error {mean:.2f} % (bound {args.max_mean_pct:g}), worst {worst:.2f} % "
              f"(bound {args.max_worst_pct:g}): {'PASS' if ok else 'FAIL'}")
    return 0 if ok else 1


def run(args: argparse.Namespace) -> int:
    """Detect the steps and print them."""
    if not (args.beta > 0.0 and math.isfinite(args.beta)):
        raise UsageError(f"--beta must be a positive number of metres, got {args.beta}")
    if args.truth:
        return _run_table(args)
    if len(args.path) > 1:
        raise UsageError("several paths need --truth NAME (the error table)", hint="give one path, or --truth")
    path_text = args.path[0]
    samples, problems_of = _load(args, path_text)
    steps, walking_s, span_s = _run_pdr(samples)
    problems = problems_of()
    if math.isnan(span_s):
        raise UsageError(f"{path_text}: no usable IMU samples", hint="; ".join(problems) or "check --columns and --no-header")
    summary = summarize(steps, span_s, walking_s, args.beta)
    summary["path"] = path_text
    summary["problems"] = problems
    if args.json:
        for s in steps:
            print(json.dumps({"kind": "step", "t_s": round(s.t_s, 3), "a_max": round(s.a_max, 3), "a_min": round(s.a_min, 3),
                              "u2": round(s.u2, 4), "period_s": None if math.isnan(s.period_s) else round(s.period_s, 3),
                              "length_m": round(args.beta * s.u2, 3)}))
        print(json.dumps(summary))
        return 0
    _print_text(steps, summary, args)
    return 0


def _print_text(steps: list[StepEvent], summary: dict, args: argparse.Namespace) -> None:
    if args.list:
        print("     t_s   period_s   a_max   a_min     u2  length_m")
        for s in steps:
            print(f"{s.t_s:8.2f} {s.period_s:10.3f} {s.a_max:7.2f} {s.a_min:7.2f} {s.u2:6.3f} {args.beta * s.u2:9.3f}")
    for p in summary["problems"]:
        print(f"note: {p}")
    print(f"{summary['path']}: {summary['steps']} steps in {summary['duration_s']:.1f} s "
          f"(walking {summary['walking_s']:.1f} s)")
    if summary["steps"]:
        cad = summary["cadence_steps_per_min"]
        print(f"first step {summary['first_step_s']:.2f} s, last step {summary['last_step_s']:.2f} s, "
              f"cadence {cad if cad is not None else 'n/a'} steps/min")
        print(f"distance {summary['distance_m']:.2f} m at beta {summary['beta_m']:g} m "
              f"(mean step {summary['mean_step_m']:.3f} m)")
