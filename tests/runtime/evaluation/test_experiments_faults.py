"""run_walk honours every part of a fault: stream, venue, simulator set-up and runtime camera."""

from __future__ import annotations

import runtime.sim
from runtime.evaluation import experiments
from runtime.evaluation.experiments import run_walk
from runtime.evaluation.faults import STREAM_FAULTS


def test_the_physical_landscape_fault_is_rendered_in_landscape_and_tracked_like_portrait(monkeypatch):
    landscape = next(f for f in STREAM_FAULTS if f.name == "landscape")
    assert landscape.sim is not None and landscape.camera is not None
    seen: dict = {}
    real_simulate, real_run = runtime.sim.simulate, experiments._ModeRun

    def simulate(venue, waypoints, config, seed, **kw):
        seen["render"] = (config.width, config.height)
        return real_simulate(venue, waypoints, config, seed, **kw)

    def mode_run(mode, venue, graph, camera, start):
        seen["runtime camera"] = (camera.width, camera.height)
        return real_run(mode, venue, graph, camera, start)

    monkeypatch.setattr(runtime.sim, "simulate", simulate)
    monkeypatch.setattr(experiments, "_ModeRun", mode_run)
    res = run_walk("s-path", 1, ("fused",), fault=landscape)
    assert seen == {"render": (144, 192), "runtime camera": (192, 144)}  # landscape render, sensor-layout model
    assert not res.errors
    assert res.scores["fused"].end_error_m < 1.0, res.scores["fused"]
