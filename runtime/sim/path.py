"""The line the walker's phone follows: the route polyline with rounded corners and human wander.

A route arrives as one or more *passes* (polylines in walking order; a back-and-forth walk has a
pass per direction). Each pass is resampled every ``DS_M`` by arc length and its corners are rounded
by a Gaussian filter of the coordinates (sigma ``corner_radius_m``); the ends are padded with a
straight run-in and run-out along the first and last segment, so straight segments stay exactly
straight, the ends stay put (to a few mm when a corner is within 4 sigma of an end) and no corner
is mirrored into a kink. The passes are then concatenated into one along-route coordinate ``s`` [m].

The walker's lateral position is ``P(s) + n(s) d(s)`` with ``n`` the left normal and ``d`` the
cross-track [m, + left], a function of the distance walked (it freezes while standing):

* the correction loop: Gaussian-filtered white noise with correlation length ``cross_track_corr_m``,
  scaled to ``cross_track_sigma_m`` and soft-clipped, ``d = d_max tanh(d / d_max)``;
* departures: ``departures_per_min`` bumps of ``departure_m`` (random side) that ramp out over
  1.5 s of walking, stay for ``departure_s`` and ramp back (smoothstep);
* near corners the wander is attenuated by ``1 / (1 + (kappa * 0.5 m)^2)`` (kappa: curvature
  [1/m], spread by a +-0.3 m maximum filter) so the offset path never folds over itself, and the
  result is smoothed (sigma 0.15 m) so the walker steers without kinks, and it is ramped to 0 over the first and last
  metre of every pass (the walk starts and turns round on the tape).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d, maximum_filter1d

from runtime.sim.config import SimConfig

__all__ = ["DS_M", "WalkPath", "build_path"]

DS_M = 0.01  # [m] resampling step along the route
_NOISE_DS_M = 0.1  # [m] grid of the wander noise
_RAMP_M = 1.0  # [m] wander ramp at the ends of a pass
_DEPARTURE_RAMP_S = 1.5  # [s]
_LINE_SMOOTH_M = 0.15  # [m] sigma of the final smoothing of the cross-track


@dataclass(frozen=True, eq=False)
class WalkPath:
    """The walked line sampled every ``DS_M`` along the route.

    Attributes:
        s_m: along-route coordinate of each sample [m] (monotonic, 0 at the start).
        centre_xy_m: (n, 2) the rounded route centreline.
        xy_m: (n, 2) the walker's line (centreline + cross-track).
        cross_track_m: signed offset from the rounded centreline, + left [m].
        walked_m: cumulative length of the walker's line [m] (what the legs really cover).
        direction_rad: walking direction along the walker's line, unwrapped [rad].
        pass_ends_m: along-route coordinate where each pass ends [m].
        pass_slices: (first, last) sample index of each pass (consecutive passes share one).
        pass_direction_rad: the walking direction of each pass on its own samples (at a shared
            turnaround sample the two passes disagree by about pi).
    """

    s_m: np.ndarray
    centre_xy_m: np.ndarray
    xy_m: np.ndarray
    cross_track_m: np.ndarray
    walked_m: np.ndarray
    direction_rad: np.ndarray
    pass_ends_m: tuple[float, ...]
    pass_slices: tuple[tuple[int, int], ...]
    pass_direction_rad: tuple[np.ndarray, ...]

    @property
    def length_m(self) -> float:
        """Along-route length [m]."""
        return float(self.s_m[-1])

    def lookup(self, s_m: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Linear interpolation of per-sample ``values`` at along-route coordinates ``s_m``."""
        return np.interp(s_m, self.s_m, values)

    def direction_at(self, s_m: np.ndarray, pass_index: np.ndarray) -> np.ndarray:
        """Walking direction [rad] at ``s_m`` within the given passes (unwrapped per pass)."""
        s_m, pass_index = np.broadcast_arrays(np.asarray(s_m, float), np.asarray(pass_index))
        out = np.empty(s_m.shape)
        for k, ((a, b), chi) in enumerate(zip(self.pass_slices, self.pass_direction_rad)):
            sel = pass_index == k
            out[sel] = np.interp(s_m[sel], self.s_m[a : b + 1], chi)
        return out


def _resample(points: np.ndarray, ds_m: float) -> np.ndarray:
    seg = np.hypot(*np.diff(points, axis=0).T)
    keep = np.concatenate([[True], seg > 1e-9])
    points = points[keep]
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    n = max(int(round(cum[-1] / ds_m)), 1)
    s = np.linspace(0.0, cum[-1], n + 1)
    return np.column_stack([np.interp(s, cum, points[:, 0]), np.interp(s, cum, points[:, 1])])


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.hypot(*v))
    return v / n if n > 1e-12 else np.array([1.0, 0.0])


def _round_corners(points: np.ndarray, radius_m: float) -> np.ndarray:
    """Resampled, Gaussian-rounded polyline (ends fixed, straights kept straight)."""
    dense = _resample(np.asarray(points, dtype=float), DS_M)
    if radius_m <= 0.0 or len(dense) < 3:
        return dense
    sigma = radius_m / DS_M
    pad = int(4 * sigma) + 1
    raw = np.asarray(points, dtype=float)
    u0, u1 = _unit(raw[1] - raw[0]), _unit(raw[-1] - raw[-2])
    steps = (np.arange(pad, 0, -1) * DS_M)[:, None]
    head = dense[0] - steps * u0  # straight run-in / run-out: ends stay put and no corner is mirrored
    tail = dense[-1] + steps[::-1] * u1
    padded = np.vstack([head, dense, tail])
    smooth = gaussian_filter1d(padded, sigma, axis=0, mode="nearest")[pad : pad + len(dense)]
    return _resample(smooth, DS_M)


def _direction(xy: np.ndarray) -> np.ndarray:
    d = np.gradient(xy, axis=0)
    return np.unwrap(np.arctan2(d[:, 1], d[:, 0]))


def _smoothstep(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def _wander(s_m: np.ndarray, cfg: SimConfig, rng: np.random.Generator) -> np.ndarray:
    """Correction-loop wander plus departures as a function of the along-route coordinate [m]."""
    n_coarse = int(s_m[-1] / _NOISE_DS_M) + 2
    white = rng.standard_normal(n_coarse)
    d = np.zeros_like(s_m)
    if cfg.cross_track_sigma_m > 0.0:
        coloured = gaussian_filter1d(white, cfg.cross_track_corr_m / _NOISE_DS_M, mode="wrap")
        coloured *= cfg.cross_track_sigma_m / max(float(np.std(coloured)), 1e-12)
        d = np.interp(s_m, np.arange(n_coarse) * _NOISE_DS_M, coloured)
        d = cfg.cross_track_max_m * np.tanh(d / cfg.cross_track_max_m)
    minutes = s_m[-1] / cfg.speed_mps / 60.0
    n_dep = rng.poisson(cfg.departures_per_min * minutes) if cfg.departures_per_min > 0 else 0
    ramp_m = _DEPARTURE_RAMP_S * cfg.speed_mps
    for _ in range(n_dep):
        start = rng.uniform(0.0, s_m[-1])
        hold_m = cfg.departure_s * rng.uniform(0.7, 1.3) * cfg.speed_mps
        amp = cfg.departure_m * rng.uniform(0.8, 1.2) * rng.choice((-1.0, 1.0))
        up = _smoothstep((s_m - start) / ramp_m)
        down = _smoothstep((s_m - start - ramp_m - hold_m) / ramp_m)
        d = d + amp * (up - down)
    return d


def _slices_of(ends: list[float]) -> list[tuple[int, int]]:
    """(first, last) sample index of each pass ending at ``ends`` [m]."""
    out, first = [], 0
    for e in ends:
        last = int(round(e / DS_M))
        out.append((first, last))
        first = last
    return out


def _smooth_per_pass(d: np.ndarray, slices: list[tuple[int, int]], sigma: float) -> np.ndarray:
    """Gaussian-smoothed cross-track, each pass on its own (the ends are 0 and stay 0)."""
    out = d.copy()
    for a, b in slices:
        out[a : b + 1] = gaussian_filter1d(d[a : b + 1], sigma, mode="constant")
    return out


def _pass_ramp(s_m: np.ndarray, ends: list[float]) -> np.ndarray:
    ramp = np.ones_like(s_m)
    starts = [0.0] + ends[:-1]
    for a, b in zip(starts, ends):
        inside = (s_m >= a) & (s_m <= b)
        ramp[inside] = _smoothstep((s_m[inside] - a) / _RAMP_M) * _smoothstep((b - s_m[inside]) / _RAMP_M)  # smooth even on short passes
    return ramp


def build_path(passes: list[np.ndarray], cfg: SimConfig, rng: np.random.Generator) -> WalkPath:
    """Round, concatenate and add human wander to the route passes.

    Args:
        passes: polylines (k, 2) [m] in walking order; consecutive passes share their end points.
        cfg: the simulator settings; rng: the walk's random generator.
    """
    pieces, ends = [], []
    for k, p in enumerate(passes):
        dense = _round_corners(np.asarray(p, dtype=float), cfg.corner_radius_m)
        pieces.append(dense if k == 0 else dense[1:])
        ends.append((sum(len(q) for q in pieces) - 1) * DS_M)
    centre = np.vstack(pieces)
    s = np.arange(len(centre)) * DS_M
    ends[-1] = float(s[-1])
    tangent = _direction(centre)
    kappa = np.abs(np.gradient(tangent, DS_M))
    for e in ends[:-1]:  # the tangent flips at a turnaround: no curvature there, just a rest
        kappa[np.abs(s - e) < 2 * DS_M] = 0.0
    kappa = gaussian_filter1d(maximum_filter1d(kappa, int(0.6 / DS_M) + 1), 0.3 / DS_M)  # spread tight spots
    d = _wander(s, cfg, rng) * _pass_ramp(s, ends) / (1.0 + (kappa * 0.5) ** 2)
    normal = np.column_stack([-np.sin(tangent), np.cos(tangent)])
    slices = _slices_of(ends)
    if np.any(d != 0.0):  # a walker steers smoothly: no kinks where the wander meets a corner
        d = _smooth_per_pass(d, slices, _LINE_SMOOTH_M / DS_M)
    xy = centre + normal * d[:, None]
    step = np.hypot(*np.diff(xy, axis=0).T)
    walked = np.concatenate([[0.0], np.cumsum(step)])
    direction = np.empty(len(xy))
    per_pass = []
    for first, last in slices:  # per pass: the direction is undefined across a turnaround
        chi = _direction(xy[first : last + 1])
        if per_pass:
            chi += 2 * np.pi * np.round((per_pass[-1][-1] - chi[0]) / (2 * np.pi))
        per_pass.append(chi)
        direction[first : last + 1] = chi
    return WalkPath(s, centre, xy, d, walked, direction, tuple(ends), tuple(slices), tuple(per_pass))
