"""Per-stage cost of the vision stage on one thread (what ``arianna bench`` reports).

Each stage of the paper's Table 1 and each whole scheme is timed on the same working-size frames
with ``cv2.setNumThreads(1)``; the reported figure is the best of ``rounds`` passes over the
frames, divided by the number of frames (the machine is shared: the best pass is the one least
disturbed by others).
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Sequence

import cv2
import numpy as np

from runtime.camera import CameraModel
from runtime.vision.colors import color_model
from runtime.vision.floorgrid import FloorGrid
from runtime.vision.flow import FlowEstimator
from runtime.vision.stages import (
    blob_moments,
    canny_edges,
    gaussian_smoothing,
    hough_global_max,
    hsv_threshold,
    to_gray,
    to_hsv,
)
from runtime.vision.tape import TapeDetector, prepare_frame, working_camera
from runtime.vision.tape_color import detect_color_tape
from runtime.vision.tape_geometric import detect_geometric_tape

__all__ = ["bench_stages"]


def _best(fn: Callable[[int], object], n: int, rounds: int, clock: Callable[[], float]) -> float:
    best = float("inf")
    for _ in range(rounds):
        t0 = clock()
        for k in range(n):
            fn(k)
        best = min(best, clock() - t0)
    return best / n


def bench_stages(
    camera: CameraModel,
    frames: Sequence[np.ndarray],
    left_color: str = "blue",
    right_color: str = "yellow",
    band_width_m: float = 0.05,
    rounds: int = 3,
    clock: Callable[[], float] = time.perf_counter,
) -> dict[str, float]:
    """Seconds per call of every vision stage on one thread, on the given frames (any size).

    ``clock``: wall time by default; ``arianna bench`` passes ``time.process_time`` (CPU seconds).

    Keys: ``hsv``, ``hsv_threshold``, ``blob_moments``, ``color`` (the whole colour scheme from BGR, on
    every row), ``color_runtime`` (the tape detector in the colour scheme, as the runtime runs it: every
    2nd row, the band evidence of :mod:`runtime.vision.tape_check`, the junction search when asked for),
    ``gaussian_smoothing``, ``canny``, ``hough``, ``geometric`` (the whole geometric scheme),
    ``mixed`` (the detector in the mixed scheme, per frame), ``flow`` (per frame pair).
    """
    cam = working_camera(camera)
    imgs = [f for f in (prepare_frame(x, cam.width, cam.height) for x in frames) if f is not None]
    if not imgs:
        return {}
    n = len(imgs)
    grid = FloorGrid(cam)
    left, right = color_model(left_color), color_model(right_color)
    hsv = [to_hsv(i) for i in imgs]
    masks = [hsv_threshold(h, left) for h in hsv]
    gray = [to_gray(i) for i in imgs]
    smooth = [gaussian_smoothing(g) for g in gray]
    edges = [canny_edges(s) for s in smooth]
    old_threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        out = {
            "hsv": _best(lambda k: to_hsv(imgs[k]), n, rounds, clock),
            "hsv_threshold": _best(lambda k: (hsv_threshold(hsv[k], left), hsv_threshold(hsv[k], right)), n, rounds, clock),
            "blob_moments": _best(lambda k: blob_moments(grid, masks[k]), n, rounds, clock),
            "color": _best(
                lambda k: detect_color_tape(0.0, to_hsv(imgs[k]), grid, left, right, band_width_m), n, rounds, clock
            ),
            "gaussian_smoothing": _best(lambda k: gaussian_smoothing(gray[k]), n, rounds, clock),
            "canny": _best(lambda k: canny_edges(smooth[k]), n, rounds, clock),
            "hough": _best(lambda k: hough_global_max(edges[k]), n, rounds, clock),
            "geometric": _best(
                lambda k: detect_geometric_tape(
                    0.0, imgs[k], to_hsv(imgs[k]), grid, left_color, right_color, band_width_m
                ),
                n,
                rounds,
                clock,
            ),
        }
        det = TapeDetector(cam, left_color, right_color, band_width_m, "mixed")
        out["mixed"] = _best(lambda k: det.detect(k * 0.05, imgs[k], prepared=True), n, rounds, clock)
        color_det = TapeDetector(cam, left_color, right_color, band_width_m, "color")
        out["color_runtime"] = _best(lambda k: color_det.detect(k * 0.05, imgs[k], prepared=True), n, rounds, clock)
        flow = FlowEstimator(cam)
        frame_no = itertools.count(1)
        flow.update(0.0, imgs[-1], prepared=True)
        out["flow"] = _best(lambda k: flow.update(0.05 * next(frame_no), imgs[k], prepared=True), n, rounds, clock)
    finally:
        cv2.setNumThreads(old_threads)
    return out
