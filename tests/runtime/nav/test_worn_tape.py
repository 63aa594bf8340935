"""No off-tape distance from the pose: a worn stretch where the camera loses the tape (issue 20).

The walk (entrance -> museum shop, the simulator's frames) has a worn stretch: for 7.4 s the
frames show plain floor (the tape worn away), except now and then a single frame where the tape is
still visible. The walker keeps to the tape; the fused pose, on the IMU alone meanwhile, drifts.
Before, the user heard "The tape is 20 centimetres to your left" with the truth 0.01 m from the
tape. Now a distance is only ever said from an offset the camera measured in the last second, so
none may be said while the truth is within 0.1 m of the tape; the rest is "Tape lost: sweep"; and
a single frame with the tape is not "You are back on the tape". (The simulator's pose drifts less
here than the issue's did; tests/runtime/guidance/test_engine.py drives the engine with a pose 2 m
off while the truth is on the tape.) About 5 s of CPU.
"""

from __future__ import annotations

import numpy as np
import pytest

from runtime.nav.accuracy import truth_xy
from runtime.nav.navigator import Navigator
from runtime.nav.session import start_from_place
from runtime.sim import simulate
from runtime.sim.config import SimConfig
from runtime.values import FrameSample

WORN = (5.0, 12.4)  # [s] the worn stretch: frames of plain floor
KEEP_EVERY = 25  # every 25th frame (2.5 s) in it still shows the tape (a less worn patch)
NEAR_M = 0.1  # [m] truth this close to the tape: no distance may be said


def _worn(items):
    k = 0
    for it in items:
        if isinstance(it, FrameSample) and WORN[0] <= it.t_s < WORN[1]:
            k += 1
            if k % KEEP_EVERY:
                img = it.image
                plain = np.empty_like(img)
                plain[...] = np.median(img.reshape(-1, img.shape[-1]), axis=0).astype(img.dtype)
                it = FrameSample(it.t_s, it.index, plain)
        yield it


@pytest.mark.parametrize("seed", [1, 2])
def test_no_off_tape_distance_while_on_the_tape(museum, seed):
    sim = simulate(museum.venue, ["entrance", "shop"], SimConfig(stand_still_s=3.0, frame_rate_hz=10.0), seed,
                   graph=museum)
    nav = Navigator.create(museum.venue, museum, "shop", sim.camera, start=start_from_place(museum, "entrance", "shop"))
    for item in _worn(sim.stream()):
        nav.feed(item)
    truth = list(sim.truth)
    off = [e for e in nav.events if e.kind == "off_tape"]
    assert off, "the worn stretch must make the camera lose the tape"
    for ev in off:
        tx, ty = truth_xy(truth, ev.t_s)
        on_tape = museum.nearest(float(tx), float(ty)).distance_m < NEAR_M
        if on_tape and "distance_m" in ev.extra:
            assert ev.extra["distance_m"] < NEAR_M, ev.text  # "the tape is right under you"
        if "distance_m" in ev.extra:
            assert ev.extra["source"] == "camera", ev.text
        else:
            assert ev.text.startswith("Tape lost: sweep slowly left and right"), ev.text
    # a single frame of a less worn patch is not "back on the tape" (before: three times on this walk)
    back = [e for e in nav.events if e.kind == "back_on_tape"]
    assert len(back) == 1 and back[0].t_s >= WORN[1]
    assert nav.engine.arrived
