"""A lift's texts said when they are true (review of issue 22): the call at its door, what to do
inside once the rider is in the car, the way out once the ride has ended; not all three at the
door (~20 s of speech a blind rider had to hold in memory, two of them not true yet).

Fed a synthetic IMU of a lift ride (the phone held still, gravity along z), no camera: fast.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from runtime.camera import camera_from_fov
from runtime.nav.floors import LevelNavigator
from runtime.values import ImuSample
from runtime.venue.loader import load_venue

VENUE = Path(__file__).resolve().parents[3] / "venues" / "civic-library"
G = 9.80665


@pytest.fixture(scope="module")
def library():
    return load_venue(VENUE)


def _at_door(library, t0=20.0):
    nav = LevelNavigator(library, "entrance", "map_room", camera_from_fov(192, 144), profile="lift-only", mode="pdr")
    nav._nav = None
    ev = type("E", (), {"t_s": t0, "haptic": (), "residual_m": 1.8, "edge": "lobby_lift", "offset_m": 3.2,
                        "pose": (3.2, 5.0, 0.0)})()
    return nav, nav._arrived_at_connector(ev)


def _ride(t0, wait_s, turn_rad, seed=0, walk_s=0.0):
    """IMU at 100 Hz: (the last steps to the door: a swing whose mean is not g,) waiting at the
    door, turning inside, up 3 m (0.8 m/s^2 to 1 m/s), the doors."""
    rng = np.random.default_rng(seed)
    phases = [(walk_s, "walk", 0.0), (wait_s, 0.0, 0.0), (2.5, 0.0, turn_rad / 2.5), (1.25, 0.8, 0.0), (1.75, 0.0, 0.0),
              (1.25, -0.8, 0.0), (2.0, 0.0, 0.0)]
    out, t, marks = [], t0, []
    for dur, a, w in phases:
        marks.append(t)
        for _ in range(int(round(dur * 100))):
            f = rng.normal(0.0, 0.05, 3)
            if a == "walk":  # steps at 2 Hz; the mean along gravity 0.3 m/s^2 short of g
                a_t = 2.5 * math.sin(4.0 * math.pi * t) - 0.6 * math.sin(2.0 * math.pi * t) ** 2
            else:
                a_t = a
            out.append(ImuSample(t, f[0], f[1], G + a_t + f[2], 0.0, 0.0, w + rng.normal(0.0, 0.003)))
            t += 0.01
    marks.append(t)
    return out, marks[1:]  # marks: wait, turn, accel, cruise, brake, doors, end


def test_at_the_lift_door_only_the_call_is_said(library):
    _, said = _at_door(library)
    texts = [e.text for e in said if e.kind == "connector"]
    assert texts == ["At the lift. The call button is to the right of the door, at waist height. "
                     "Press the up button to call it."]


@pytest.mark.parametrize("turn, walk_s", [(math.pi, 0.0), (0.0, 0.0), (math.pi, 2.0)])
def test_inside_once_in_the_car_and_the_way_out_once_the_ride_ended(library, turn, walk_s):
    """(walk_s: the door's text is said ~2 m before it, the rider still walking: gravity taken as
    the mean over those steps left a bias and the ride's end was never seen.)"""
    nav, _ = _at_door(library)
    imu, (wait, turned, accel, cruise, brake, doors, end) = _ride(20.0, 6.0, turn, walk_s=walk_s)
    said = [e for s in imu for e in nav.feed(s) if e.kind == "connector"]
    inside = [e for e in said if "Press the button for level 1, First floor." in e.text]
    leave = [e for e in said if e.text.startswith("When the doors open at level 1")]
    assert len(inside) == 1 and len(leave) == 1 and len(said) == 2
    if turn:  # turned round after the wait: likely in the car, not known: said as a condition
        assert turned < inside[0].t_s < accel and inside[0].text.startswith("Once inside the lift:")
    else:  # no turn: said when the ride started (then the rider is in the car)
        assert accel < inside[0].t_s < accel + 1.0 and inside[0].text.startswith("Inside the lift:")
    assert brake + 1.25 <= leave[0].t_s < doors + 1.5  # the ride over, by the time the doors open


def test_without_evidence_the_inside_text_comes_after_the_expected_wait_as_a_condition(library):
    nav, _ = _at_door(library)
    rng = np.random.default_rng(1)
    said = []
    for i in range(int((library.connector("lift").wait_s + 12.0) * 100)):  # standing still, nothing moves
        f = rng.normal(0.0, 0.05, 3)
        said += [e for e in nav.feed(ImuSample(20.0 + i * 0.01, f[0], f[1], G + f[2], 0.0, 0.0, 0.0))
                 if e.kind == "connector"]
    assert [e.text.split(":")[0] for e in said] == ["Once inside the lift"]
    assert not any(e.text.startswith("When the doors open") for e in said)  # no ride: no way out said


@pytest.mark.parametrize("profile, first", [("lift-only", "the lift, 10 metres"), ("avoid-escalators", "the stairs, 10 metres"),
                                            ("shortest", "the escalator, 15 metres")])
def test_the_start_names_the_destination_and_its_level_then_the_connector(library, profile, first):
    """It said "Route to the escalator, 15 metres.": not the place the person chose."""
    nav = LevelNavigator(library, "entrance", "map_room", camera_from_fov(192, 144), profile=profile, mode="pdr")
    rng = np.random.default_rng(0)
    said = []
    for i in range(300):  # standing at the entrance, 3 s
        f = rng.normal(0.0, 0.05, 3)
        said += nav.feed(ImuSample(i * 0.01, f[0], f[1], G + f[2], 0.0, 0.0, 0.0))
    start = [e.text for e in said if e.kind == "start"]
    assert start == [f"Route to Map room, on level 1, First floor: first {first}. Walk straight on along the tape."]
