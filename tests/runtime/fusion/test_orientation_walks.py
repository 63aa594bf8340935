"""End to end: a short simulated walk with the phone upside down, in landscape or turned mid-walk ends
as close to the truth as in portrait (the device-orientation stage of the tracking pipeline, issue 9)."""

from __future__ import annotations

import math

import pytest

from runtime.evaluation.faults import SENSOR_SIZE, Fault, _landscape_sim, _sensor_camera, _square_sim, _turned
from runtime.fusion.pipeline import track
from runtime.venue.graph import VenueGraph

SEED = 5
STILL_S = 4.0  # [s] standing at the start (the gyro bias), shorter than the scenario's 10 s

FAULTS = {
    "portrait": Fault("portrait", "reference"),
    "upside-down": Fault("upside-down", "", _turned(2)),
    "landscape": Fault("landscape", "", _turned(1), sim=_landscape_sim, camera=_sensor_camera),
    "turned-upside-down": Fault("turned", "", _turned(2, STILL_S + 3.0, size=SENSOR_SIZE), sim=_square_sim,
                                camera=_sensor_camera),
    "turned-landscape": Fault("turned", "", _turned(1, STILL_S + 3.0, size=SENSOR_SIZE), sim=_square_sim,
                              camera=_sensor_camera),
}


@pytest.fixture(scope="module")
def s_path():
    from runtime.sim.scenarios import SCENARIOS
    from runtime.venue.loader import find_venue, load_venue

    sc = SCENARIOS["s-path"]
    venue = load_venue(find_venue(sc.venue_id))
    return venue, VenueGraph(venue), list(sc.waypoints), sc.settings().with_(stand_still_s=STILL_S)


def _end_error_m(s_path, fault: Fault):
    from runtime.sim import simulate

    venue, graph, waypoints, cfg = s_path
    sim = simulate(venue, waypoints, fault.sim(cfg) if fault.sim else cfg, SEED, graph=graph)
    camera = fault.camera(sim.camera) if fault.camera else sim.camera
    first, last = sim.truth[0], sim.truth[-1]
    stream = fault.stream(sim.stream(), None) if fault.stream else sim.stream()
    res = track(stream, venue, graph, camera, "fused", start=(first.x_m, first.y_m, first.heading_rad))
    end = res.poses[-1]
    return math.hypot(end.x_m - last.x_m, end.y_m - last.y_m), res.stats


@pytest.fixture(scope="module")
def portrait(s_path):
    return _end_error_m(s_path, FAULTS["portrait"])


@pytest.mark.parametrize("name", ["upside-down", "landscape", "turned-upside-down", "turned-landscape"])
def test_a_walk_held_otherwise_ends_as_close_as_in_portrait(s_path, portrait, name):
    ref_m, ref_stats = portrait
    err_m, stats = _end_error_m(s_path, FAULTS[name])
    assert ref_m < 0.5 and ref_stats.orientation_changes == 0
    assert err_m < 1.5 and err_m < ref_m + 0.5
    assert stats.orientation_changes == 1 and stats.tape_seen > 0.5 * ref_stats.tape_seen
