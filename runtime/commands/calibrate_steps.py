"""``arianna calibrate-steps REC --distance-m D``: fit the walker's Weinberg beta on a walk of known length.

The distance is given (``--distance-m``, measured with a tape or known from the floor plan), or
taken from a venue: the route along the tapes between ``--from`` and ``--to`` (default: the
recording's ``route`` in ``meta.yaml``, first and last place). Every step the PDR stage counts in
the recording adds its Weinberg input ``u2``; the least-squares ``beta = D / sum(u2)``
(:func:`runtime.pdr.weinberg.fit_beta`).

Uncertainty (1 sigma): ``sigma_beta / beta = sqrt((sigma_D / D)^2 + STEP_SCATTER^2 / n)`` for ``n``
steps, ``sigma_D`` from ``--distance-sigma-m`` (default 1 % of D: a walk along a tape or a measured
corridor) and ``STEP_SCATTER`` the scatter of one step's Weinberg length around the walker's mean
(8 %, the usual figure for hand-held Weinberg step length).

The result is written to the profile (``--profile FILE``, default ``$ARIANNA_PROFILE`` or
``~/.config/arianna/profile.yaml``; ``--dry-run`` writes nothing): it replaces a height default,
and is combined by inverse-variance weighting with an earlier calibration. Exit 2 for unusable
input (no steps, a non-positive distance, an unknown place).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from runtime.errors import UsageError
from runtime.pdr import Pdr
from runtime.pdr.profile import StepProfile, combine, height_profile, load_profile, profile_path, save_profile
from runtime.pdr.weinberg import fit_beta
from runtime.values import StepEvent

__all__ = ["add_arguments", "run", "fit_recording", "STEP_SCATTER"]

STEP_SCATTER = 0.08  # [-] one step's Weinberg length scatter around the walker's mean (1 sigma)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``arianna calibrate-steps``."""
    parser.add_argument("recording", metavar="REC", help="recording folder of a walk of known length")
    parser.add_argument("--distance-m", type=float, help="the walk's length [m]")
    parser.add_argument("--distance-sigma-m", type=float, help="its uncertainty [m] (default 1 %% of it)")
    parser.add_argument("--venue", help="take the distance from this venue's route (with --from/--to or the recording's route)")
    parser.add_argument("--from", dest="start", metavar="PLACE", help="start place in --venue")
    parser.add_argument("--to", dest="goal", metavar="PLACE", help="end place in --venue")
    parser.add_argument("--profile", help="profile file to update (default $ARIANNA_PROFILE or ~/.config/arianna/profile.yaml)")
    parser.add_argument("--height-m", type=float, help="the walker's height [m], kept in the profile")
    parser.add_argument("--dry-run", action="store_true", help="print the fit, write nothing")
    parser.add_argument("--json", action="store_true", help="one JSON object")


def fit_recording(path: str | Path, distance_m: float, distance_sigma_m: float) -> dict:
    """Steps of a recording and the beta they fit for ``distance_m`` (see the module docstring)."""
    from runtime.recording import open_recording

    rec = open_recording(path)
    pdr = Pdr()
    steps = [ev for s in rec.imu() for ev in pdr.update(s) if isinstance(ev, StepEvent)]
    if not steps:
        raise UsageError(f"{path}: the PDR found no steps in this recording", hint="is it a walk? check arianna steps REC")
    beta = fit_beta(distance_m, [s.u2 for s in steps])
    rel = math.sqrt((distance_sigma_m / distance_m) ** 2 + STEP_SCATTER**2 / len(steps))
    return {"steps": len(steps), "u2_sum": round(math.fsum(s.u2 for s in steps), 4), "distance_m": distance_m,
            "beta_m": round(beta, 5), "sigma_beta_m": round(beta * rel, 5)}


def _distance(args: argparse.Namespace) -> float:
    if args.distance_m is not None:
        if args.venue:
            raise UsageError("give --distance-m or --venue, not both")
        return args.distance_m
    if not args.venue:
        raise UsageError("the walk's length is unknown", hint="give --distance-m D, or --venue V with --from/--to")
    from runtime.recording import open_recording
    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    start, goal = args.start, args.goal
    if start is None or goal is None:
        route = list(open_recording(args.recording).meta.route or ())
        if len(route) < 2:
            raise UsageError("no start and end place", hint="give --from and --to (the recording's meta.yaml has no route)")
        start, goal = start or route[0], goal or route[-1]
    graph = VenueGraph(load_venue(find_venue(args.venue)))
    return graph.route(start, goal).length_m


def run(args: argparse.Namespace) -> int:
    """Fit beta, print it and update the profile."""
    distance = _distance(args)
    if not (math.isfinite(distance) and distance > 0):
        raise UsageError(f"the distance must be a positive number of metres, got {distance}")
    sigma_d = args.distance_sigma_m if args.distance_sigma_m is not None else 0.01 * distance
    if not (math.isfinite(sigma_d) and sigma_d > 0):
        raise UsageError(f"--distance-sigma-m must be positive, got {sigma_d}")
    fit = fit_recording(args.recording, distance, sigma_d)
    path = profile_path(args.profile)
    old: StepProfile | None = load_profile(path) if path.is_file() else None
    source = f"calibrate-steps {Path(args.recording).name} over {distance:.2f} m"
    if old is None or old.walks == 0:  # a height default is replaced, not averaged
        new = StepProfile(fit["beta_m"], fit["sigma_beta_m"], args.height_m or (old.height_m if old else None), source, 1)
    else:
        new = combine(old, fit["beta_m"], fit["sigma_beta_m"], source)
        if args.height_m:
            new = StepProfile(new.beta_m, new.sigma_beta_m, args.height_m, new.source, new.walks)
    if not args.dry_run:
        save_profile(path, new)
    out = {**fit, "profile": str(path), "written": not args.dry_run, "profile_beta_m": round(new.beta_m, 5),
           "profile_sigma_beta_m": round(new.sigma_beta_m, 5), "height_default_beta_m": round(height_profile(args.height_m).beta_m, 4)}
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"{fit['steps']} steps over {distance:.2f} m: beta {fit['beta_m']:.4f} +- {fit['sigma_beta_m']:.4f} m "
          f"(mean step {distance / fit['steps']:.3f} m)")
    print(f"profile {path}: beta {new.beta_m:.4f} +- {new.sigma_beta_m:.4f} m"
          + (" (dry run: not written)" if args.dry_run else " written"))
    return 0
