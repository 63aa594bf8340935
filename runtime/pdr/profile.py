"""The walker's step-length profile: Weinberg ``beta`` with its uncertainty, kept between walks.

A profile is a small YAML file (default ``~/.config/arianna/profile.yaml``, or ``ARIANNA_PROFILE``)::

    beta_m: 0.392          # Weinberg coefficient [m / (m/s^2)^(1/4)]
    sigma_beta_m: 0.012    # its 1-sigma uncertainty [m]
    height_m: 1.70         # optional: the walker's height [m]
    source: calibrate-steps REC --distance-m 42.0
    walks: 3               # how many walks taught it

``arianna calibrate-steps`` fits ``beta`` on a walk of known length and writes it; the fused
tracker (``arianna navigate --profile FILE``) starts from it and, at the end of the walk, writes
back the ``beta`` it learnt, combined with the profile's by inverse-variance weighting.

Without a profile, the height default: a walker's step is about ``0.415 * height`` (the usual
anthropometric ratio at a normal pace), and a hand-held phone's Weinberg input is about
``TYPICAL_U2`` = 1.8, so ``beta ~ 0.415 * height / 1.8``: 0.39 m at 1.70 m. Caveat: 1.8 is the
mean per-step input read off the 25 real mall walks of the Indoor Location Competition set
(``../shared/data/indoor-location-site1``), so the default's good score on that set (``arianna
eval --recording``: median distance error 7.7 %, against +30 % with the tracker's historical 0.5)
is not an independent check; the fitted beta of those walks spreads over 0.31-0.46. The
navigator keeps its own default (``TrackerConfig.beta0_m``, 0.5) unless a profile or a height is
given, so that the simulated figures tuned on it do not move silently.

The file is written atomically (:func:`runtime.fsio.atomic_write_text`).
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import yaml

from runtime.errors import UsageError
from runtime.fsio import atomic_write_text

__all__ = ["StepProfile", "default_beta", "load_profile", "save_profile", "profile_path", "combine",
           "DEFAULT_HEIGHT_M", "TYPICAL_U2", "STEP_PER_HEIGHT"]

DEFAULT_HEIGHT_M = 1.70  # [m] an adult's height when none is given
STEP_PER_HEIGHT = 0.415  # [-] step length / height at a normal pace
TYPICAL_U2 = 1.8  # [(m/s^2)^(1/4)] typical Weinberg input of a hand-held phone
HEIGHT_SIGMA_FRAC = 0.15  # [-] how far one walker's beta strays from the height default (1 sigma)
MIN_SIGMA_M = 0.005  # [m] the profile never claims to know beta better than this (shoes, pace, floor)


@dataclass(frozen=True)
class StepProfile:
    """What the runtime knows about the walker's step length."""

    beta_m: float
    sigma_beta_m: float
    height_m: float | None = None
    source: str = ""
    walks: int = 0


def default_beta(height_m: float | None = None) -> float:
    """The height default of beta [m] (see the module docstring)."""
    h = DEFAULT_HEIGHT_M if height_m is None else float(height_m)
    if not (0.5 <= h <= 2.5):
        raise UsageError(f"a height of {h} m is not a person's", hint="give the height in metres, e.g. 1.70")
    return STEP_PER_HEIGHT * h / TYPICAL_U2


def height_profile(height_m: float | None = None) -> StepProfile:
    """A profile from the height alone (the starting point before any calibration)."""
    beta = default_beta(height_m)
    return StepProfile(beta, HEIGHT_SIGMA_FRAC * beta, height_m, "height default", 0)


def profile_path(path: str | os.PathLike | None = None) -> Path:
    """The profile file: ``path``, else ``$ARIANNA_PROFILE``, else ``~/.config/arianna/profile.yaml``."""
    if path:
        return Path(path)
    env = os.environ.get("ARIANNA_PROFILE")
    return Path(env) if env else Path.home() / ".config" / "arianna" / "profile.yaml"


def load_profile(path: str | os.PathLike) -> StepProfile:
    """Read a profile; UsageError (exit 2) for a missing or malformed file."""
    p = Path(path)
    try:
        raw = yaml.safe_load(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UsageError(f"no step profile at {p}", hint="make one with arianna calibrate-steps REC --distance-m D") from None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise UsageError(f"cannot read the step profile {p}: {exc}") from None
    if not isinstance(raw, dict):
        raise UsageError(f"{p}: a step profile is a mapping with beta_m and sigma_beta_m")
    try:
        beta, sigma = float(raw["beta_m"]), float(raw.get("sigma_beta_m", 0.1 * float(raw["beta_m"])))
        height = None if raw.get("height_m") is None else float(raw["height_m"])
        walks = int(raw.get("walks", 0))
    except (KeyError, TypeError, ValueError) as exc:
        raise UsageError(f"{p}: bad step profile ({exc})", hint="beta_m: a number of metres, e.g. 0.39") from None
    if not (0.1 <= beta <= 1.5 and math.isfinite(sigma) and sigma > 0):
        raise UsageError(f"{p}: beta_m {beta} or sigma_beta_m {sigma} is not plausible (beta 0.1-1.5 m, sigma > 0)")
    return StepProfile(beta, sigma, height, str(raw.get("source", "")), walks)


def save_profile(path: str | os.PathLike, profile: StepProfile) -> Path:
    """Write a profile atomically; returns the path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    data = {k: (round(v, 5) if isinstance(v, float) else v) for k, v in asdict(profile).items() if v is not None}
    atomic_write_text(p, yaml.safe_dump(data, sort_keys=False))
    return p


def combine(profile: StepProfile, beta_m: float, sigma_m: float, source: str) -> StepProfile:
    """The profile with a new estimate folded in by inverse-variance weighting."""
    if not (math.isfinite(beta_m) and beta_m > 0 and math.isfinite(sigma_m) and sigma_m > 0):
        return profile
    w0, w1 = 1.0 / profile.sigma_beta_m**2, 1.0 / sigma_m**2
    beta = (w0 * profile.beta_m + w1 * beta_m) / (w0 + w1)
    sigma = max(math.sqrt(1.0 / (w0 + w1)), MIN_SIGMA_M)
    return replace(profile, beta_m=beta, sigma_beta_m=sigma, source=source, walks=profile.walks + 1)
