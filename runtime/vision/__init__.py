"""Vision: tape direction and lateral offset, optical-flow speed, ArUco and QR marker fixes.

Modules (each one idea): :mod:`colors` (HSV models per tape colour), :mod:`floorgrid` (per-pixel
floor coordinates and floor moments), :mod:`stages` (the paper's Table 1 stages, separately
callable), :mod:`tape_color`, :mod:`tape_geometric`, :mod:`junction`, :mod:`tape` (the
:class:`TapeDetector` with the colour, geometric and mixed schemes), :mod:`flow` (optical-flow
speed), :mod:`qr` and :mod:`markers` (marker fixes), :mod:`pipeline` (one call per frame),
:mod:`truth` and :mod:`evaluate` (scores against truth), :mod:`bench` (per-stage cost).
"""

from runtime.vision.bench import bench_stages
from runtime.vision.evaluate import VisionScores, evaluate_vision
from runtime.vision.pipeline import VisionPipeline, VisionResult
from runtime.vision.tape import TapeDetector, TapeResult, working_camera

__all__ = [
    "TapeDetector",
    "TapeResult",
    "VisionPipeline",
    "VisionResult",
    "VisionScores",
    "bench_stages",
    "evaluate_vision",
    "working_camera",
]
