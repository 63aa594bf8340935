"""PDR-only tracking still prompts every turn, before it, and never says "arrived" early (issue 20).

Before, every turn prompt of a PDR-only walk became "Position uncertain, walk on to the next
marker" (a fixed 1.5 m sigma threshold), and "You have arrived" came 10 m short. Now the prompts
are brought forward by the along-route sigma and said "about N metres" when the walker is before
the right junction with 90 % probability; arrival needs 80 % probability of being within 2 m.
The demo's route (entrance -> cafe, two turns) on 10 seeds, IMU only: about 8 s of CPU.
"""

from __future__ import annotations

import math

import numpy as np

from runtime.nav.accuracy import nav_accuracy, truth_xy
from runtime.nav.navigator import Navigator
from runtime.nav.session import start_from_place
from runtime.sim import simulate
from runtime.sim.scenarios import SCENARIOS

EARLY_M = 3.0  # [m] no arrival said farther than this from the destination


def test_pdr_only_prompts_every_turn_in_time_and_arrives_only_when_sure(museum):
    route = museum.route(museum.resolve("entrance"), museum.resolve("cafe"))
    prompted = [t for t in route.turns if abs(t.angle_rad) >= math.radians(22.5) or t.branches > 2]
    for seed in range(10):
        sim = simulate(museum.venue, ["entrance", "cafe"], SCENARIOS["demo"].config, seed, graph=museum)
        nav = Navigator.create(museum.venue, museum, "cafe", sim.camera, mode="pdr",
                               start=start_from_place(museum, "entrance", "cafe"), keep_track=None)
        for item in sim.imu_samples():
            nav.feed(item)
        truth, goal = list(sim.truth), nav.engine.goal
        arrival = next((e for e in nav.events if e.kind == "arrival"), None)
        acc = nav_accuracy(museum, truth, nav.track, nav.engine.turn_passes, arrival, goal)
        assert acc.turns == len(prompted) and acc.all_turns_in_time, (seed, acc)
        assert not [e for e in nav.events if e.kind == "uncertain"], seed
        turns = [e.text for e in nav.events if e.kind == "turn" and not e.text.startswith("Continue straight")]
        assert all(t.startswith("In about ") for t in turns), turns  # PDR: never "now", always "about"
        for ev in (e for e in nav.events if e.kind in ("arrival", "near_goal")):
            tx, ty = truth_xy(truth, ev.t_s)
            far_m = float(np.hypot(tx - goal.x_m, ty - goal.y_m))
            assert ev.kind != "arrival" or far_m <= EARLY_M, (seed, ev.text, far_m)
            assert ev.kind != "near_goal" or far_m <= 2 * EARLY_M, (seed, ev.text, far_m)
