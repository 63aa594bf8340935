"""The flow odometry: pairs prorated over a window, gaps filled from the neighbours, outliers refused."""

from __future__ import annotations

import math

import pytest

from runtime.fusion.odometry import FlowOdometry


def _odometry(*pairs: tuple[float, float, float]) -> FlowOdometry:
    odo = FlowOdometry(memory_s=3.0)
    for t, dt, d in pairs:
        assert odo.add(t, dt, d)
    return odo


def test_pairs_straddling_the_window_count_by_their_share():
    odo = _odometry((0.1, 0.1, 0.10), (0.2, 0.1, 0.20), (0.3, 0.1, 0.10))
    got = odo.measure(0.05, 0.25)
    assert got.dist_m == pytest.approx(0.5 * 0.10 + 0.20 + 0.5 * 0.10)
    assert got.covered_s == pytest.approx(0.2) and got.pairs == pytest.approx(2.0)
    assert got.filled_m == 0.0 and got.refused == 0
    assert (odo.start_s, odo.end_s) == (pytest.approx(0.0), pytest.approx(0.3))


def test_a_gap_is_filled_with_the_mean_speed_of_its_neighbours():
    odo = _odometry((0.1, 0.1, 0.10), (0.3, 0.1, 0.20))  # 1 m/s, nothing over [0.1, 0.2], 2 m/s
    got = odo.measure(0.0, 0.3)
    assert got.dist_m == pytest.approx(0.30) and got.covered_s == pytest.approx(0.2)
    assert got.filled_m == pytest.approx(0.1 * 1.5)


def test_the_window_beyond_the_last_pair_is_filled_with_its_speed():
    odo = _odometry((0.1, 0.1, 0.10), (0.2, 0.1, 0.12))
    got = odo.measure(0.0, 0.25)
    assert got.dist_m == pytest.approx(0.22) and got.filled_m == pytest.approx(0.05 * 1.2)


def test_a_pair_off_the_speed_range_is_refused_and_its_time_filled():
    odo = _odometry((0.1, 0.1, 0.11), (0.2, 0.1, -0.02), (0.3, 0.1, 0.13))  # the middle one locked off
    got = odo.measure(0.0, 0.3, (0.6, 2.4))
    assert got.refused == 1 and got.covered_s == pytest.approx(0.2)
    assert got.dist_m + got.filled_m == pytest.approx(0.11 + 0.12 + 0.13)
    assert odo.measure(0.0, 0.3).dist_m == pytest.approx(0.22)  # without a range: taken as it is


def test_a_starting_walk_keeps_its_slow_pairs_until_it_is_under_way():
    odo = _odometry((0.1, 0.1, 0.0), (0.2, 0.1, 0.03), (0.3, 0.1, 0.09), (0.4, 0.1, 0.01), (0.5, 0.1, 0.11))
    got = odo.measure(0.0, 0.5, (0.6, 2.4), starting=True)
    assert got.refused == 1  # 0.01 m after the walk reached 0.9 m/s; the standing and slow start kept
    assert got.dist_m == pytest.approx(0.0 + 0.03 + 0.09 + 0.11)
    assert odo.measure(0.0, 0.5, (0.6, 2.4)).refused == 3


def test_overlapping_and_out_of_order_pairs():
    odo = _odometry((0.1, 0.1, 0.10))
    assert odo.add(0.25, 0.2, 0.20)  # starts before 0.1: only its share after 0.1 is new
    assert odo.measure(0.0, 0.25).dist_m == pytest.approx(0.10 + 0.15)
    assert not odo.add(0.2, 0.05, 0.05)  # ends before the latest: ignored
    assert odo.measure(0.0, 0.25).dist_m == pytest.approx(0.25)


def test_memory_and_clock_shift():
    odo = FlowOdometry(memory_s=1.0)
    for k in range(1, 41):
        odo.add(0.1 * k, 0.1, 0.1)
    assert odo.start_s == pytest.approx(2.9) and odo.end_s == pytest.approx(4.0)
    odo.shift(-3.0)
    assert odo.measure(0.0, 1.0).dist_m == pytest.approx(1.0)
    assert math.isinf(FlowOdometry(1.0).end_s) and FlowOdometry(1.0).measure(0.0, 1.0).pairs == 0.0
