"""The simulator's top level: a seeded walk through a venue as lazy sensor streams plus ground truth.

``simulate(venue, waypoints, config, seed)`` plans the walk (:mod:`runtime.sim.route`), rounds
and perturbs the line (:mod:`runtime.sim.path`), times the steps and rests
(:mod:`runtime.sim.walker`), poses the phone (:mod:`runtime.sim.phone`) and synthesises the IMU
(:mod:`runtime.sim.imu`); those are arrays on the 100 Hz grid (about 30 MB per hour of walking).
Camera frames are rendered only when :meth:`Simulation.stream` or :meth:`Simulation.frames`
reaches them (:mod:`runtime.sim.render`), so a long walk never sits in memory.

Random streams: one ``numpy.random.Generator`` seeded with ``seed`` drives the walk in a fixed
order (path, steps, phone, IMU, frame schedule); the floor and each frame's noise use
``default_rng([seed, ...])`` keyed by what they draw, so rendering frames lazily, in any order,
gives the same pixels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Iterator

import numpy as np

from runtime.recording.meta import RecordingMeta
from runtime.sim.canvas import TileCanvas
from runtime.sim.config import SimConfig
from runtime.sim.imu import ImuArrays, synthesize_imu
from runtime.sim.markers import marker_print
from runtime.sim.path import WalkPath, build_path
from runtime.sim.phone import PhoneTrack, phone_track
from runtime.sim.render import FramePose, FrameRenderer
from runtime.sim.route import WalkPlan, plan_walk, rests_for
from runtime.sim.walker import Timeline, walk_timeline
from runtime.values import FrameSample, ImuSample, TruthSample
from runtime.venue.graph import Route, VenueGraph
from runtime.venue.model import Venue

__all__ = ["TrueStep", "Simulation", "simulate"]


@dataclass(frozen=True, slots=True)
class TrueStep:
    """A true step: start time [s], duration [s], walked length [m], vertical acc range [m/s^2]."""

    t_s: float
    period_s: float
    length_m: float
    range_mps2: float


def _cut(tl: Timeline, t_end: float) -> Timeline:
    """The timeline up to ``t_end`` (steps that started before it are kept only if complete)."""
    n = int(math.floor(t_end / tl.dt_s + 1e-9)) + 1
    keep = tl.step_t_s + tl.step_period_s <= tl.t_s[n - 1] + 1e-9
    arrays = {k: getattr(tl, k)[:n] for k in ("t_s", "along_m", "phase", "speed_ratio", "vert_acc_mps2", "bob_m")}
    steps = {k: getattr(tl, k)[keep] for k in ("step_t_s", "step_period_s", "step_length_m", "step_range_mps2")}
    return replace(tl, **arrays, **steps)


class Simulation:
    """One simulated walk; build it with :func:`simulate`.

    Attributes:
        venue, config, seed, waypoints: what was asked for; graph: the venue's VenueGraph.
        route: the walked route (one lap / one direction); plan: passes and stops.
        path, timeline, track, imu: the walk's arrays (see their modules).
        frame_t_s, frame_dropped: every nominal frame time [s] and whether it was lost.
        meta: the recording's :class:`runtime.recording.RecordingMeta`.
    """

    def __init__(self, venue: Venue, waypoints: list[str], config: SimConfig, seed: int, plan: WalkPlan,
                 path: WalkPath, timeline: Timeline, track: PhoneTrack, imu: ImuArrays,
                 frame_t_s: np.ndarray, frame_dropped: np.ndarray, scenario: str = "",
                 graph: VenueGraph | None = None) -> None:
        self.venue, self.waypoints, self.config, self.seed = venue, list(waypoints), config, int(seed)
        self.plan, self.route = plan, plan.route
        self.path, self.timeline, self.track, self.imu = path, timeline, track, imu
        self.frame_t_s, self.frame_dropped = frame_t_s, frame_dropped
        self.scenario = scenario
        self.graph = graph or VenueGraph(venue)
        self.markers = [marker_print(lm) for lm in venue.landmarks]  # bad dictionaries fail here, not mid-write
        self.camera = config.camera_model

    # ------------------------------------------------------------------ summary values

    @property
    def duration_s(self) -> float:
        """Length of the recording [s]."""
        return self.timeline.duration_s

    @property
    def distance_m(self) -> float:
        """Distance the phone's floor point really walked (cross-track included, sway not) [m]."""
        return float(self.path.lookup(self.timeline.along_m[-1], self.path.walked_m))

    @property
    def meta(self) -> RecordingMeta:
        """What goes into ``meta.yaml``."""
        cfg = self.config
        extra = {
            "simulator": {
                "seed": self.seed, "scenario": self.scenario, "waypoints": list(self.waypoints),
                "laps": cfg.laps, "duration_s": round(self.duration_s, 3), "distance_m": round(self.distance_m, 3),
                "clean": cfg == cfg.clean(), "step_length_m": cfg.step_length_m, "cadence_hz": cfg.cadence_hz,
                "weinberg_beta_m": cfg.weinberg_beta_m, "weinberg_beta_true_m": round(self.timeline.beta_m, 6),
                "stand_still_s": cfg.stand_still_s,
                "frame_rate_hz": cfg.frame_rate_hz, "dropped_frames": int(self.frame_dropped.sum()),
                "gyro_bias_rads": [float(b) for b in self.imu.gyro_bias_rads],
            }
        }
        return RecordingMeta(device="simulator (Galaxy S6 model)", source="simulator", imu_rate_hz=cfg.imu_rate_hz,
                             camera=self.camera, venue_id=self.venue.id, route=tuple(self.route.nodes), extra=extra)

    @cached_property
    def truth(self) -> tuple[TruthSample, ...]:
        """Ground truth on the 100 Hz grid: floor point and heading (device +y), wrapped to (-pi, pi]."""
        tr = self.track
        heading = np.angle(np.exp(1j * tr.yaw_rad))
        return tuple(TruthSample(float(t), float(x), float(y), float(h)) for t, x, y, h in zip(tr.t_s, tr.x_m, tr.y_m, heading))

    @property
    def truth_steps(self) -> tuple[TrueStep, ...]:
        """Every true step in time order."""
        tl = self.timeline
        return tuple(TrueStep(float(a), float(b), float(c), float(d)) for a, b, c, d in zip(tl.step_t_s, tl.step_period_s, tl.step_length_m, tl.step_range_mps2))

    # ------------------------------------------------------------------ streams

    def pose_at(self, t_s: float) -> FramePose:
        """The phone's true pose at ``t_s`` (interpolated on the grid)."""
        p = self.track.at(t_s)
        tl = self.timeline
        phase = float(np.interp(t_s, tl.t_s, tl.phase))
        speed = float(np.interp(t_s, tl.t_s, tl.speed_ratio)) * self.config.speed_mps
        return FramePose(float(t_s), float(p["x_m"]), float(p["y_m"]), float(p["yaw_rad"]), float(p["pitch_rad"]),
                         float(p["roll_rad"]), float(p["height_m"]), phase, speed)

    @cached_property
    def renderer(self) -> FrameRenderer:
        """The frame renderer (its floor canvas is built tile by tile on demand)."""
        cfg = self.config
        res = float(np.clip(cfg.phone_height_m / (self.camera.fx * cfg.supersample), 0.002, 0.008))
        canvas = TileCanvas(self.venue, cfg, self.seed, res)
        return FrameRenderer(canvas, self.markers, self.camera, cfg, self.seed, self.duration_s)

    def frame_poses(self) -> list[FramePose]:
        """The true phone pose at every nominal frame time (dropped ones included)."""
        t = self.frame_t_s
        p = self.track.at(t)
        tl = self.timeline
        phase = np.interp(t, tl.t_s, tl.phase)
        speed = np.interp(t, tl.t_s, tl.speed_ratio) * self.config.speed_mps
        cols = [t, p["x_m"], p["y_m"], p["yaw_rad"], p["pitch_rad"], p["roll_rad"], p["height_m"], phase, speed]
        return [FramePose(*map(float, row)) for row in zip(*cols)]

    def frames(self, compress: bool = True) -> Iterator[FrameSample]:
        """The camera frames that were not dropped, rendered one at a time.

        ``compress=False`` skips the simulated JPEG compression (a video writer applies its own).
        """
        index = 0
        for k, pose in enumerate(self.frame_poses()):
            if self.frame_dropped[k]:
                continue
            yield FrameSample(pose.t_s, index, self.renderer.render(pose, k, compress))
            index += 1

    def imu_samples(self) -> Iterator[ImuSample]:
        """The IMU samples in time order."""
        a, g = self.imu.acc_mps2, self.imu.gyro_rads
        for i, t in enumerate(self.imu.t_s):
            yield ImuSample(float(t), float(a[i, 0]), float(a[i, 1]), float(a[i, 2]), float(g[i, 0]), float(g[i, 1]), float(g[i, 2]))

    def stream(self, compress: bool = True) -> Iterator[ImuSample | FrameSample]:
        """IMU samples and frames merged in time order (an IMU sample first on equal times)."""
        frames = self.frames(compress)
        nxt = next(frames, None)
        for s in self.imu_samples():
            while nxt is not None and nxt.t_s < s.t_s:
                yield nxt
                nxt = next(frames, None)
            yield s
        while nxt is not None:
            yield nxt
            nxt = next(frames, None)


def _frame_schedule(duration_s: float, cfg: SimConfig, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    period = 1.0 / cfg.frame_rate_hz
    t = np.arange(int(math.floor(duration_s / period)) + 1) * period
    if cfg.frame_jitter_s > 0:
        t = np.clip(t + rng.uniform(-cfg.frame_jitter_s, cfg.frame_jitter_s, len(t)), 0.0, duration_s)
    dropped = rng.random(len(t)) < cfg.drop_rate * 0.7
    for start in np.nonzero(rng.random(len(t)) < cfg.drop_rate * 0.3 / 4.0)[0]:  # short bursts
        dropped[start : start + int(rng.integers(2, 7))] = True
    return t, dropped


def simulate(venue: Venue, waypoints: list[str], config: SimConfig, seed: int, *, scenario: str = "",
             graph: VenueGraph | None = None) -> Simulation:
    """Simulate a walk through ``venue`` along ``waypoints`` (node ids, POI ids or names, landmark ids).

    Args:
        config: every knob (:class:`SimConfig`); seed: the walk's seed (same seed, same walk).
        scenario: a name recorded in the metadata; graph: a prebuilt graph of ``venue``.

    Raises:
        UsageError: unknown places, unreachable destination, bad settings.
    """
    graph = graph or VenueGraph(venue)
    plan = plan_walk(venue, graph, waypoints, config)
    rng = np.random.default_rng(int(seed))
    path = build_path(list(plan.passes), config, rng)
    starts = [0.0] + list(path.pass_ends_m[:-1])
    lengths = [b - a for a, b in zip(starts, path.pass_ends_m)]
    beta = config.weinberg_beta_m * (1.0 + config.weinberg_beta_sigma * rng.standard_normal())
    timeline = walk_timeline(path, rests_for(plan, path.pass_ends_m, lengths, config), config, rng, beta)
    if config.duration_s > 0 and timeline.duration_s > config.duration_s:
        timeline = _cut(timeline, config.duration_s)
    track = phone_track(timeline, path, config, rng)
    imu = synthesize_imu(track, timeline, config, rng)
    frame_t, dropped = _frame_schedule(timeline.duration_s, config, rng)
    return Simulation(venue, waypoints, config, seed, plan, path, timeline, track, imu, frame_t, dropped, scenario, graph)
