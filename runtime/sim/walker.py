"""Walker kinematics in time: when the walker stands, when it steps, how far along the route it is.

The walk is a sequence of *legs* (walking from rest to rest along the route) separated by *rests*
(the stand-still at the start, stops at points of interest, turnarounds, the end).

Steps. Within a leg, step ``k`` starts at ``tau_k`` and lasts ``T_k = 1 / (f * c(s) * (1 + e_f))``
with the profile cadence ``f``, a turn factor ``c`` and a per-step jitter ``e_f``; its planned
length is ``L_k = L * l(s) * (1 + e_l)``. Near a turn of ``dchi`` radians within +-1 m the speed
factor is ``g = 1 - (1 - turn_slowdown) * min(|dchi| / (pi/2), 2)`` (a hairpin slows twice as much
as a right angle), also capped so that ``v^2 kappa`` stays below 2.5 m/s^2 on tight curves, and the
slowest point within a step sets that step; it is split as ``l = g^(1-k)``
(shorter steps) and ``c = g^k`` (slower cadence) with ``k = turn_cadence_share`` (0.3; 0 when clean).
Steps are added until the ramped speed profile below covers the leg, then every planned length is
shortened by the same factor so that it covers it exactly.

Speed. The mean speed ``V_k = L_k / T_k`` is interpolated linearly between step midpoints, from 0 at
the leg start (half speed in the first step) to 0 at the leg end, so the velocity is continuous and
accelerations stay human. Within a step the speed oscillates,
``v = v_mean (1 + a cos(2 pi phi))`` with the gait phase ``phi`` (``phi = k`` at ``tau_k``), and the
along-route coordinate ``s(t) = integral v dt`` is scaled to end exactly at the leg end.

Vertical acceleration (world z, gravity removed) is ``a_v = A_k w(phi) / W`` with the step shape
``w = sin(2 pi phi) + h sin(4 pi phi)`` (``h = STEP_HARMONIC``: a sharper, earlier heel-strike peak
and a flatter valley, as hand-held recordings show) and ``W = max w - min w``: zero at each step
boundary, one peak in the first half, one valley in the second, so the peak-to-valley range of
step ``k`` is exactly ``A_k``. ``A_k`` follows the Weinberg relation for the length the walker really
covers in that step (``walked`` along :class:`runtime.sim.path.WalkPath`):
``A_k = (L_true / beta)^4 (1 + e_w)``, with this walker's own ``beta`` (drawn per walk around the
profile's nominal value by :func:`runtime.sim.simulate.simulate`). The matching vertical
displacement of the phone is ``z = -(A_k / W) (sin(2 pi phi) + h sin(4 pi phi) / 4) / (2 pi / T_k)^2``
(about 2 cm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from runtime.sim.config import SimConfig
from runtime.sim.path import DS_M, WalkPath

__all__ = ["STEP_HARMONIC", "Rest", "Timeline", "walk_timeline"]

_LATERAL_ACC_MPS2 = 2.5  # [m/s^2] the walker slows so that v^2 * curvature stays below this
STEP_HARMONIC = 0.25  # [-] second-harmonic share of the vertical step pattern
_PHI = np.linspace(0.0, 1.0, 2001)
_STEP_RANGE = float(np.ptp(np.sin(2 * np.pi * _PHI) + STEP_HARMONIC * np.sin(4 * np.pi * _PHI)))  # W


@dataclass(frozen=True, slots=True)
class Rest:
    """Standing still at ``at_m`` along the route for ``duration_s``; ``turn_rad`` is turned meanwhile."""

    at_m: float
    duration_s: float
    turn_rad: float = 0.0
    kind: str = "stop"


@dataclass(frozen=True, eq=False)
class Timeline:
    """The walk sampled on a uniform time grid.

    Attributes:
        t_s: grid times [s] (``dt_s`` apart, from 0).
        along_m: along-route coordinate s(t) [m].
        phase: gait phase (integer at step starts; constant while standing).
        speed_ratio: mean speed / nominal speed (0 while standing) [-].
        vert_acc_mps2: world vertical acceleration of the phone (gravity removed) [m/s^2].
        bob_m: vertical displacement of the phone [m].
        step_t_s, step_period_s, step_length_m, step_range_mps2: per true step: start time [s],
            duration [s], walked length [m], vertical acceleration peak-to-valley [m/s^2].
        rests: the rests with their start times ``rest_t_s``.
        beta_m: the Weinberg beta this walker's steps obey [m].
    """

    dt_s: float
    t_s: np.ndarray
    along_m: np.ndarray
    phase: np.ndarray
    speed_ratio: np.ndarray
    vert_acc_mps2: np.ndarray
    bob_m: np.ndarray
    step_t_s: np.ndarray
    step_period_s: np.ndarray
    step_length_m: np.ndarray
    step_range_mps2: np.ndarray
    rests: tuple[Rest, ...]
    rest_t_s: tuple[float, ...]
    beta_m: float

    @property
    def duration_s(self) -> float:
        """Total length of the walk [s]."""
        return float(self.t_s[-1])


def _turn_factor(path: WalkPath, cfg: SimConfig) -> np.ndarray:
    """Speed factor g(s) [-]: slower for the heading change within +-1 m and for tight curves."""
    chi = path.direction_rad
    k = int(round(1.0 / DS_M))
    idx = np.arange(len(chi))
    ahead, behind = chi[np.minimum(idx + k, len(chi) - 1)], chi[np.maximum(idx - k, 0)]
    change = np.minimum(np.abs(ahead - behind) / (math.pi / 2.0), 2.0)
    g = np.maximum(1.0 - (1.0 - cfg.turn_slowdown) * change, 0.3)
    kappa = np.abs(np.gradient(chi, DS_M)) if len(chi) > 1 else np.zeros(1)
    for a, b in path.pass_slices[:-1]:  # no curvature across a turnaround (the walker stops there)
        kappa[max(b - 2, 0) : b + 3] = 0.0
    v_max = np.sqrt(_LATERAL_ACC_MPS2 / np.maximum(kappa, 1e-9))  # [m/s]
    return np.minimum(g, np.maximum(v_max / cfg.speed_mps, 0.2))


def _mean_speed_nodes(t0: float, periods: np.ndarray, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Knots (t, v) of the piecewise-linear mean speed: 0 at the ends, half speed in the end steps."""
    tau = t0 + np.concatenate([[0.0], np.cumsum(periods)])
    v = lengths / periods
    v[0] *= 0.5
    if len(v) > 1:
        v[-1] *= 0.5
    knots_t = np.concatenate([[tau[0]], 0.5 * (tau[:-1] + tau[1:]), [tau[-1]]])
    return knots_t, np.concatenate([[0.0], v, [0.0]])


def _plan_steps(sa: float, sb: float, g: np.ndarray, path: WalkPath, cfg: SimConfig, rng: np.random.Generator):
    """Planned step durations [s] and lengths [m] covering the leg [sa, sb].

    Steps are added until the ramped mean speed covers the leg, then all lengths are shortened by
    the same factor so that it covers it exactly (a short leg gets short steps, never fast ones).
    """
    periods, lengths, covered, s = [], [], 0.0, sa
    while covered < sb - sa - 1e-9:
        # the slowest point of this step: s_m only grows, so the samples in [s, s + L] are one slice
        i0 = int(np.searchsorted(path.s_m, s, "left"))
        i1 = int(np.searchsorted(path.s_m, min(s + cfg.step_length_m, sb), "right"))
        gs = float(g[i0:i1].min()) if i1 > i0 else float(path.lookup(min(s, sb), g))
        share = cfg.turn_cadence_share
        L = cfg.step_length_m * gs ** (1.0 - share) * (1.0 + cfg.step_length_jitter * rng.standard_normal())
        f = cfg.cadence_hz * gs**share * (1.0 + cfg.cadence_jitter * rng.standard_normal())
        lengths.append(max(L, 0.2 * cfg.step_length_m))
        periods.append(1.0 / max(f, 0.3))
        s += lengths[-1]
        kt, kv = _mean_speed_nodes(0.0, np.asarray(periods), np.asarray(lengths))
        covered = float(np.sum(0.5 * (kv[1:] + kv[:-1]) * np.diff(kt)))
    return np.asarray(periods), np.asarray(lengths) * ((sb - sa) / covered)


def _leg_on_grid(t: np.ndarray, t0: float, periods: np.ndarray, lengths: np.ndarray, leg_m: float, cfg: SimConfig):
    """Phase, mean-speed ratio and along offset of one leg on the grid times ``t`` inside it."""
    tau = t0 + np.concatenate([[0.0], np.cumsum(periods)])
    phase = np.interp(t, tau, np.arange(len(tau), dtype=float))
    v_mean = np.interp(t, *_mean_speed_nodes(t0, periods, lengths))
    v = v_mean * (1.0 + cfg.forward_bob * np.cos(2.0 * math.pi * phase))
    s = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    if s[-1] > 0:
        s *= leg_m / s[-1]
    return tau, phase, v_mean / cfg.speed_mps, s


def _schedule(path: WalkPath, rests: list[Rest], cfg: SimConfig, rng: np.random.Generator):
    """Ordered rests and legs: [(kind, t_start, duration, payload)]."""
    g = _turn_factor(path, cfg)
    items, t, s_prev = [], 0.0, 0.0
    for rest in sorted(rests, key=lambda r: r.at_m):
        if rest.at_m > s_prev + 1e-6:
            periods, lengths = _plan_steps(s_prev, rest.at_m, g, path, cfg, rng)
            items.append(("leg", t, float(periods.sum()), (s_prev, rest.at_m, periods, lengths)))
            t += float(periods.sum())
            s_prev = rest.at_m
        items.append(("rest", t, rest.duration_s, rest))
        t += rest.duration_s
    return items, t


def _leg(t_leg: np.ndarray, t0: float, dur: float, payload, path: WalkPath, cfg: SimConfig,
         rng: np.random.Generator, beta: float) -> tuple[dict[str, np.ndarray], tuple[np.ndarray, ...]]:
    """Grid values (along, phase, ratio, vert, bob) of one leg at ``t_leg`` and its true steps."""
    sa, sb, periods, lengths = payload
    knots = np.concatenate([[t0], t_leg, [t0 + dur]])
    tau, ph, rt, s = _leg_on_grid(knots, t0, periods, lengths, sb - sa, cfg)
    walked = path.lookup(sa + np.interp(tau, knots, s), path.walked_m)
    true_L = np.diff(walked)
    A = (np.maximum(true_L, 0.0) / beta) ** 4
    A *= np.maximum(1.0 + cfg.weinberg_error * rng.standard_normal(len(A)), 0.2)
    k = np.minimum(ph[1:-1].astype(int), len(A) - 1)
    x = 2.0 * math.pi * ph[1:-1]
    scale = A[k] / _STEP_RANGE
    vert = scale * (np.sin(x) + STEP_HARMONIC * np.sin(2.0 * x))
    bob = -scale * (np.sin(x) + STEP_HARMONIC * np.sin(2.0 * x) / 4.0) / (2.0 * math.pi / periods[k]) ** 2
    grid = {"along": sa + s[1:-1], "phase": ph[1:-1], "ratio": rt[1:-1], "vert": vert, "bob": bob}
    return grid, (tau[:-1], periods, true_L, A)


def walk_timeline(path: WalkPath, rests: list[Rest], cfg: SimConfig, rng: np.random.Generator,
                  beta_m: float | None = None) -> Timeline:
    """Sample the walk along ``path`` with ``rests`` on the IMU grid (``1 / cfg.imu_rate_hz``).

    ``beta_m`` is the walker's Weinberg beta (default: the profile's ``weinberg_beta_m``).
    """
    beta = cfg.weinberg_beta_m if beta_m is None else float(beta_m)
    items, t_end = _schedule(path, rests, cfg, rng)
    dt = 1.0 / cfg.imu_rate_hz
    t = np.arange(int(math.floor(t_end / dt)) + 1) * dt
    grid = {k: np.zeros_like(t) for k in ("along", "phase", "ratio", "vert", "bob")}
    steps: list[tuple[np.ndarray, ...]] = []
    phase_base, rest_t = 0.0, []
    for kind, t0, dur, payload in items:
        if kind == "rest":
            inside = t >= t0
            rest_t.append(t0)
            grid["along"][inside] = payload.at_m
            grid["phase"][inside] = phase_base
            continue
        inside = (t >= t0) & (t < t0 + dur)
        values, leg_steps = _leg(t[inside], t0, dur, payload, path, cfg, rng, beta)
        values["phase"] = values["phase"] + phase_base
        for name, v in values.items():
            grid[name][inside] = v
        steps.append(leg_steps)
        phase_base += len(leg_steps[1])
    per_step = [np.concatenate([s[j] for s in steps]) if steps else np.zeros(0) for j in range(4)]
    rests_sorted = tuple(p for kind, _, _, p in items if kind == "rest")
    return Timeline(dt, t, grid["along"], grid["phase"], grid["ratio"], grid["vert"], grid["bob"],
                    *per_step, rests_sorted, tuple(rest_t), beta)
