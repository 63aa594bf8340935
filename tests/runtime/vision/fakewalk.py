"""A small simulated walk north along one straight tape, rendered by the exact test renderer.

``FakeSimulation`` has what :func:`runtime.vision.evaluate.evaluate_vision` reads from a
:class:`runtime.sim.Simulation` (``pose_at``, ``frames``, ``meta.camera``, ``venue``, ``seed``),
so the vision tests do not depend on the simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from runtime.camera import CameraModel
from runtime.sim.render import FramePose
from runtime.values import FrameSample
from runtime.venue.model import Edge, Landmark, Node, Venue

from .synth import FloorMarker, Scene, TapeRay, render

CAM = CameraModel()
VENUE = Venue(
    id="corridor",
    name="corridor",
    nodes=(Node("a", 0.0, 0.0, "end"), Node("b", 0.0, 12.0, "end")),
    edges=(Edge("ab", "a", "b"),),
    landmarks=(Landmark("m", "aruco", 0.3, 2.4, 90.0, 0.15, "DICT_4X4_50", 4),),
)


@dataclass(frozen=True)
class _Meta:
    camera: CameraModel


class FakeSimulation:
    """Duck-typed runtime.sim.Simulation: a walk north along x = 0 with a weave and a tremor."""

    def __init__(self, n_frames: int = 40, seed: int = 5) -> None:
        self.venue, self.seed, self.scenario = VENUE, seed, "fake"
        self.meta = _Meta(CAM)
        self.n = n_frames
        rng = np.random.default_rng(seed)
        self.pitch_noise = rng.normal(0.0, math.radians(0.2), n_frames)
        bitmap = cv2.aruco.generateImageMarker(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), 4, 120)
        lm = VENUE.landmarks[0]
        self.scene = Scene(
            [TapeRay(0.0, 0.0, math.pi / 2, length_m=12.0, both_ways=False)],
            [FloorMarker(bitmap, lm.x_m, lm.y_m, math.radians(lm.orientation_deg), lm.size_m)],
        )

    def pose_at(self, t_s: float) -> FramePose:
        k = min(round(t_s * 20), self.n - 1)
        return FramePose(t_s, 0.06 * math.sin(t_s), 1.0 + 1.1 * t_s, math.pi / 2 + 0.15 * math.sin(1.3 * t_s),
                     math.radians(20.0) + self.pitch_noise[k], 0.0, 1.1)

    def frames(self):
        for k in range(self.n):
            t = k / 20.0
            p = self.pose_at(t)
            img = render(CAM, self.scene, p.x_m, p.y_m, p.yaw_rad, ss=2, pitch_rad=p.pitch_rad)
            yield FrameSample(t, k, img)


