"""The paper's Table 1, measured: cost per call of every runtime stage at 192x144 and at 640x480.

Frames are the simulator's (the demo museum's walk from the entrance to the cafe rendered at the
asked size): for every landmark the walk passes, the frame taken nearest to it, and the rest of ``n_frames``
spread evenly over the walk, so marker decoding is timed on frames with and without a marker, as on a walk.

Every figure is CPU time (``time.process_time``) on one thread, per call; a *pass* runs the stage
once on every frame (or ``n_calls`` times for the filter and the matcher) and gives the mean per
call; ``passes`` passes give the **median** and the **best** pass (the best is the least disturbed
one on a shared machine). At the working size (192x144, where the runtime runs the tape detector
and the flow) the vision rows come from the vision stage's own
:func:`runtime.vision.bench.bench_stages`, one pass per call, under a CPU clock; at 640x480 the
Table-1 stages (:mod:`runtime.vision.stages`) are timed here, the same way, on full-size frames.
Markers are decoded at the frame's own size at both (the runtime decodes them at full resolution).

The mixed scheme's cost relative to the geometric scheme on every frame is
``mixed / geometric`` at the working size, with the mixed scheme's own geometric re-sampling
included (the paper's energy argument: colour every frame, geometry now and then). On these
frames it reads high: they are scattered over the walk, not one continuous second, so a fresh
detector starts with its geometric pass and meets every landmark's junction search, and the
schedule that waits while the colour fit is confident never settles. The bench's target is
judged on a continuous walk instead (:mod:`runtime.evaluation.bench_breakdown`).
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = [
    "SIZES",
    "Frames",
    "StageCost",
    "filter_rows",
    "marker_rows",
    "matcher_rows",
    "COLOR_PART_PREFIX",
    "COLOR_RUNTIME_ROW",
    "color_runtime_parts",
    "color_runtime_s",
    "mixed_ratio",
    "sample_frames",
    "stage_rows",
    "table1",
    "time_passes",
    "vision_rows",
]

SIZES = ((192, 144), (640, 480))  # [px] (width, height) of the two columns
FRAME_PERIOD_S = 0.05  # [s] camera at 20 Hz


@dataclass(frozen=True)
class StageCost:
    """CPU per call of one stage at one size [s]: median and best pass over ``passes`` passes."""

    stage: str
    size: str
    median_s: float
    best_s: float
    calls: int
    passes: int
    source: str = "bench_stages"

    def as_dict(self) -> dict:
        """JSON-ready, in microseconds."""
        return {"stage": self.stage, "size": self.size, "median_us": round(1e6 * self.median_s, 2),
                "best_us": round(1e6 * self.best_s, 2), "calls": self.calls, "passes": self.passes,
                "source": self.source}


@dataclass(frozen=True)
class Frames:
    """Rendered frames of one size with their camera and venue."""

    camera: object
    venue: object
    graph: object
    images: list[np.ndarray]
    truth: tuple
    markers_in_view: int


def time_passes(fn: Callable[[int], object], n: int, passes: int,
                clock: Callable[[], float] = time.process_time) -> list[float]:
    """Mean seconds per call of ``fn(k)`` for k in 0..n-1, one value per pass."""
    out = []
    for _ in range(max(passes, 1)):
        t0 = clock()
        for k in range(n):
            fn(k)
        out.append((clock() - t0) / max(n, 1))
    return out


def _cost(stage: str, size: str, per_call: list[float], calls: int, source: str = "bench_stages") -> StageCost:
    return StageCost(stage, size, float(statistics.median(per_call)), float(min(per_call)), calls, len(per_call), source)


def sample_frames(width: int, height: int, n_frames: int, seed: int = 7) -> Frames:
    """About ``n_frames`` simulator frames of the demo walk at ``width`` x ``height``, one per landmark passed.

    20 frames are one second of camera at 20 Hz: the mixed scheme then re-samples once per pass.
    """
    from runtime.sim import simulate
    from runtime.sim.scenarios import SCENARIOS
    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    venue = load_venue(find_venue("demo-museum"))
    graph = VenueGraph(venue)
    cfg = SCENARIOS["demo"].config.with_(width=int(width), height=int(height))
    sim = simulate(venue, ["entrance", "cafe"], cfg, seed, graph=graph, scenario="demo")
    poses = sim.frame_poses()
    xy = np.array([(p.x_m, p.y_m) for p in poses])
    near = set()
    for lm in venue.landmarks:
        d = np.hypot(xy[:, 0] - lm.x_m, xy[:, 1] - lm.y_m)
        if d.min() < 1.0:  # [m] the walk passes this marker
            near.add(int(np.argmin(d)))
    spread = max(n_frames - len(near), 1)
    picks = near | {int(k) for k in np.linspace(0, len(poses) - 1, spread).round()}
    images = [sim.renderer.render(poses[k], k) for k in sorted(picks)]
    return Frames(sim.camera, venue, graph, images, sim.truth, len(near))


# --------------------------------------------------------------------------- vision


#: Table 1's row of the colour scheme as the runtime runs it (the "colour scheme" row above it is the
#: paper's scheme on every row of the working image, without the band evidence)
COLOR_RUNTIME_ROW = "colour scheme as run (every 2nd row, tape evidence)"

_VISION_ROWS = (("gaussian_smoothing", "Gaussian smoothing"), ("canny", "Canny"), ("hough", "Hough"),
                ("hsv", "HSV conversion"), ("hsv_threshold", "HSV thresholding (2 colours)"),
                ("blob_moments", "blob moments"), ("color", "colour scheme"),
                ("color_runtime", COLOR_RUNTIME_ROW), ("geometric", "geometric scheme"),
                ("mixed", "mixed scheme (per frame)"), ("flow", "optical flow"))


def vision_rows(frames: Frames, passes: int) -> list[StageCost]:
    """Table-1 vision rows at the working size from :func:`runtime.vision.bench.bench_stages`."""
    import runtime.vision.bench as vision_bench

    style = frames.venue.tape
    runs = [vision_bench.bench_stages(frames.camera, frames.images, style.left_color, style.right_color,
                                      style.band_width_m, rounds=1, clock=time.process_time)  # one pass, CPU seconds
            for _ in range(max(passes, 1))]
    size = "192x144"
    return [_cost(label, size, [r[key] for r in runs], len(frames.images), "vision.bench")
            for key, label in _VISION_ROWS if runs and key in runs[0]]


#: the parts of the colour scheme as run, each a row of its own under it (:func:`color_runtime_parts`)
COLOR_PART_PREFIX = "  of which: "


def color_runtime_parts(frames: Frames, passes: int) -> list[StageCost]:
    """Where the colour scheme as run spends its time on the Table-1 frames at the working size: its
    colour fit, the band evidence (issue 18's no false tape), the junction search, the main blobs and
    the detector's own code around them, per frame (the timers of ``bench_breakdown``, on the
    module functions :mod:`runtime.vision.tape` calls; the whole row above is timed without them)."""
    import cv2

    from runtime.evaluation.bench_breakdown import JUNCTION_STAGE, TAPE_PARTS, TAPE_STAGE, StageClock, instrument_tape
    from runtime.vision.tape import TapeDetector, prepare_frame, working_camera

    cam = working_camera(frames.camera)
    imgs = [f for f in (prepare_frame(x, cam.width, cam.height) for x in frames.images) if f is not None]
    if not imgs:
        return []
    style = frames.venue.tape
    stages = (*dict.fromkeys(TAPE_PARTS.values()), JUNCTION_STAGE, TAPE_STAGE)
    per_frame: dict[str, list[float]] = {stage: [] for stage in stages}
    old_threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        for _ in range(max(passes, 1)):
            det = TapeDetector(cam, style.left_color, style.right_color, style.band_width_m, "color")
            clock = StageClock()
            undo = instrument_tape(clock)
            try:
                detect = clock.wrap(TAPE_STAGE, det.detect)
                for k, img in enumerate(imgs):
                    detect(k * FRAME_PERIOD_S, img, prepared=True)
            finally:
                undo()
            for stage in stages:
                per_frame[stage].append(clock.cpu_s.get(stage, 0.0) / len(imgs))
    finally:
        cv2.setNumThreads(old_threads)
    names = {TAPE_STAGE: "the detector's own code around these", JUNCTION_STAGE: "junction search (with its outline)"}
    return [_cost(COLOR_PART_PREFIX + names.get(stage, stage.removeprefix("vision: tape, ")), "192x144", costs,
                  len(imgs), "bench_breakdown timers")
            for stage, costs in per_frame.items() if max(costs) > 0]


def stage_rows(frames: Frames, passes: int) -> list[StageCost]:
    """The Table-1 stages on the frames at their own size (for sizes the vision bench does not run)."""
    from runtime.vision.colors import color_model
    from runtime.vision.floorgrid import FloorGrid
    from runtime.vision.stages import (
        blob_moments,
        canny_edges,
        gaussian_smoothing,
        hough_global_max,
        hsv_threshold,
        to_gray,
        to_hsv,
    )
    from runtime.vision.tape import WORKING_SIZE, prepare_frame

    imgs, n = frames.images, len(frames.images)
    cam = frames.camera
    size = f"{cam.width}x{cam.height}"
    grid = FloorGrid(cam)
    left, right = color_model(frames.venue.tape.left_color), color_model(frames.venue.tape.right_color)
    hsv = [to_hsv(i) for i in imgs]
    masks = [hsv_threshold(h, left) for h in hsv]
    gray = [to_gray(i) for i in imgs]
    smooth = [gaussian_smoothing(g) for g in gray]
    edges = [canny_edges(s) for s in smooth]
    timed = [
        ("Gaussian smoothing", lambda k: gaussian_smoothing(gray[k])),
        ("Canny", lambda k: canny_edges(smooth[k])),
        ("Hough", lambda k: hough_global_max(edges[k])),
        ("HSV conversion", lambda k: to_hsv(imgs[k])),
        ("HSV thresholding (2 colours)", lambda k: (hsv_threshold(hsv[k], left), hsv_threshold(hsv[k], right))),
        ("blob moments", lambda k: blob_moments(grid, masks[k])),
        ("resize to 192x144", lambda k: prepare_frame(imgs[k], *WORKING_SIZE)),
    ]
    return [_cost(label, size, time_passes(fn, n, passes), n, "bench_stages") for label, fn in timed]


def marker_rows(frames: Frames, passes: int) -> list[StageCost]:
    """ArUco (detection + pose of the venue's markers) and QR decoding, per frame, at the frame size."""
    import cv2

    from runtime.vision.markers import MarkerLocator
    from runtime.vision.qr import decode_qr

    imgs, n = frames.images, len(frames.images)
    cam = frames.camera
    size = f"{cam.width}x{cam.height}"
    aruco = MarkerLocator(cam, frames.venue, qr=False)
    gray = [cv2.cvtColor(i, cv2.COLOR_BGR2GRAY) for i in imgs]
    return [
        _cost("markers: ArUco (+ pose)", size, time_passes(lambda k: aruco.detect(k * FRAME_PERIOD_S, imgs[k]), n, passes), n),
        _cost("markers: QR", size, time_passes(lambda k: decode_qr(gray[k], thorough=False), n, passes), n),
    ]


# --------------------------------------------------------------------------- filter and matcher


def filter_rows(passes: int, n_calls: int = 200, seed: int = 7) -> list[StageCost]:
    """EKF predict (a step: motion model, Jacobian, noise, propagation) and updates (1-D and 3-D)."""
    from runtime.fusion import models as m
    from runtime.fusion.config import TrackerConfig
    from runtime.fusion.ekf import Ekf

    cfg = TrackerConfig()
    rng = np.random.default_rng(seed)
    ekf = Ekf([0.0, 0.0, 0.7, 0.3, 0.48], np.diag([0.01, 0.01, 0.01, 0.01, 0.001]))
    turns = rng.normal(0.0, 0.05, n_calls)
    u2 = 1.4 + rng.normal(0.0, 0.05, n_calls)

    def predict(k: int) -> None:
        x_next, F = m.step_motion(ekf.x, 0.0, float(u2[k]), float(turns[k]))
        Q = m.step_noise(x_next, float(turns[k]), cfg.sigma_step_m, cfg.sigma_step_heading_rad, cfg.q_xy_m2,
                         cfg.sigma_beta_step_m**2)
        ekf.predict(x_next, F, Q)

    def update_heading(_k: int) -> None:  # zero residual: always accepted (the full update runs)
        x = ekf.x
        ekf.update("heading", [float(m.h_heading(x)[0])], m.h_heading(x), m.H_heading(x), [[0.01]], angles=(0,))

    def update_marker(_k: int) -> None:
        x = ekf.x
        hx = m.h_pose(x, 0.0)
        ekf.update("marker", list(hx), hx, m.H_pose(x, 0.0), np.diag([0.01, 0.01, 0.001]), angles=(2,))

    def predict_and_reset(k: int) -> None:
        predict(k)
        if k % 50 == 49:  # keep P bounded over many passes
            ekf.set_state(ekf.x, np.diag([0.01, 0.01, 0.01, 0.01, 0.001]))

    return [
        _cost("EKF predict (step)", "-", time_passes(predict_and_reset, n_calls, passes), n_calls),
        _cost("EKF update (heading, 1-D)", "-", time_passes(update_heading, n_calls, passes), n_calls),
        _cost("EKF update (marker, 3-D)", "-", time_passes(update_marker, n_calls, passes), n_calls),
    ]


def matcher_rows(frames: Frames, passes: int, n_calls: int = 400) -> list[StageCost]:
    """``MapMatcher.update`` per pose, on the walk's true track at 20 Hz (fresh matcher per pass)."""
    from runtime.mapmatch import MapMatcher
    from runtime.values import Pose

    cov = tuple(float(v) for v in np.diag([0.04, 0.04, 0.01, 0.003, 0.001]).ravel())
    truth = frames.truth[:: max(round(FRAME_PERIOD_S * 100), 1)]  # 100 Hz truth -> 20 Hz poses
    poses = [Pose(s.t_s, s.x_m, s.y_m, 0.7, s.heading_rad, 0.48, cov) for s in truth[:n_calls]]
    per_call = []
    for _ in range(max(passes, 1)):
        matcher = MapMatcher(frames.graph)
        per_call += time_passes(lambda k, mm=matcher: mm.update(poses[k], True), len(poses), 1)
    return [_cost("map matching (MapMatcher.update)", "-", per_call, len(poses))]


# --------------------------------------------------------------------------- the table


def table1(passes: int = 5, n_frames: int = 20, progress: Callable[[str], None] | None = None) -> list[StageCost]:
    """Every row of the table at both sizes (run it in a one-thread process, see ``bench_machine``)."""
    rows: list[StageCost] = []
    for width, height in SIZES:
        frames = sample_frames(width, height, n_frames)
        if (width, height) == SIZES[0]:
            vision = vision_rows(frames, passes)
            at = next((k + 1 for k, r in enumerate(vision) if r.stage == COLOR_RUNTIME_ROW), len(vision))
            rows += vision[:at] + color_runtime_parts(frames, passes) + vision[at:]
            rows += filter_rows(passes)
            rows += matcher_rows(frames, passes)
        else:
            rows += stage_rows(frames, passes)
        rows += marker_rows(frames, passes)
        if progress is not None:
            progress(f"table 1 at {width}x{height} done ({len(frames.images)} frames, "
                     f"{frames.markers_in_view} with a marker nearby)")
    return rows


def color_runtime_s(rows: list[StageCost]) -> float:
    """Median per-frame cost of the colour scheme as the runtime runs it, at the working size [s] (NaN if missing)."""
    row = next((r for r in rows if r.size == "192x144" and r.stage == COLOR_RUNTIME_ROW), None)
    return row.median_s if row is not None else math.nan


def mixed_ratio(rows: list[StageCost]) -> float:
    """Median cost of the mixed scheme over that of the geometric scheme on every frame (NaN if missing)."""
    by = {r.stage: r for r in rows if r.size == "192x144"}
    mixed, geo = by.get("mixed scheme (per frame)"), by.get("geometric scheme")
    if mixed is None or geo is None or not geo.median_s > 0:
        return math.nan
    return mixed.median_s / geo.median_s
