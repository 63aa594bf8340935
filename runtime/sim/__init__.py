"""The walk simulator: a seeded, realistic walk through a venue as camera + IMU streams with truth.

* :func:`simulate` -> :class:`Simulation` with a lazy ``stream()`` of IMU samples and frames;
* :func:`write_recording` writes it as a recording plus ``truth*.csv``;
* :class:`SimConfig` holds every knob; ``SimConfig.clean()`` turns all noise off;
* :data:`SCENARIOS`: the paper's experiments and the demo walk; :data:`WALKERS`: walker profiles;
* :func:`tape_truth`: the tape angle and offset a perfect tape detector reports at a pose.

Modules: ``config`` (settings), ``route`` (waypoints -> passes and stops), ``path`` (rounded corners,
cross-track wander), ``walker`` (steps and rests in time), ``phone`` (pose of the hand-held phone),
``imu`` (accelerometer and gyroscope), ``floor`` (textures), ``canvas`` (top-down floor tiles with
tapes), ``markers`` (ArUco / QR bitmaps), ``render`` (camera frames), ``simulate`` (top level),
``output`` (recording writer), ``truth`` (reference tape observations), ``scenarios`` (presets).
"""

from runtime.sim.config import SimConfig
from runtime.sim.output import WriteSummary, write_recording
from runtime.sim.scenarios import SCENARIOS, WALKERS, Scenario
from runtime.sim.simulate import Simulation, TrueStep, simulate
from runtime.sim.truth import TapeTruth, tape_truth

__all__ = [
    "SimConfig", "Simulation", "TrueStep", "simulate", "write_recording", "WriteSummary",
    "SCENARIOS", "WALKERS", "Scenario", "TapeTruth", "tape_truth",
]
