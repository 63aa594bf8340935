"""Simulated walks across levels: each level's tape walked by the one-floor simulator, and the
connector between them synthesized: a lift ride, a flight of stairs, an escalator or a ramp.

The walk follows a :class:`~runtime.venue.levelroute.LevelRoute`. Each tape leg is
:func:`~runtime.sim.simulate.simulate` on its level's view (its markers drawn on that floor;
``hide_markers`` leaves some out, for walks whose marker is missing). Between legs:

- lift: standing at the door for ``LIFT_WAIT_S``, turning to face the way out (``TURN_S``), the
  ride (a vertical acceleration of ``LIFT_ACCEL_MPS2`` up to ``LIFT_SPEED_MPS``, then the same
  deceleration: what a phone's accelerometer feels along gravity), the doors opening (``DOORS_S``);
- stairs: ``steps`` steps (``STAIR_STEP_S`` each), each a vertical acceleration swing of
  ``STAIR_BUMP_MPS2`` (larger than a level step's), moving from one end to the other, then the turn
  to the tape at the top;
- escalator / ramp: standing (escalator) or walking at ``RAMP_MPS`` (ramp) from end to end.

The camera meanwhile sees a plain floor (no tape, no marker). The barometer (``pressure.csv``, 10 Hz)
follows the height: ``P0_HPA`` at level 0 by the barometric formula, with reading noise
(``BARO_NOISE_HPA``) and a slow drift. The IMU keeps the gravity direction of the last sample
before the connector (the phone is held the same way). Side files: ``truth.csv`` (as every
simulation), ``truth_levels.csv`` ``t_s,level`` (the level from that time on; ``~<connector>``
while on it).
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from runtime.errors import UsageError
from runtime.recording.pressure import PRESSURE_FILE, pressure_csv
from runtime.recording.writer import RecordingWriter
from runtime.sim.config import SimConfig
from runtime.sim.simulate import simulate
from runtime.values import FrameSample, ImuSample, PressureSample, TruthSample
from runtime.venue.levelroute import ConnectorLeg, FloorLeg, LevelRouter
from runtime.venue.levels import on_level
from runtime.venue.model import Venue

__all__ = ["LevelWalk", "simulate_levels"]

LIFT_WAIT_S = 6.0  # [s] at the door
TURN_S = 2.5  # [s] turning round inside the car, or to the tape at the top of the stairs
LIFT_ACCEL_MPS2 = 0.8
LIFT_SPEED_MPS = 1.0
DOORS_S = 2.0  # [s]
STAIR_STEP_S = 0.7  # [s] a step on stairs, counted, handrail in hand
STAIR_BUMP_MPS2 = 3.0  # [m/s^2] vertical swing of a stair step
ESCALATOR_MPS = 0.5
RAMP_MPS = 0.8
P0_HPA = 1000.0
BARO_RATE_HZ = 10.0
BARO_NOISE_HPA = 0.012
BARO_DRIFT_HPA_RTS = 0.0015  # [hPa/sqrt(s)] random-walk drift
G = 9.80665
LATER_STILL_S = 3.0  # [s] standing still at the start of a leg after a connector (10 s at the walk's start)


@dataclass(frozen=True, slots=True)
class LevelWalk:
    """What :func:`simulate_levels` wrote."""

    path: str
    duration_s: float
    connectors: tuple[str, ...]
    levels: tuple[tuple[float, str], ...]  # (t_s, level) changes
    n_frames: int
    barometer: bool


def _plain_frame(h: int, w: int, rng: np.random.Generator) -> np.ndarray:
    base = rng.normal(118.0, 9.0, (h, w, 1)).clip(0, 255)
    return np.repeat(base, 3, axis=2).astype(np.uint8)


def simulate_levels(venue: Venue, start: str, goal: str, out: str | os.PathLike, config: SimConfig, seed: int, *,
                    profile: str = "shortest", barometer: bool = True, hide_markers: tuple[str, ...] = (),
                    overwrite: bool = False) -> LevelWalk:
    """Simulate and write a walk from ``start`` to ``goal`` across levels (see the module doc).

    Raises:
        UsageError: no route under the profile, unknown places or markers, ``out`` exists.
    """
    out = Path(out)
    if out.exists() and not overwrite:
        raise UsageError(f"{out} already exists", hint="choose another --out, or add --force to replace it")
    unknown = [m for m in hide_markers if m not in {lm.id for lm in venue.landmarks}]
    if unknown:
        raise UsageError(f"no marker {unknown[0]!r} to hide in venue {venue.id!r}",
                         hint="markers: " + ", ".join(lm.id for lm in venue.landmarks))
    route = LevelRouter(venue).route(start, goal, profile)
    rng = np.random.default_rng(int(seed) + 7919)
    legs = list(route.legs)
    places = _leg_places(legs, start, goal)
    imu: list[ImuSample] = []
    frames: list[tuple[float, np.ndarray]] = []
    truth: list[TruthSample] = []
    heights: list[tuple[float, float]] = []  # (t_s, height above level 0)
    levels: list[tuple[float, str]] = []
    t0 = 0.0
    meta = None
    k = 0
    for i, leg in enumerate(legs):
        if isinstance(leg, FloorLeg):
            view = on_level(venue, leg.level)
            if hide_markers:
                view = dataclasses.replace(view, landmarks=tuple(m for m in view.landmarks if m.id not in hide_markers))
            a, b = places[k]
            k += 1
            cfg = config if i == 0 else config.with_(stand_still_s=min(config.stand_still_s, LATER_STILL_S))
            sim = simulate(view, [a, b], cfg, int(seed) + i)
            meta = meta or sim.meta
            h = venue.level(leg.level).height_m
            levels.append((t0, leg.level))
            for s in sim.stream():
                if isinstance(s, FrameSample):
                    frames.append((t0 + s.t_s, s.image))
                else:
                    imu.append(dataclasses.replace(s, t_s=t0 + s.t_s))
            for s in sim.truth:
                truth.append(dataclasses.replace(s, t_s=t0 + s.t_s))
            heights += [(t0, h), (t0 + sim.duration_s, h)]
            t0 += sim.duration_s + 1.0 / config.imu_rate_hz
        else:
            levels.append((t0, "~" + leg.connector.id))
            nxt = legs[i + 1]
            assert isinstance(nxt, FloorLeg)
            seg = _connector(venue, leg, nxt, imu[-50:], truth[-1], config, rng, t0)
            imu += seg["imu"]
            truth += seg["truth"]
            heights += seg["heights"]
            h, w = config.camera_model.height, config.camera_model.width
            frames += [(t, _plain_frame(h, w, rng)) for t in np.arange(t0, seg["end"], 1.0 / config.frame_rate_hz)]
            t0 = seg["end"] + 1.0 / config.imu_rate_hz
    assert meta is not None
    duration = imu[-1].t_s
    meta = dataclasses.replace(meta, venue_id=venue.id, route=(start, goal),
                               extra={**meta.extra, "levels": {"profile": profile, "connectors": [
                                   c.connector.id for c in route.connectors], "barometer": barometer,
                                   "hidden_markers": list(hide_markers)}})
    with RecordingWriter(out, meta, video=False) as writer:
        fi = 0
        for s in imu:
            while fi < len(frames) and frames[fi][0] < s.t_s:
                writer.add_frame(frames[fi][0], frames[fi][1])
                fi += 1
            writer.add_imu(s)
        for t, img in frames[fi:]:
            writer.add_frame(t, img)
        for s in truth:
            writer.add_truth(s)
        writer.write_text("truth_levels.csv", "t_s,level\n" + "".join(f"{t:.6f},{lv}\n" for t, lv in levels))
        if barometer:
            writer.write_text(PRESSURE_FILE, pressure_csv(_pressure(heights, duration, rng)))
    return LevelWalk(str(out), duration, tuple(c.connector.id for c in route.connectors), tuple(levels),
                     len(frames), barometer)


def _leg_places(legs: list, start: str, goal: str) -> list[tuple[str, str]]:
    """(from, to) place of each tape leg: the start, connector nodes, the goal."""
    out = []
    for i, leg in enumerate(legs):
        if not isinstance(leg, FloorLeg):
            continue
        a = start if i == 0 else legs[i - 1].leave
        b = goal if i == len(legs) - 1 else legs[i + 1].enter
        out.append((a, b))
    return out


def _pressure(heights: list[tuple[float, float]], duration: float, rng: np.random.Generator) -> list[PressureSample]:
    t = np.arange(0.0, duration, 1.0 / BARO_RATE_HZ)
    ht, hv = zip(*sorted(heights))
    h = np.interp(t, ht, hv)
    drift = np.cumsum(rng.normal(0.0, BARO_DRIFT_HPA_RTS * math.sqrt(1.0 / BARO_RATE_HZ), len(t)))
    p = P0_HPA * (1.0 - h / 44330.8) ** 5.25588 + drift + rng.normal(0.0, BARO_NOISE_HPA, len(t))
    return [PressureSample(float(a), float(b)) for a, b in zip(t, p)]


def _connector(venue: Venue, leg: ConnectorLeg, nxt: FloorLeg, before: list[ImuSample], last: TruthSample,
               cfg: SimConfig, rng: np.random.Generator, t0: float) -> dict:
    """IMU, truth and heights of taking the connector, from ``t0``."""
    acc = np.array([[s.ax, s.ay, s.az] for s in before]).mean(axis=0)
    up = acc / np.linalg.norm(acc)  # the phone's up direction, held as before
    a_node, b_node = venue.node(leg.enter), venue.node(leg.leave)
    h0, h1 = venue.level(leg.from_level).height_m, venue.level(leg.to_level).height_m
    rise = h1 - h0
    from runtime.venue.levels import on_level as _view
    from runtime.venue.graph import VenueGraph

    g1 = VenueGraph(_view(venue, nxt.level))
    out_heading = g1.route_point(nxt.route, 0.0).bearing_rad if nxt.route.length_m > 0 else last.heading_rad
    kind = leg.connector.kind
    dt = 1.0 / cfg.imu_rate_hz
    # phases: (duration, vertical accel fn, yaw rate, horizontal progress fn or None, height fn)
    pieces: list[tuple[float, object, float, object]] = []
    turn = math.atan2(math.sin(out_heading - last.heading_rad), math.cos(out_heading - last.heading_rad))
    if kind == "lift":
        v, a = LIFT_SPEED_MPS, LIFT_ACCEL_MPS2
        ta = v / a
        cruise = max(abs(rise) - v * ta, 0.0) / v
        sign = 1.0 if rise >= 0 else -1.0
        pieces = [(LIFT_WAIT_S, "still"), (TURN_S, "turn"), (ta, ("lift", sign * a)), (cruise, ("lift", 0.0)),
                  (ta, ("lift", -sign * a)), (DOORS_S, "still")]
    elif kind == "stairs":
        n = leg.connector.steps or max(int(round(abs(rise) / 0.17)), 1)
        pieces = [(n * STAIR_STEP_S, ("walk", STAIR_BUMP_MPS2, STAIR_STEP_S)), (TURN_S, "turn")]
    elif kind == "escalator":
        length = leg.connector.length_m or 2.0 * abs(rise)
        pieces = [(1.5, "still"), (length / ESCALATOR_MPS, ("ride",)), (TURN_S, "turn")]
    else:
        length = leg.connector.length_m or abs(rise) * 12.0
        pieces = [(length / RAMP_MPS, ("walk", 1.5, 1.0 / cfg.cadence_hz)), (TURN_S, "turn")]
    moving = sum(d for d, p in pieces if isinstance(p, tuple))
    imu, truth, heights = [], [], [(t0, h0)]
    t, done_move, yaw = t0, 0.0, last.heading_rad
    gyro_sigma = math.radians(cfg.gyro_noise_dps_rthz) * math.sqrt(cfg.imu_rate_hz) if hasattr(cfg, "gyro_noise_dps_rthz") else 0.003
    for dur, what in pieces:
        steps = max(int(round(dur / dt)), 1)
        for j in range(steps):
            vert, yaw_rate = 0.0, 0.0
            if what == "turn":
                yaw_rate = turn / dur
            elif isinstance(what, tuple):
                if what[0] == "lift":
                    vert = what[1]
                elif what[0] == "walk":
                    vert = what[1] * math.sin(2.0 * math.pi * (j * dt) / what[2])
                done_move += dt
            yaw += yaw_rate * dt
            frac = min(done_move / moving, 1.0) if moving > 0 else 1.0
            x = a_node.x_m + frac * (b_node.x_m - a_node.x_m)
            y = a_node.y_m + frac * (b_node.y_m - a_node.y_m)
            f = up * (G + vert) + rng.normal(0.0, 0.05, 3)
            w = up * yaw_rate + rng.normal(0.0, gyro_sigma, 3)
            imu.append(ImuSample(t, float(f[0]), float(f[1]), float(f[2]), float(w[0]), float(w[1]), float(w[2])))
            truth.append(TruthSample(t, x, y, math.atan2(math.sin(yaw), math.cos(yaw))))
            t += dt
        heights.append((t, h0 + rise * (min(done_move / moving, 1.0) if moving > 0 else 1.0)))
    heights.append((t, h1))
    return {"imu": imu, "truth": truth, "heights": heights, "end": t}
