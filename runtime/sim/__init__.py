"""The walk simulator: a seeded, realistic walk through a venue as camera + IMU streams with truth.

* :func:`simulate` (``runtime.sim.simulate``) -> :class:`Simulation` with lazy ``stream()``;
* :func:`write_recording` (``runtime.sim.output``) writes it as a recording plus truth files;
* :class:`SimConfig` holds every knob; ``SimConfig.clean()`` turns all noise off;
* :data:`SCENARIOS` (``runtime.sim.scenarios``): the paper's experiments and the demo walk.

Modules: ``config`` (settings), ``route`` (waypoints -> passes and stops), ``path`` (rounded corners,
cross-track wander), ``walker`` (steps and rests in time), ``phone`` (pose of the hand-held phone),
``imu`` (accelerometer and gyroscope), ``floor`` (textures), ``canvas`` (top-down floor tiles with
tapes), ``markers`` (ArUco / QR bitmaps), ``render`` (camera frames), ``simulate`` (top level).
"""

from runtime.sim.config import SimConfig
from runtime.sim.simulate import Simulation, TrueStep, simulate

__all__ = ["SimConfig", "Simulation", "TrueStep", "simulate"]
