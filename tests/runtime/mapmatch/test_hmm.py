"""The online HMM matcher on hand-built graphs with synthetic, seeded pose sequences."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from runtime.mapmatch import MapMatchConfig, MapMatcher
from runtime.mapmatch.distances import GraphDistances
from runtime.mapmatch.hmm import _logsumexp, heading_error
from tests.synthetic_poses import pose_at, walk


def test_graph_distances_on_the_tee(tee):
    d = GraphDistances(tee)
    a = tee.position("e1", 2.0)
    assert d.between(a, tee.position("e1", 7.5)) == pytest.approx(5.5)
    assert d.between(a, tee.position("e3", 3.0)) == pytest.approx(8.0 + 3.0)
    assert d.between(tee.position("e2", 4.0), tee.position("e3", 3.0)) == pytest.approx(7.0)
    assert d.nodes("A", "D") == pytest.approx(20.0)


@pytest.mark.parametrize("graph_name", ["tee", "ladder"])
def test_graph_distances_equal_the_formula_over_node_ends_exactly(graph_name, request):
    """The cached edge-pair lookups give exactly the module docstring's minimum, term for term."""
    graph = request.getfixturevalue(graph_name)
    d = GraphDistances(graph)
    rng = np.random.default_rng(5)
    edges = [e for e in graph.venue.edges]
    for _ in range(300):
        ea, eb = rng.choice(len(edges), 2)
        ea, eb = edges[ea], edges[eb]
        a = graph.position(ea.id, rng.uniform(0.0, graph.length(ea.id)))
        b = graph.position(eb.id, rng.uniform(0.0, graph.length(eb.id)))
        best = abs(a.offset_m - b.offset_m) if ea.id == eb.id else math.inf
        for n, da in ((ea.from_node, a.offset_m), (ea.to_node, graph.length(ea.id) - a.offset_m)):
            for m, db in ((eb.from_node, b.offset_m), (eb.to_node, graph.length(eb.id) - b.offset_m)):
                best = min(best, da + d.nodes(n, m) + db)
        assert d.between(a, b) == best


def test_logsumexp_matches_the_direct_sum_and_keeps_all_minus_inf_slices():
    rng = np.random.default_rng(3)
    a = rng.normal(-3.0, 2.0, size=(4, 3))
    a[1, 2] = -np.inf
    np.testing.assert_allclose(_logsumexp(a[0]), np.log(np.sum(np.exp(a[0]))), rtol=1e-12)
    np.testing.assert_allclose(_logsumexp(a, axis=0), np.log(np.sum(np.exp(a), axis=0)), rtol=1e-12)
    big = np.array([800.0, 799.0])  # exp overflows without the shift
    assert _logsumexp(big) == pytest.approx(800.0 + math.log1p(math.exp(-1.0)))
    a[:, 1] = -np.inf  # a candidate no previous one connects to
    out = _logsumexp(a, axis=0)
    assert out[1] == -np.inf and np.isfinite(out[[0, 2]]).all()
    assert _logsumexp(np.full(3, -np.inf)) == -np.inf
    assert _logsumexp(np.array([-2.5])) == -2.5 and _logsumexp(np.array([[-np.inf, 1.0]]), axis=0).tolist() == [-np.inf, 1.0]


_PROBE = np.random.default_rng(0).uniform(-60.0, 0.0, 2000)
NUMPY_EXP_IS_LIBM = (np.exp(_PROBE).tolist() == [math.exp(v) for v in _PROBE.tolist()]
                     and np.log(1.0 - _PROBE).tolist() == [math.log(1.0 - v) for v in _PROBE.tolist()])
libm_numpy = pytest.mark.skipif(not NUMPY_EXP_IS_LIBM, reason="numpy's float64 exp/log here are its own kernels "
                                "(AVX-512), not the C library's that the matcher's plain-float sums call")


@libm_numpy
def test_logsumexp_of_a_vector_is_the_keepdims_formula_bit_for_bit():
    """The vector fast path (a scalar maximum) gives exactly the floats of the general formula."""
    rng = np.random.default_rng(8)
    for n in range(2, 10):
        for _ in range(100):
            a = rng.normal(-5.0, 10.0 ** rng.uniform(-2, 2), size=n)
            a[rng.random(n) < 0.2] = -np.inf
            if not np.isfinite(a).any():
                continue
            m = a.max(axis=0, keepdims=True)
            assert _logsumexp(a) == m.squeeze(axis=0) + np.log(np.exp(a - m).sum(axis=0))


@libm_numpy
def test_logsumexp_of_columns_is_the_keepdims_formula_bit_for_bit():
    """The columns' fast path (a broadcast row of maxima) gives exactly the general formula's floats."""
    rng = np.random.default_rng(9)
    for m in range(2, 9):
        for n in range(1, 9):
            a = rng.normal(-5.0, 10.0 ** rng.uniform(-2, 2), size=(m, n))
            a[rng.random((m, n)) < 0.2] = -np.inf
            top = a.max(axis=0, keepdims=True)
            if not np.isfinite(top).all():
                continue
            assert _logsumexp(a, axis=0).tolist() == (top.squeeze(axis=0) + np.log(np.exp(a - top).sum(axis=0))).tolist()


@pytest.mark.parametrize("graph_name", ["tee", "ladder"])
def test_between_many_is_between_for_every_pair_bit_for_bit(graph_name, request):
    graph = request.getfixturevalue(graph_name)
    d = GraphDistances(graph)
    rng = np.random.default_rng(11)
    edges = [e.id for e in graph.venue.edges]
    for _ in range(100):
        a = [graph.position(e, rng.uniform(0.0, graph.length(e))) for e in rng.choice(edges, rng.integers(1, 5)).tolist()]
        b = [graph.position(e, rng.uniform(0.0, graph.length(e))) for e in rng.choice(edges, rng.integers(1, 5)).tolist()]
        got = d.between_many([(p.edge_id, p.offset_m) for p in a], [(q.edge_id, q.offset_m) for q in b])
        assert got == [[d.between(p, q) for q in b] for p in a]


def test_heading_error_either_way_on_two_way_tape():
    assert heading_error(math.pi, 0.0, bidirectional=True) == pytest.approx(0.0)
    assert heading_error(math.pi, 0.0, bidirectional=False) == pytest.approx(math.pi)
    assert heading_error(0.3, -0.2, bidirectional=True) == pytest.approx(0.5)


def test_noiseless_walk_round_the_corner_matches_exactly(tee):
    matcher = MapMatcher(tee)
    for t_s, x, y, h in walk([(1, 0), (10, 0), (10, 8)]):
        m = matcher.update(pose_at(t_s, x, y, h))
        if x < 9.5:
            assert m.edge_id == "e1" and m.offset_m == pytest.approx(x, abs=1e-6)
        elif y > 0.5:
            assert m.edge_id == "e3" and m.offset_m == pytest.approx(y, abs=1e-6)
        if x < 9.5 or y > 0.5:
            assert abs(m.cross_track_m) < 1e-6
    assert matcher.resets == 0


def test_cross_track_sign_is_left_positive(tee):
    m = MapMatcher(tee).update(pose_at(0.0, 4.0, 0.4, 0.0))
    assert m.edge_id == "e1" and m.cross_track_m == pytest.approx(0.4)
    m = MapMatcher(tee).update(pose_at(0.0, 4.0, -0.3, 0.0))
    assert m.cross_track_m == pytest.approx(-0.3)


def test_junction_resolved_as_the_walker_moves_on(tee):
    """Noisy poses through the junction: once 1.5 m up the branch, the match and the committed
    (fixed-lag) stream are on e3 and never on e2, the branch not taken."""
    rng = np.random.default_rng(7)
    matcher = MapMatcher(tee)
    for t_s, x, y, h in walk([(2, 0), (10, 0), (10, 8)]):
        p = pose_at(t_s, x + rng.normal(0, 0.15), y + rng.normal(0, 0.15), h + rng.normal(0, 0.1))
        m = matcher.update(p)
        if y > 1.5:
            assert m.edge_id == "e3"
    # the junction point itself belongs to every edge there; beyond 0.5 m from B, never e2
    assert not [c for c in matcher.committed if c.edge_id == "e2" and c.offset_m > 0.5]
    assert [c.edge_id for c in matcher.committed][-1] == "e3"


def test_parallel_tape_does_not_steal_the_match(ladder):
    """Walking P with poses biased 0.45 m towards Q (0.75 m away) and noisy: the nearest tape flips
    to Q many times, the HMM stays on P (reaching Q would mean a 40 m detour)."""
    rng = np.random.default_rng(11)
    matcher = MapMatcher(ladder)
    nearest_on_q = hmm_on_q = 0
    for t_s, x, y, h in walk([(1, 0), (18, 0)]):
        p = pose_at(t_s, x, y + 0.45 + rng.normal(0, 0.25), h)
        nearest_on_q += ladder.nearest(p.x_m, p.y_m).edge_id == "Q"
        m = matcher.update(p)
        hmm_on_q += x > 2.0 and m.edge_id == "Q"  # the very first poses have no history yet
    assert nearest_on_q >= 20
    assert hmm_on_q == 0


def test_pose_jump_reinitialises(ladder):
    matcher = MapMatcher(ladder)
    for t_s, x, y, h in walk([(1, 0), (5, 0)]):
        assert matcher.update(pose_at(t_s, x, y, h)).edge_id == "P"
    m = matcher.update(pose_at(t_s + 0.1, 6.0, 1.2, 0.0))  # a marker fix puts us on Q, 1.6 m away
    assert matcher.resets == 1
    assert m.edge_id == "Q"


def test_tape_lost_for_long_reinitialises_on_reacquisition(ladder):
    matcher = MapMatcher(ladder, MapMatchConfig(reinit_after_lost_s=2.0))
    samples = walk([(1, 0), (8, 0)])
    for t_s, x, y, h in samples:
        visible = not (2.0 <= t_s < 5.0)
        matcher.update(pose_at(t_s, x, y, h), tape_visible=visible)
    assert matcher.resets == 1


def test_short_tape_loss_keeps_history(ladder):
    matcher = MapMatcher(ladder, MapMatchConfig(reinit_after_lost_s=2.0))
    for t_s, x, y, h in walk([(1, 0), (8, 0)]):
        matcher.update(pose_at(t_s, x, y, h), tape_visible=not (2.0 <= t_s < 3.0))
    assert matcher.resets == 0


def test_tape_reference_only_when_tape_seen_and_never_mutates(tee):
    matcher = MapMatcher(tee)
    for t_s, x, y, h in walk([(1, 0), (6, 0)]):
        matcher.update(pose_at(t_s, x, y, h))
    n_committed = len(matcher.committed)
    probe = pose_at(t_s + 0.1, 6.4, 0.2, 0.0)
    seen = SimpleNamespace(tape=SimpleNamespace(visible=True))
    ref = matcher.tape_reference(probe, seen)
    assert ref.edge_id == "e1" and ref.offset_m == pytest.approx(6.4) and ref.cross_track_m == pytest.approx(0.2)
    assert matcher.tape_reference(probe, SimpleNamespace(tape=SimpleNamespace(visible=False))) is None
    assert matcher.tape_reference(probe, None) is None
    assert len(matcher.committed) == n_committed and matcher.last.offset_m == pytest.approx(6.0)


def test_far_from_every_tape_still_matches_nearest(tee):
    m = MapMatcher(tee).update(pose_at(0.0, 4.0, -6.0, 0.0))
    assert m.edge_id == "e1" and m.cross_track_m == pytest.approx(-6.0)


def test_confidence_is_a_probability(tee):
    matcher = MapMatcher(tee)
    confs = [matcher.update(pose_at(t, x, y, h)).confidence for t, x, y, h in walk([(1, 0), (10, 0), (10, 6)])]
    assert all(0.0 <= c <= 1.0 for c in confs)
    assert np.median(confs) > 0.9


def test_tape_reference_follows_the_direction_the_camera_sees(tee):
    """Near the junction, walking east on e1: a tape seen pointing north is e3, not e1; a tape seen
    pointing nowhere near any candidate gives no reference."""
    matcher = MapMatcher(tee)
    for t_s, x, y, h in walk([(5, 0), (9.6, 0)]):
        matcher.update(pose_at(t_s, x, y, h))
    probe = pose_at(t_s + 0.1, 9.8, 0.05, 0.0)

    def seen(angle_rad, resolved=True):
        return SimpleNamespace(tape=SimpleNamespace(visible=True, angle_rad=angle_rad, order_resolved=resolved))

    assert matcher.tape_reference(probe, seen(0.0)).edge_id in ("e1", "e2")  # east-west line
    assert matcher.tape_reference(probe, seen(math.pi / 2)).edge_id == "e3"
    assert matcher.tape_reference(probe, seen(-math.pi / 2, resolved=False)).edge_id == "e3"
    assert matcher.tape_reference(probe, seen(-math.pi / 2)) is None  # e3 points north, not south
    assert matcher.tape_reference(probe, seen(math.pi / 4)) is None


def test_projection_on_one_edge_agrees_with_the_candidates(ladder, tee):
    from runtime.mapmatch.distances import project_on_edge

    rng = np.random.default_rng(3)
    for graph in (ladder, tee):
        for x, y in rng.uniform(-2.0, 22.0, (40, 2)):
            for cand in graph.candidates(x, y, math.inf):
                p = project_on_edge(graph, cand.edge_id, x, y)
                assert p.offset_m == pytest.approx(cand.offset_m, abs=1e-9)
                assert p.distance_m == pytest.approx(cand.distance_m, abs=1e-9)
                if p.distance_m > 1e-6 and 0.0 < p.offset_m < graph.length(p.edge_id):
                    assert p.cross_track_m == pytest.approx(cand.cross_track_m, abs=1e-9)


@pytest.mark.parametrize("free_after_s, edge", [(2.0, "Q"), (1e9, "P")])
def test_off_the_tape_the_match_is_free_of_the_graph(ladder, free_after_s, edge):
    """Walking east on P, the walker drifts off it towards the parallel tape Q, ending 0.3 m from Q:
    with the tape out of view for 2 s the match is Q, the tape now nearest; with graph continuity
    (never free) it would stay on P, 40 m of tape away from Q."""
    matcher = MapMatcher(ladder, MapMatchConfig(free_after_lost_s=free_after_s, reinit_after_lost_s=1e9))
    for t_s, x, y, h in walk([(1, 0), (5, 0)]):
        matcher.update(pose_at(t_s, x, y, h), tape_visible=True)
    for t_s, x, y, h in walk([(5, 0), (9, 0.9), (12, 0.9)]):
        m = matcher.update(pose_at(t_s + 4.1, x, y, h), tape_visible=False)
    assert m.edge_id == edge


def test_committed_matches_are_a_bounded_history(tee):
    """Walking back and forth along e1 for more steps than are kept: the oldest commits fall out."""
    from runtime.mapmatch.hmm import COMMITTED_KEEP

    matcher = MapMatcher(tee)
    lap = walk([(1, 0), (9, 0), (1, 0)], speed_mps=2.5)  # 0.25 m between poses: one HMM step each
    t0, poses = 0.0, 0
    while poses < COMMITTED_KEEP + 300:
        for t_s, x, y, h in lap[:-1]:
            matcher.update(pose_at(t0 + t_s, x, y, h))
            poses += 1
        t0 += lap[-1][0]
    assert len(matcher.committed) == COMMITTED_KEEP
    newest = matcher.committed[-1]
    assert newest.edge_id == "e1" and matcher.last.t_s - newest.t_s < 2 * MapMatchConfig().lag_s


def test_the_first_search_reach_follows_the_edge_lengths_and_distances_do_not_depend_on_it():
    from runtime.evaluation.campus import campus_venue
    from runtime.mapmatch.distances import default_reach_m
    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    demo = VenueGraph(load_venue(find_venue("demo-museum")))
    campus = VenueGraph(campus_venue(200))
    assert default_reach_m(campus) == pytest.approx(2 * 8.0 + 6.0 + 1.0, abs=0.5)  # an 8 m grid
    assert 40.0 < default_reach_m(demo) < 60.0  # edges of 14-28 m
    rng = np.random.default_rng(3)
    for graph in (demo, campus):
        near, wide = GraphDistances(graph), GraphDistances(graph, reach_m=math.inf)
        nodes = [n.id for n in graph.venue.nodes]
        for a, b in rng.choice(nodes, size=(200, 2)):
            assert near.nodes(a, b) == wide.nodes(a, b)  # the same float, found by a wider search if need be
