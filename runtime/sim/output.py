"""Writing a simulation to disk: a recording (through :class:`runtime.recording.RecordingWriter`)
plus the simulator's truth files.

Files beside the recording's own ``meta.yaml``, ``imu.csv``, ``frames.csv`` + frames:

* ``truth.csv`` ``t_s,x,y,heading``: the phone's floor point (straight below the camera) and the
  heading (device +y projected on the floor, radians CCW from +x, wrapped to (-pi, pi]) at 100 Hz;
* ``truth_steps.csv`` ``t_s,period_s,length_m,range_mps2``: every true step (start time, duration,
  length walked, peak-to-valley vertical acceleration);
* ``truth_frames.csv`` ``t_s,frame,x,y,heading,pitch_deg,roll_deg,height_m,dropped,tape_edge,
  tape_angle_rad,tape_offset_m,tape_distance_m``: the true camera pose at every nominal frame time;
  ``frame`` is the index in ``frames.csv`` or -1 when the frame was dropped (``dropped`` = 1); the
  ``tape_*`` columns are the nearest tape as a :class:`runtime.values.TapeObservation` would report
  it (:func:`runtime.sim.truth.tape_truth`).

Everything is written into the writer's staging folder and appears atomically on close.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from runtime.errors import UsageError
from runtime.fsio import atomic_write_text
from runtime.recording.writer import RecordingWriter
from runtime.sim.simulate import Simulation
from runtime.sim.truth import tape_truth
from runtime.values import FrameSample, TruthSample

__all__ = ["WriteSummary", "write_recording"]


@dataclass(frozen=True, slots=True)
class WriteSummary:
    """What :func:`write_recording` wrote and how long it took [s]."""

    path: str
    n_imu: int
    n_frames: int
    n_dropped: int
    n_truth: int
    n_steps: int
    duration_s: float
    distance_m: float
    elapsed_s: float


def _truth_steps_csv(sim: Simulation) -> str:
    lines = ["t_s,period_s,length_m,range_mps2"]
    lines += [f"{s.t_s:.6f},{s.period_s:.6f},{s.length_m:.6f},{s.range_mps2:.6f}" for s in sim.truth_steps]
    return "\n".join(lines) + "\n"


def _truth_frames_csv(sim: Simulation) -> str:
    p = sim.track.at(sim.frame_t_s)
    heading = np.angle(np.exp(1j * p["yaw_rad"]))
    index = np.cumsum(~sim.frame_dropped) - 1
    lines = ["t_s,frame,x,y,heading,pitch_deg,roll_deg,height_m,dropped,tape_edge,tape_angle_rad,tape_offset_m,tape_distance_m"]
    for k, t in enumerate(sim.frame_t_s):
        d = bool(sim.frame_dropped[k])
        tape = tape_truth(sim.graph, float(p["x_m"][k]), float(p["y_m"][k]), float(heading[k]))
        lines.append(
            f"{t:.6f},{-1 if d else int(index[k])},{p['x_m'][k]:.6f},{p['y_m'][k]:.6f},{heading[k]:.6f},"
            f"{np.degrees(p['pitch_rad'][k]):.4f},{np.degrees(p['roll_rad'][k]):.4f},{p['height_m'][k]:.5f},{int(d)},"
            f"{tape.edge_id},{tape.angle_rad:.6f},{tape.offset_m:.6f},{tape.distance_m:.6f}"
        )
    return "\n".join(lines) + "\n"


def write_recording(sim: Simulation, out_path: str | os.PathLike, *, overwrite: bool = False, video: bool = False) -> WriteSummary:
    """Write ``sim`` as a recording folder at ``out_path`` with ``truth*.csv``.

    Args:
        overwrite: replace an existing ``out_path`` (otherwise that is a UsageError).
        video: store frames as ``frames.avi`` (MJPG) instead of PNG files; the video's JPEG
            compression then stands in for the simulated one (at the config's ``jpeg_quality``).
    """
    out = Path(out_path)
    if out.exists() and not overwrite:
        raise UsageError(f"{out} already exists", hint="choose another --out, or add --force to replace it")
    t0 = time.perf_counter()
    n_frames = 0
    quality = sim.config.jpeg_quality or 95
    with RecordingWriter(out, sim.meta, video=video, jpeg_quality=quality) as writer:
        for s in sim.stream(compress=not video):
            if isinstance(s, FrameSample):
                writer.add_frame(s.t_s, s.image)
                n_frames += 1
            else:
                writer.add_imu(s)
        tr = sim.track
        heading = np.angle(np.exp(1j * tr.yaw_rad))
        for t, x, y, h in zip(tr.t_s, tr.x_m, tr.y_m, heading):
            writer.add_truth(TruthSample(float(t), float(x), float(y), float(h)))
        atomic_write_text(writer.staging / "truth_steps.csv", _truth_steps_csv(sim))
        atomic_write_text(writer.staging / "truth_frames.csv", _truth_frames_csv(sim))
        n_imu, n_truth = writer.n_imu, writer.n_truth
    return WriteSummary(str(out), n_imu, n_frames, int(sim.frame_dropped.sum()), n_truth, len(sim.truth_steps),
                        sim.duration_s, sim.distance_m, time.perf_counter() - t0)
