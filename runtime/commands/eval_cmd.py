"""``arianna eval``: the paper's section VII in simulation, PDR-only against the fused tracker.

``--recording REC...`` scores the PDR on real recordings with truth instead
(:mod:`runtime.evaluation.recording_eval`).

Exits 1 when a bound is missed: the fused end error must be <= 1 % of the distance walked in every
scenario, for every seed (the paper's outdoor result: 0.41 m of 76 m).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from runtime.errors import UsageError

PAPER_SCENARIOS = ("s-path", "q-path", "outdoor")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="one seed per scenario (under two minutes)")
    p.add_argument("--seeds", type=int, default=3, metavar="N", help="seeds per scenario (default 3)")
    p.add_argument("--scenario", action="append", metavar="NAME",
                   help=f"only this scenario (repeatable; default {', '.join(PAPER_SCENARIOS)})")
    p.add_argument("--vision", action="store_true", help="also score the vision stage on every bundled venue")
    p.add_argument("--faults", action="store_true", help="run the fault-injection table instead (issue 9)")
    p.add_argument("--soak", nargs="?", type=float, const=60.0, default=None, metavar="MIN",
                   help="run the soak instead: one navigated walk of MIN simulated minutes (default 60; issue 9)")
    p.add_argument("--plots", metavar="DIR", help="write PNG figures (tracks like the paper's Figs. 7-9, Fig. 10)")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, metavar="N",
                   help="walks simulated in parallel, one process each (default: all cores)")
    p.add_argument("--recording", nargs="+", metavar="REC",
                   help="score the PDR on real recordings with truth instead (steps, distance, position; issue 19)")
    p.add_argument("--beta-from-first", action="store_true",
                   help="--recording: fit beta on the first recording's distance, score the others with it")
    p.add_argument("--beta", type=float, help="--recording: Weinberg beta [m] (default: the height default)")
    p.add_argument("--min-distance-m", type=float, default=5.0,
                   help="--recording: walks shorter than this are listed, not summarized (default 5)")
    p.add_argument("--max-distance-error-pct", type=float,
                   help="--recording: exit 1 when the median absolute distance error exceeds this [%%]")
    p.add_argument("--max-end-error-pct", type=float,
                   help="--recording: exit 1 when the median end position error exceeds this [%% of distance]")
    p.add_argument("--json", action="store_true", help="JSON lines instead of tables")


def _walk(job: tuple[str, int, bool]):
    from runtime.evaluation.experiments import run_walk

    scenario, seed, tracks = job
    return run_walk(scenario, seed, keep_tracks=tracks)


def _map(fn, jobs: list, n: int) -> list:
    if n <= 1 or len(jobs) <= 1:
        return [fn(j) for j in jobs]
    import multiprocessing as mp

    with ProcessPoolExecutor(max_workers=min(n, len(jobs)), mp_context=mp.get_context("fork")) as ex:
        return list(ex.map(fn, jobs))


def run(args: argparse.Namespace) -> int:
    if args.recording:
        from runtime.evaluation.recording_eval import run_recording_eval

        return run_recording_eval(args)
    if args.faults:
        from runtime.evaluation.fault_table import run_fault_table

        return run_fault_table(args)
    if args.soak is not None:
        from runtime.evaluation.soak import run_soak_command

        return run_soak_command(args)
    from runtime.evaluation.report import END_ERROR_BOUND_PCT, format_coverage, format_table, summarize
    from runtime.sim.scenarios import SCENARIOS

    scenarios = tuple(args.scenario or PAPER_SCENARIOS)
    for s in scenarios:
        if s not in SCENARIOS:
            raise UsageError(f"no scenario {s!r}", hint=f"use one of {', '.join(SCENARIOS)}")
    seeds = 1 if args.quick else args.seeds
    if seeds < 1:
        raise UsageError("--seeds must be at least 1")
    t0 = time.perf_counter()
    jobs = [(s, seed, bool(args.plots)) for s in scenarios for seed in range(1, seeds + 1)]
    walks = _map(_walk, jobs, args.jobs)
    runs = [sc for w in walks for sc in w.scores.values()]
    summaries = summarize(runs)
    crashed = [(w.scenario, w.seed, m, e) for w in walks for m, e in w.errors.items()]
    failed = [r for r in runs if r.mode == "fused" and not (r.end_error_pct <= END_ERROR_BOUND_PCT)]
    if args.json:
        for r in runs:
            print(json.dumps({"kind": "run", **r.as_dict()}))
        for s in summaries:
            print(json.dumps({"kind": "summary", **s.as_dict()}))
    else:
        print(f"ARIANNA evaluation: {len(scenarios)} scenarios x {seeds} seed(s), modes pdr / quantized / fused")
        print(format_table(summaries))
        print(format_coverage(runs))
        for sc, seed, mode, err in crashed:
            print(f"CRASH {sc} seed {seed} {mode}: {err}")
    vision_ok = True
    if args.vision:
        from runtime.evaluation.vision_table import run_vision_table

        vision_ok = run_vision_table(args, quick=args.quick)
    if args.plots:
        from runtime.evaluation.plots import write_plots

        for path in write_plots(walks, Path(args.plots)):
            if not args.json:
                print(f"plot: {path}")
    ok = not failed and not crashed
    verdict = {
        "kind": "verdict", "ok": ok and vision_ok, "bound": f"fused end error <= {END_ERROR_BOUND_PCT}% of distance",
        "failed": [f"{r.scenario} seed {r.seed}: {r.end_error_pct:.2f}%" for r in failed],
        "crashed": [f"{sc} seed {seed} {m}" for sc, seed, m, _ in crashed],
        "elapsed_s": round(time.perf_counter() - t0, 1),
    }
    if args.json:
        print(json.dumps(verdict))
    else:
        status = "PASS" if ok else "FAIL"
        print(f"{status}: {verdict['bound']} in every scenario and seed"
              + ("" if ok else f"; missed: {', '.join(verdict['failed'] + verdict['crashed'])}"))
        print(f"elapsed {verdict['elapsed_s']} s")
    sys.stdout.flush()
    return 0 if ok and vision_ok else 1
