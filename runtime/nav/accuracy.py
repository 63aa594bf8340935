"""How well a navigated walk went, against the recording's ground truth.

For every fused pose p (time t) with its map match (edge e, offset o, bearing b), the truth at t
is interpolated linearly (x, y) and projected onto e, giving the true offset o*. Then

* along-track error of the match: o - o* (counted only when the truth is within
  ``SAME_EDGE_M`` of e; otherwise the sample counts as matched to the wrong edge);
* along-track error on the walked path, for every match (none dropped): the matched point is
  projected onto the truth's own path within ``WALKED_WINDOW_S`` of t, and its arc length there
  minus the truth's arc length at t is the error (a match on the wrong tape counts by how far
  along it puts the walker);
* sigma coverage: the share of poses whose position error is within 1 and 2 times the pose's
  stated sigma (``Pose.pos_sigma_m``; a calibrated sigma covers about 63-68 % and 95 %);
* cross-track error of the fused pose: (p - truth) . n with n = (-sin b, cos b), + left;
* end error: |last pose - truth at its time|, also as % of the true path length;
* at arrival: the along-track error of the match and the truth's distance to the goal point;
* turn timing: for every prompted turn walked through, the truth's time at the node (closest
  approach within ``NODE_PASS_M``; of several passages, the one nearest in time to the
  navigator's) must not precede any prompt given for it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from runtime.guidance.engine import TurnPass
from runtime.mapmatch.distances import project_on_edge
from runtime.nav.navigator import NavRecord
from runtime.values import GuidanceEvent, TruthSample
from runtime.venue.graph import TapePosition, VenueGraph

__all__ = ["NavAccuracy", "TurnCheck", "nav_accuracy", "truth_xy", "turn_checks"]

SAME_EDGE_M = 1.0  # [m] truth this close to the matched edge: the match is on the right tape
NODE_PASS_M = 1.5  # [m] truth this close to a node passes it
PASS_WINDOW_S = 30.0  # [s] look for the truth's passage this long around the navigator's
WALKED_WINDOW_S = 30.0  # [s] the walked path this long around a pose is where its match is placed
WALKED_TIE_M = 2.0  # [m] passages of the path this much farther than the nearest still count (the walker wanders off the tape)
WALKED_MAX_POINTS = 600  # the window's truth is thinned to at most this many points


@dataclass(frozen=True, slots=True)
class TurnCheck:
    """One prompted turn: when it was prompted, when the truth reached the node, and if in time."""

    node_id: str
    prompt_t_s: float
    truth_t_s: float
    ok: bool


@dataclass(frozen=True, slots=True)
class NavAccuracy:
    """Accuracy figures of one navigated walk [m, s, %]."""

    samples: int
    along_rms_m: float
    along_max_m: float
    cross_rms_m: float
    cross_max_m: float
    right_edge_pct: float
    end_m: float
    end_pct: float
    distance_m: float
    arrival_along_m: float
    arrival_to_goal_m: float
    turns: int
    turns_in_time: int
    walked_along_rms_m: float = math.nan
    walked_along_max_m: float = math.nan
    sigma1_pct: float = math.nan
    sigma2_pct: float = math.nan
    nees68: float = math.nan  # 68.3rd percentile of e' P^-1 e over the poses (2.30 for a consistent filter)

    @property
    def all_turns_in_time(self) -> bool:
        """True when every prompted turn was prompted before the walker reached it."""
        return self.turns_in_time == self.turns

    def to_dict(self) -> dict[str, float | int | bool]:
        """Plain figures (rounded to mm) for JSON output."""
        out = {k: (round(v, 3) if isinstance(v, float) and math.isfinite(v) else v) for k, v in asdict(self).items()}
        out = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in out.items()}
        out["all_turns_in_time"] = self.all_turns_in_time
        return out


class _TruthTrack:
    """The truth as time-ordered arrays, built once per scoring (not once per pose)."""

    def __init__(self, truth: Sequence[TruthSample]) -> None:
        self.t = np.array([s.t_s for s in truth], dtype=float)
        self.x = np.array([s.x_m for s in truth], dtype=float)
        self.y = np.array([s.y_m for s in truth], dtype=float)
        steps = np.hypot(np.diff(self.x), np.diff(self.y)) if len(self.t) > 1 else np.zeros(0)
        self.s = np.concatenate(([0.0], np.cumsum(steps)))  # arc length walked [m]

    def walked_along(self, t_s: float, x_m: float, y_m: float) -> float:
        """Arc length of (x, y) projected onto the path walked within WALKED_WINDOW_S of ``t_s``,
        minus the arc length walked at ``t_s`` [m]."""
        lo = int(np.searchsorted(self.t, t_s - WALKED_WINDOW_S, side="left"))
        hi = int(np.searchsorted(self.t, t_s + WALKED_WINDOW_S, side="right"))
        idx = np.arange(lo, max(hi, lo + 1))
        if len(idx) > WALKED_MAX_POINTS:
            idx = np.unique(np.concatenate((idx[:: len(idx) // WALKED_MAX_POINTS + 1], idx[-1:])))
        px, py, ps = self.x[idx], self.y[idx], self.s[idx]
        s_t = float(np.interp(t_s, self.t, self.s))
        if len(idx) < 2:
            return float(ps[0]) - s_t
        dx, dy = np.diff(px), np.diff(py)
        seg2 = dx * dx + dy * dy
        u = np.clip(((x_m - px[:-1]) * dx + (y_m - py[:-1]) * dy) / np.where(seg2 > 0, seg2, 1.0), 0.0, 1.0)
        d = np.hypot(px[:-1] + u * dx - x_m, py[:-1] + u * dy - y_m)
        along = ps[:-1] + u * (ps[1:] - ps[:-1]) - s_t
        # where the path passes the point more than once (a lap, a crossing, back and forth), each
        # passage (a run of segments within WALKED_TIE_M of the nearest) gives its own nearest point,
        # and of those the one nearest the truth's own place along the path is where the walker was
        near = np.flatnonzero(d <= float(d.min()) + WALKED_TIE_M)
        runs = np.split(near, np.flatnonzero(np.diff(near) > 1) + 1)
        best = [int(r[np.argmin(d[r])]) for r in runs]
        return float(min((along[k] for k in best), key=abs))

    def at(self, t_s: np.ndarray | float) -> np.ndarray:
        """Position(s) at ``t_s``, linearly interpolated (clamped at the ends), shape (..., 2)."""
        t = np.asarray(t_s, dtype=float)
        return np.stack([np.interp(t, self.t, self.x), np.interp(t, self.t, self.y)], axis=-1)


def truth_xy(truth: Sequence[TruthSample], t_s: np.ndarray | float) -> np.ndarray:
    """Truth position(s) at ``t_s``, linearly interpolated (clamped at the ends), shape (..., 2)."""
    return _TruthTrack(truth).at(t_s)


def _path_length_m(truth: _TruthTrack) -> float:
    return float(np.sum(np.hypot(np.diff(truth.x), np.diff(truth.y)))) if len(truth.t) > 1 else 0.0


def _errors(graph: VenueGraph, truth: _TruthTrack, track: Sequence[NavRecord]):
    """Along-track errors of the matches on the right edge, cross-track errors, right-edge count.

    The truth at every pose time is interpolated in one call (O(n log m) for n poses and m truth
    samples; np.interp gives each element exactly as a call per pose would)."""
    recs = [r for r in track if r.match is not None]
    along, cross, right = [], [], 0
    if not recs:
        return np.array(along), np.array(cross), right
    txy = truth.at(np.array([r.pose.t_s for r in recs])).tolist()
    for rec, (tx, ty) in zip(recs, txy):
        b = rec.match.bearing_rad
        cross.append((rec.pose.x_m - tx) * -math.sin(b) + (rec.pose.y_m - ty) * math.cos(b))
        true_pos = project_on_edge(graph, rec.match.edge_id, tx, ty)
        if true_pos.distance_m <= SAME_EDGE_M:
            right += 1
            along.append(rec.match.offset_m - true_pos.offset_m)
    return np.array(along), np.array(cross), right


def _walked(tr: _TruthTrack, track: Sequence[NavRecord]) -> tuple[np.ndarray, float, float, float]:
    """Along-track errors on the walked path (every match), the sigma coverage [%] at 1 and 2 sigma
    and the 68.3rd percentile of the position NEES e' P^-1 e (a consistent filter: 2.30, chi-square
    with 2 degrees of freedom)."""
    along = np.array([tr.walked_along(r.pose.t_s, r.match.x_m, r.match.y_m) for r in track if r.match is not None])
    if not track:
        return along, math.nan, math.nan, math.nan
    txy = tr.at(np.array([r.pose.t_s for r in track]))
    ex, ey = np.array([r.pose.x_m for r in track]) - txy[:, 0], np.array([r.pose.y_m for r in track]) - txy[:, 1]
    err = np.hypot(ex, ey)
    sig = np.array([r.pose.pos_sigma_m for r in track])
    cov = np.array([(r.pose.cov[0], r.pose.cov[1], r.pose.cov[6]) for r in track])  # xx, xy, yy
    det = cov[:, 0] * cov[:, 2] - cov[:, 1] ** 2
    ok = det > 1e-18
    nees = (cov[ok, 2] * ex[ok] ** 2 - 2.0 * cov[ok, 1] * ex[ok] * ey[ok] + cov[ok, 0] * ey[ok] ** 2) / det[ok]
    n68 = float(np.quantile(nees, 0.6827)) if nees.size else math.nan
    return along, 100.0 * float(np.mean(err <= sig)), 100.0 * float(np.mean(err <= 2.0 * sig)), n68


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(a * a))) if a.size else math.nan


def _max_abs(a: np.ndarray) -> float:
    return float(np.max(np.abs(a))) if a.size else math.nan


def _passage_near(ts: np.ndarray, d: np.ndarray, t_s: float) -> float:
    """Time of the truth's passage by a node (closest approach of a run within NODE_PASS_M)
    nearest in time to ``t_s``; NaN when none within PASS_WINDOW_S. Of equally near passages,
    the first."""
    near = np.flatnonzero(d <= NODE_PASS_M)
    best, best_gap = math.nan, PASS_WINDOW_S
    if not near.size:
        return best
    cuts = np.flatnonzero(np.diff(near) > 1)  # runs of consecutive close samples
    starts = near[np.concatenate(([0], cuts + 1))].tolist()
    ends = (near[np.concatenate((cuts, [near.size - 1]))] + 1).tolist()
    for k, end in zip(starts, ends):
        i = k + int(np.argmin(d[k:end]))
        if abs(ts[i] - t_s) <= best_gap:
            best, best_gap = float(ts[i]), abs(ts[i] - t_s)
    return best


def _window(ts: np.ndarray, close_at, t_s: float) -> tuple[int, int]:
    """The samples within PASS_WINDOW_S of ``t_s``, widened to whole runs of close samples.

    A run whose closest approach lies outside the window cannot be chosen by :func:`_passage_near`
    (its gap exceeds PASS_WINDOW_S), and a run crossing the window's edge is taken whole, so the
    passage found in the window is the one found on the whole truth."""
    lo = int(np.searchsorted(ts, t_s - PASS_WINDOW_S, side="left"))
    hi = int(np.searchsorted(ts, t_s + PASS_WINDOW_S, side="right"))
    while 0 < lo < len(ts) and close_at(lo - 1) and close_at(lo):
        lo -= 1
    while 0 < hi < len(ts) and close_at(hi - 1) and close_at(hi):
        hi += 1
    return lo, hi


def turn_checks(graph: VenueGraph, truth: Sequence[TruthSample] | _TruthTrack,
                passes: Sequence[TurnPass]) -> list[TurnCheck]:
    """Whether each prompted turn walked through was prompted before the truth reached its node.

    Each pass looks at the truth within PASS_WINDOW_S of it (widened to whole runs near the node),
    not at the whole walk: O(log m + window) per pass."""
    tr = truth if isinstance(truth, _TruthTrack) else _TruthTrack(truth)
    ts, xs, ys = tr.t, tr.x, tr.y
    out = []
    for p in passes:
        node = graph.venue.node(p.node_id)
        nx_m, ny_m = node.x_m, node.y_m

        def close_at(i: int, nx_m=nx_m, ny_m=ny_m) -> bool:
            return bool(np.hypot(xs[i] - nx_m, ys[i] - ny_m) <= NODE_PASS_M)

        lo, hi = _window(ts, close_at, p.t_s)
        d = np.hypot(xs[lo:hi] - nx_m, ys[lo:hi] - ny_m)
        truth_t = _passage_near(ts[lo:hi], d, p.t_s)
        prompts = [t for t in (p.far_t_s, p.near_t_s) if math.isfinite(t)]
        ok = bool(prompts) and math.isfinite(truth_t) and max(prompts) <= truth_t
        out.append(TurnCheck(p.node_id, max(prompts) if prompts else math.nan, truth_t, ok))
    return out


def nav_accuracy(graph: VenueGraph, truth: Sequence[TruthSample], track: Sequence[NavRecord],
                 passes: Sequence[TurnPass] = (), arrival: GuidanceEvent | None = None,
                 goal: TapePosition | None = None) -> NavAccuracy:
    """The accuracy summary of a walk (see the module docstring)."""
    tr = _TruthTrack(truth)
    along, cross, right = _errors(graph, tr, track)
    n = sum(1 for r in track if r.match is not None)
    last = track[-1].pose if track else None
    distance_m = _path_length_m(tr)
    end_m = math.nan
    if last is not None:
        tx, ty = tr.at(last.t_s)
        end_m = math.hypot(last.x_m - tx, last.y_m - ty)
    arrival_along = arrival_goal = math.nan
    if arrival is not None:
        at = [r for r in track if r.pose.t_s == arrival.t_s and r.match is not None]
        if at:
            a, _, ok = _errors(graph, tr, at[-1:])
            arrival_along = abs(float(a[0])) if ok else math.nan
        if goal is not None:
            tx, ty = tr.at(arrival.t_s)
            arrival_goal = math.hypot(goal.x_m - tx, goal.y_m - ty)
    checks = turn_checks(graph, tr, passes)
    walked, cov1, cov2, nees68 = _walked(tr, track)
    return NavAccuracy(
        samples=n, along_rms_m=_rms(along), along_max_m=_max_abs(along), cross_rms_m=_rms(cross),
        cross_max_m=_max_abs(cross), right_edge_pct=100.0 * right / n if n else math.nan, end_m=end_m,
        end_pct=100.0 * end_m / distance_m if distance_m > 0 else math.nan, distance_m=distance_m,
        arrival_along_m=arrival_along, arrival_to_goal_m=arrival_goal,
        turns=len(checks), turns_in_time=sum(c.ok for c in checks),
        walked_along_rms_m=_rms(walked), walked_along_max_m=_max_abs(walked), sigma1_pct=cov1, sigma2_pct=cov2,
        nees68=nees68,
    )
