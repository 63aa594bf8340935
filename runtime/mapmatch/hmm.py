"""Online HMM map matching of fused poses onto the tape graph (Newson & Krumm 2009; Valhalla Meili).

Hidden states are tape positions: at every HMM step the candidates are the nearest point of every
edge within ``radius_m`` of the pose (``VenueGraph.hits``, the plain-tuple form of
``VenueGraph.candidates``; the nearest tape when none is that close). A new step is taken when the
pose has moved ``min_step_m`` since the last one; in between, the pose is projected onto the edge of
the current best candidate.

Emission of candidate j for a pose at distance d_j from it, with tape bearing b_j and heading h::

    log e_j = -1/2 (d_j / s)^2 - 1/2 (dh_j / s_h)^2,    s = hypot(sigma_m, min(sigma_pose, cap))
    dh_j = |wrap(h - b_j)|, or min(dh, pi - dh) on a bidirectional edge (walked either way)

Transition i -> j, with g_ij the shortest distance along the tape between the candidates
(:class:`~runtime.mapmatch.distances.GraphDistances`) and w the straight distance between the two
poses (the distance walked)::

    log T_ij = -|g_ij - w| / beta_m

Online Viterbi keeps v_j = max_i (v_i + log T_ij) + log e_j with a back-pointer, and the forward
probability alpha_j = sum_i alpha_i T_ij e_j (normalised) for the confidence. Fixed lag: once a
step is older than ``lag_s`` its state on the best path is committed (the last
``COMMITTED_KEEP`` are kept in :attr:`MapMatcher.committed`, a bounded history: a step is taken
every ``min_step_m`` of walk, 18,000 an hour, none of which the matcher itself needs again) and every current hypothesis that does not descend from it is
dropped, so a junction decision, once the walker has moved on, is never revised. The match
reported for the *current* pose is the best current hypothesis (no delay for guidance).

Off the tape the walker is not bound to the graph: once the camera has not seen the tape for
``free_after_lost_s``, every step is matched on its own (emission only: the nearest tape whose
direction agrees with the heading), which is what off-tape guidance should point to.
Re-initialisation (a fresh HMM, prior = emission only) happens when the camera sees the tape again
after losing it for ``reinit_after_lost_s``, when the pose jumps farther than walking explains (a
marker fix), and when no transition is possible (an HMM break, as in Newson & Krumm).

Cost per step: the candidates, their emissions, the graph distances of every candidate pair and
the Viterbi and forward recursions are plain floats (2-8 candidates: one numpy call costs several
candidates' worth). The sums run in index order, as numpy sums a column or a vector of up to 7, with
``math.exp``/``math.log`` (the C library's, which numpy's float64 exp and log call on a CPU
without AVX-512), so every value is the float the numpy code of old computed (the matched-walks
test, the demo's events).

Example::

    >>> matcher = MapMatcher(graph)                  # doctest: +SKIP
    >>> match = matcher.update(pose, tape_visible=True)   # doctest: +SKIP
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from runtime.mapmatch.distances import GraphDistances, project_on_edge
from runtime.values import MapMatch, Pose
from runtime.venue.graph import TapePosition, VenueGraph

__all__ = ["COMMITTED_KEEP", "MapMatchConfig", "MapMatcher", "heading_error", "to_match"]

COMMITTED_KEEP = 1000  # [steps] committed matches kept (at least the last 200 m of walk)


@dataclass(frozen=True, slots=True)
class MapMatchConfig:
    """Tuning of the matcher (defaults fit a fused pose good to a few decimetres)."""

    radius_m: float = 3.0  # [m] candidate search radius around the pose
    sigma_m: float = 0.3  # [m] emission std of the pose-to-tape distance
    pose_sigma_cap_m: float = 1.5  # [m] at most this much pose uncertainty widens the emission
    heading_sigma_rad: float = 0.6  # [rad] emission std of heading against tape bearing
    beta_m: float = 0.5  # [m] transition scale of |graph distance - walked distance|
    min_step_m: float = 0.2  # [m] motion between HMM steps
    lag_s: float = 1.5  # [s] fixed lag after which a step's state is committed
    reinit_after_lost_s: float = 3.0  # [s] tape out of view this long -> fresh HMM on reacquisition
    free_after_lost_s: float = 2.0  # [s] tape out of view this long -> each step matched on its own
    jump_m: float = 1.0  # [m] pose displacement beyond walking that counts as a jump
    max_speed_mps: float = 2.5  # [m/s] fastest plausible walking
    max_candidates: int = 8  # [-] nearest edges kept per step
    feedback_min_confidence: float = 0.6  # [-] below this no tape reference is fed to the tracker
    feedback_max_angle_deg: float = 35.0  # [deg] seen tape direction vs candidate edge direction


@dataclass(slots=True)
class _Step:
    t_s: float
    x_m: float
    y_m: float
    cands: list[tuple]  # VenueGraph.hits items: (distance_m, edge_id, offset_m, x_m, y_m, bearing_rad, cross_track_m)
    ends: list[tuple[str, float]]  # the candidates' (edge id, offset)
    log_v: list[float]
    back: list[int]
    log_alpha: list[float]
    best: int = -1  # argmax of log_v once read (-1: not yet; reset when log_v changes)
    best_conf: float = math.nan  # exp(log_alpha[best]) then

    def best_of(self) -> tuple[int, float]:
        """The best candidate's index and its posterior (read once per step, not per pose)."""
        if self.best < 0:
            lv = self.log_v
            best = max(range(len(lv)), key=lv.__getitem__)  # the first of equal ones, as argmax
            self.best, self.best_conf = best, math.exp(self.log_alpha[best])
        return self.best, self.best_conf


def heading_error(heading_rad: float, bearing_rad: float, bidirectional: bool) -> float:
    """Absolute angle between a heading and a tape bearing [rad], either way on a two-way tape."""
    d = abs(math.remainder(heading_rad - bearing_rad, 2.0 * math.pi))
    return min(d, math.pi - d) if bidirectional else d


def to_match(t_s: float, pos: TapePosition, confidence: float) -> MapMatch:
    """A MapMatch at ``t_s`` from a tape position (its cross-track taken as the pose's)."""
    return MapMatch(t_s, pos.edge_id, pos.offset_m, pos.x_m, pos.y_m, pos.bearing_rad,
                    pos.cross_track_m, float(min(max(confidence, 0.0), 1.0)))


def _hit_match(t_s: float, hit: tuple, confidence: float) -> MapMatch:
    """:func:`to_match` of a candidate (a :meth:`VenueGraph.hits` item)."""
    _, edge_id, offset_m, x_m, y_m, bearing_rad, cross_m = hit
    return MapMatch(t_s, edge_id, offset_m, x_m, y_m, bearing_rad, cross_m, float(min(max(confidence, 0.0), 1.0)))


SEQUENTIAL_SUM_MAX = 7  # numpy sums a vector of up to 7 floats in index order (8 or more: pairwise)


def _logsumexp(a: np.ndarray, axis: int = 0) -> np.ndarray | float:
    """``log(sum(exp(a)))`` along ``axis``, shifted by the maximum (-inf for an all -inf slice).

    The HMM's vectors and matrices hold 2-8 candidates, where a numpy call costs more than the
    arithmetic: a vector of up to ``SEQUENTIAL_SUM_MAX`` terms and the columns of a matrix are
    summed in plain floats, in index order, which is the order numpy's sum adds them in (a
    vector's up to 7 terms, a matrix's rows along axis 0), with ``math.exp`` and ``math.log``,
    the C library's functions that numpy's float64 exp and log call on a CPU without AVX-512
    (on one with it numpy has kernels of its own, which may differ from these in the last bit).
    Python's max of a few floats is numpy's (a NaN, which these sums of finite and -inf terms
    never hold, gives NaN either way). Anything else takes numpy's path: the where/errstate only
    for a slice without a finite maximum.

    The matcher itself calls only :func:`_lse` (whose numpy fallback, 8 terms or no finite
    maximum, is this function); its forward recursion sums the columns inline
    (:meth:`MapMatcher._new_step`), as the columns' branch here does.
    """
    if a.shape[axis] == 1:  # one term: m + log(exp(a - m)) = m + log(1) = a exactly (also for -inf)
        return a.squeeze(axis=axis).copy()
    if a.ndim == 1:
        terms = a.tolist()
        top = max(terms)
        if math.isfinite(top):
            if len(terms) <= SEQUENTIAL_SUM_MAX:
                return _lse(terms)  # its plain-float sum (no numpy call on these terms)
            return top + np.log(np.exp(a - top).sum())
    elif axis == 0 and a.ndim == 2:
        rows = a.tolist()
        tops = [max(col) for col in zip(*rows)]
        if all(map(math.isfinite, tops)):  # then each column sums to >= 1: no log(0)
            exp, log = math.exp, math.log
            out = []
            for j, top in enumerate(tops):
                total = 0.0
                for row in rows:
                    total += exp(row[j] - top)
                out.append(top + log(total))
            return np.array(out)
    m = a.max(axis=axis, keepdims=True)
    if np.isfinite(m).all():  # then each exp(a - m) slice sums to >= 1: no log(0)
        return m.squeeze(axis=axis) + np.log(np.exp(a - m).sum(axis=axis))
    m = np.where(np.isfinite(m), m, 0.0)
    with np.errstate(divide="ignore"):
        return m.squeeze(axis=axis) + np.log(np.exp(a - m).sum(axis=axis))


def _lse(terms: list[float]) -> float:
    """:func:`_logsumexp` of a list of floats (a vector's normalisation, twice per HMM step)."""
    if len(terms) == 1:  # one term: m + log(exp(a - m)) = a exactly
        return terms[0]
    top = max(terms)
    if math.isfinite(top) and len(terms) <= SEQUENTIAL_SUM_MAX:
        exp, total = math.exp, 0.0
        for v in terms:
            total += exp(v - top)
        return top + math.log(total)
    return float(_logsumexp(np.array(terms)))


class MapMatcher:
    """Online map matcher: feed fused poses in time order, get the matched tape position.

    Attributes:
        committed: the fixed-lag (smoothed) matches, one per committed HMM step, oldest first
            (the last ``COMMITTED_KEEP``).
        resets: how many times the HMM was re-initialised (the first start not counted).
        last: the most recent match returned by :meth:`update`.
    """

    def __init__(self, graph: VenueGraph, config: MapMatchConfig | None = None,
                 distances: GraphDistances | None = None) -> None:
        self.graph = graph
        self.config = config or MapMatchConfig()
        self.distances = distances or GraphDistances(graph, radius_m=self.config.radius_m)
        self._bidir = {e.id: e.bidirectional for e in graph.venue.edges}
        venue = graph.venue
        swapped = (venue.tape.right_color, venue.tape.left_color)
        # edges whose LEFT color (walking from->to) is the venue's right one: the camera's direction flips
        self._flipped = {e.id for e in venue.edges if venue.edge_colors(e) == swapped and swapped[0] != swapped[1]}
        self._steps: list[_Step] = []
        self._lost_since_s: float | None = None
        self._last_pose: Pose | None = None
        self.committed: deque[MapMatch] = deque(maxlen=COMMITTED_KEEP)
        self._max_angle_rad = math.radians(self.config.feedback_max_angle_deg)  # [rad]
        self.resets = 0
        self.last: MapMatch | None = None

    # ------------------------------------------------------------------ public API

    def reset(self) -> None:
        """Forget the HMM history; the next pose starts a fresh match."""
        if self._steps:
            self.resets += 1
        self._steps = []

    def update(self, pose: Pose, tape_visible: bool = True) -> MapMatch | None:
        """Match ``pose`` (time-ordered) and return the matched tape position, None on an empty venue."""
        self._track_loss(pose.t_s, tape_visible)
        if self._jumped(pose):
            self.reset()
        self._last_pose = pose
        free = self._lost_since_s is not None and pose.t_s - self._lost_since_s >= self.config.free_after_lost_s
        if self._steps and self._moved_m(self._steps[-1], pose) < self.config.min_step_m:
            match = self._reproject(pose)
        elif free:  # off the tape the walker moves freely: no graph continuity, nearest plausible tape
            step = self._initial_step(pose)
            if step is None:
                return None
            self._steps = [step]
            match = self._report(step, pose.t_s)
        else:
            step, broke = self._new_step(pose)
            if step is None:
                return None
            if broke:
                self.reset()
            self._steps.append(step)
            self._commit_lagged(pose.t_s)
            match = self._report(self._steps[-1], pose.t_s)
        self.last = match
        return match

    def peek(self, pose: Pose) -> MapMatch | None:
        """What :meth:`update` would return for ``pose``, without changing the matcher's state."""
        if self._steps and not self._jumped(pose) and self._moved_m(self._steps[-1], pose) < self.config.min_step_m:
            return self._reproject(pose)
        step = self._peek_step(pose)
        return None if step is None else self._report(step, pose.t_s)

    def tape_reference(self, pose: Pose, vision: object | None) -> TapePosition | None:
        """Adapter for ``TrackingPipeline(tape_reference=...)``: the matched tape under the camera.

        Only when the camera sees the tape (``vision.tape.visible``). Of the HMM's candidates for
        ``pose``, those whose direction agrees with the tape direction seen (pose heading + tape
        angle, within ``feedback_max_angle_deg``; modulo pi when the color order is unresolved)
        are kept; the one with the highest posterior is returned if its posterior among them is at
        least ``feedback_min_confidence``. Does not change state: the navigator's :meth:`update`
        with the corrected pose does that.
        """
        tape = getattr(vision, "tape", None)
        if tape is None or not getattr(tape, "visible", False):
            return None
        step = self._peek_step(pose)
        if step is None:
            return None
        seen_rad = pose.heading_rad + float(getattr(tape, "angle_rad", math.nan))
        resolved = getattr(tape, "order_resolved", True)
        agree = not math.isfinite(seen_rad)
        log_alpha = step.log_alpha
        post = [(math.exp(log_alpha[j]), j) for j, c in enumerate(step.cands)
                if agree or self._agrees(c, seen_rad, resolved)]
        if not post:
            return None
        p_best, best = max(post, key=lambda pj: pj[0])  # (the first of equal ones, as argmax)
        if p_best < self.config.feedback_min_confidence * sum(p for p, _ in post):
            return None
        return project_on_edge(self.graph, step.cands[best][1], pose.x_m, pose.y_m)

    def _agrees(self, cand: tuple, seen_rad: float, order_resolved: bool) -> bool:
        theta = cand[5] + (math.pi if cand[1] in self._flipped else 0.0)
        diff = abs(math.remainder(seen_rad - theta, 2.0 * math.pi))
        if not order_resolved:
            diff = min(diff, math.pi - diff)
        return diff <= self._max_angle_rad

    def _peek_step(self, pose: Pose) -> _Step | None:
        """The HMM step :meth:`update` would add for ``pose`` (the last one if it barely moved)."""
        if not self._steps or self._jumped(pose):
            return self._initial_step(pose)
        if self._moved_m(self._steps[-1], pose) < self.config.min_step_m:
            return self._steps[-1]
        return self._new_step(pose)[0]

    # ------------------------------------------------------------------ state changes

    def _track_loss(self, t_s: float, tape_visible: bool) -> None:
        if tape_visible:
            since = self._lost_since_s
            if since is not None and t_s - since >= self.config.reinit_after_lost_s:
                self.reset()
            self._lost_since_s = None
        elif self._lost_since_s is None:
            self._lost_since_s = t_s

    def _jumped(self, pose: Pose) -> bool:
        prev = self._last_pose
        if prev is None:
            return False
        moved = math.hypot(pose.x_m - prev.x_m, pose.y_m - prev.y_m)
        dt_s = max(pose.t_s - prev.t_s, 0.0)
        return moved > self.config.jump_m + self.config.max_speed_mps * dt_s

    @staticmethod
    def _moved_m(step: _Step, pose: Pose) -> float:
        return math.hypot(pose.x_m - step.x_m, pose.y_m - step.y_m)

    # ------------------------------------------------------------------ HMM maths

    def _candidates(self, pose: Pose) -> list[tuple]:
        found = self.graph.hits(pose.x_m, pose.y_m, self.config.radius_m)
        if not found:  # the nearest tape (candidates(..., inf)[:1], by the spatial index)
            found = [self.graph.nearest_hit(pose.x_m, pose.y_m)] if self.graph.has_tape else []
        return found[: self.config.max_candidates]

    def _emission(self, cands: list[tuple], pose: Pose) -> list[float]:
        cfg = self.config
        sigma_m = math.hypot(cfg.sigma_m, min(pose.pos_sigma_m, cfg.pose_sigma_cap_m))
        sigma_h, heading, bidir = cfg.heading_sigma_rad, pose.heading_rad, self._bidir
        turn, half = 2.0 * math.pi, math.pi
        remainder = math.remainder
        out = []
        for c in cands:  # in floats (a few candidates; the same roundings as elementwise numpy)
            d = c[0] / sigma_m
            dh = abs(remainder(heading - c[5], turn))  # heading_error, inlined
            if bidir.get(c[1], True):
                dh = min(dh, half - dh)
            dh = dh / sigma_h
            out.append(-0.5 * d * d - 0.5 * dh * dh)
        return out

    def _initial_step(self, pose: Pose) -> _Step | None:
        cands = self._candidates(pose)
        if not cands:
            return None
        log_e = self._emission(cands, pose)
        norm, top = _lse(log_e), max(log_e)
        return _Step(pose.t_s, pose.x_m, pose.y_m, cands, [(c[1], c[2]) for c in cands], [v - top for v in log_e],
                     [-1] * len(cands), [v - norm for v in log_e])

    def _new_step(self, pose: Pose) -> tuple[_Step | None, bool]:
        """The next step after the last one, and whether the HMM broke (no transition possible).

        In plain floats (module docstring): for every candidate j, the Viterbi maximum over the
        previous candidates i of log_v_i + log T_ij (the first of equal ones, as numpy's argmax)
        and the forward log-sum-exp of log_alpha_i + log T_ij in the same loop over i."""
        if not self._steps:
            return self._initial_step(pose), False
        prev = self._steps[-1]
        cands = self._candidates(pose)
        if not cands:
            return None, False
        walked_m = self._moved_m(prev, pose)
        ends = [(c[1], c[2]) for c in cands]
        neg_beta = -self.config.beta_m  # (-|x|) / b == |x| / (-b) exactly
        log_t = [[abs(g - walked_m) / neg_beta for g in row] for row in self.distances.between_many(prev.ends, ends)]
        log_e = self._emission(cands, pose)
        prev_v, prev_alpha = prev.log_v, prev.log_alpha
        rows = range(1, len(prev_v))
        exp, log, inf = math.exp, math.log, math.inf
        log_v, back, log_alpha = [], [], []
        for j, e_j in enumerate(log_e):
            t0 = log_t[0][j]
            arg, best = 0, prev_v[0] + t0
            terms = [prev_alpha[0] + t0]
            for i in rows:
                t = log_t[i][j]
                score = prev_v[i] + t
                if score > best:
                    arg, best = i, score
                terms.append(prev_alpha[i] + t)
            back.append(arg)
            log_v.append(best + e_j)
            if len(terms) == 1:  # one term: its log-sum-exp is itself
                log_alpha.append(terms[0] + e_j)
                continue
            top = max(terms)
            if top == -inf:  # no previous candidate reaches this one
                log_alpha.append(-inf)
                continue
            total = 0.0
            for v in terms:  # in index order, as numpy sums a column
                total += exp(v - top)
            log_alpha.append(top + log(total) + e_j)
        top = max(log_v)
        if top == -inf:  # HMM break (no finite score; none is +inf or NaN): start again from this pose
            return self._initial_step(pose), True
        norm = _lse(log_alpha)
        return _Step(pose.t_s, pose.x_m, pose.y_m, cands, ends, [v - top for v in log_v], back,
                     [v - norm for v in log_alpha]), False

    def _commit_lagged(self, now_s: float) -> None:
        """Commit steps older than the lag on the best path and prune what contradicts them."""
        while len(self._steps) > 1 and self._steps[0].t_s < now_s - self.config.lag_s:
            cur = self._steps[-1]
            ancestors = cur.back  # the chain back from the current step
            for step in reversed(self._steps[1:-1]):
                back = step.back
                ancestors = [back[a] for a in ancestors]
            oldest = self._steps[0]
            lv = cur.log_v
            keep = ancestors[max(range(len(lv)), key=lv.__getitem__)]
            self.committed.append(_hit_match(oldest.t_s, oldest.cands[keep], math.exp(oldest.log_alpha[keep])))
            if any(a != keep for a in ancestors):
                cur.log_v = [v if a == keep else -math.inf for a, v in zip(ancestors, cur.log_v)]
                cur.log_alpha = [v if a == keep else -math.inf for a, v in zip(ancestors, cur.log_alpha)]
            norm = _lse(cur.log_alpha)
            cur.log_alpha = [v - norm for v in cur.log_alpha]
            cur.best = -1
            self._steps.pop(0)

    def _report(self, step: _Step, t_s: float) -> MapMatch:
        best, conf = step.best_of()
        return _hit_match(t_s, step.cands[best], conf)

    def _reproject(self, pose: Pose) -> MapMatch:
        step = self._steps[-1]
        best, conf = step.best_of()
        pos = project_on_edge(self.graph, step.cands[best][1], pose.x_m, pose.y_m)
        return to_match(pose.t_s, pos, conf)
