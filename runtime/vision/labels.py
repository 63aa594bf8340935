"""``arianna vision --eval-labels LABELS``: the vision stage scored on hand-labelled real footage (issue 18).

A labels file (``format: arianna-vision-labels/1``; tests/data/real-tape-labels/ has the
project's) lists *sets* of frames: photos, video frame ranges or synthetic negatives
(:mod:`runtime.vision.negatives`), each with the camera held as the footage was taken, the tape's
colours and width, optionally a calibration frame whose labelled tape gives the colour model
(:func:`colors.fit_color_model`), and per item: tape in view or not, its centreline(s), junction or
not and the branches. Each photo and each video runs through its own :class:`VisionPipeline`
(every stage on every frame, no venue, markers off).

Scores: tape precision (frames reported with tape that have it) and recall (frames with tape
reported), the tape's heading in the image (the reported floor line projected back into the
image, against the labelled line, as undirected lines folded to (-90, 90] deg from "up"), the
heading *sign* (the direction along the tape, below), junction precision and recall, and per
labelled branch whether a reported branch lies within ``BRANCH_TOLERANCE_DEG``.

Heading sign: on every frame reported with tape, the direction along the tape the stage reports
(``angle_rad``, which way the tape runs, not only its line) against the direction the labels give
(``direction:`` on the item or its set, one of :data:`DIRECTIONS`):

- ``lines``: each labelled line's point order, from (x1, y1) to (x2, y2), is the direction (for
  bi-colour tape the one with the left colour on the left); the reported direction, projected into
  the image, is right when it is within 90 deg of the nearest labelled line's;
- ``forward``: the tape runs away from the camera on the floor (footage taken travelling along the
  tape, camera ahead): right when the reported direction points ahead (device +y);
- ``none``: nothing in the frame tells the direction (single-colour tape in a still photo): any
  direction the stage claims as resolved is wrong.

A frame whose observation says the order is unresolved (single-colour tape: the direction is the
tracker's, from the IMU heading and the graph) is counted as *unresolved*, neither right nor wrong.

Line on a tape: a video item's ``frame_lines`` (frame index -> the centrelines of the tapes in
that frame, each a chord of its near part) are compared on the floor, through the set's camera:
the reported line is *on a tape* when, against the nearest labelled one, its direction is within
``ON_TAPE_DEG`` and the labelled chord's middle lies within ``ON_TAPE_W`` tape widths of it. Tape
precision counts frames; this says whether the line reported on them is a tape's.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import yaml

from runtime.camera import CameraModel, camera_from_fov
from runtime.errors import UsageError
from runtime.values import FrameSample, JunctionObservation, TapeObservation
from runtime.vision.colors import ColorModel, color_model, fit_color_model
from runtime.vision.geometry import angle_of, device_offset, direction, right_normal

__all__ = ["BRANCH_TOLERANCE_DEG", "LABEL_TARGETS", "FrameScore", "LabelScores", "evaluate_labels", "label_misses"]

FORMAT = "arianna-vision-labels/1"
BRANCH_TOLERANCE_DEG = 10.0  # [deg] a labelled branch is found when a reported one is this close
LABEL_TARGETS = {"tape_precision_min": 0.98, "tape_recall_min": 0.90, "sign_wrong_max": 0, "junction_false_max": 0,
                 "branches_within_deg": BRANCH_TOLERANCE_DEG, "false_tape_on_negatives_max": 0,
                 "line_on_tape_min": 0.98}  # issue 18 (the last: its tape precision, of the line reported, not the frame)
DIRECTIONS = ("lines", "forward", "none")  # how a labels item gives the direction along its tape (module doc)
SIGNS = ("right", "wrong", "unresolved")  # a detected frame's heading sign
ON_TAPE_DEG = 10.0  # [deg] a reported line this close in direction to a labelled tape's ...
ON_TAPE_W = 2.0  # [tape widths] ... and this close to its chord's middle, on the floor, lies on that tape


@dataclass(frozen=True, slots=True)
class FrameScore:
    """One labelled frame: what it is and what the stage said."""

    set: str
    name: str
    tape: bool
    seen: bool
    junction: bool
    junction_seen: bool
    heading_err_deg: float = math.nan
    sign: str = ""  # one of SIGNS on a frame reported with tape whose labels give a direction, else ""
    branches: int = 0
    branches_found: int = 0
    note: str = ""
    on_tape: bool | None = None  # the reported line lies on a labelled tape (frames with frame_lines, tape seen)
    floor_err_deg: float = math.nan  # its direction on the floor against the nearest labelled tape's


@dataclass
class LabelScores:
    """All frames' scores and the totals."""

    frames: list[FrameScore] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)  # what each held-out calibration fitted, for the report

    def _count(self, pred) -> int:
        return sum(1 for f in self.frames if pred(f))

    def totals(self) -> dict:
        tp = self._count(lambda f: f.tape and f.seen)
        fp = self._count(lambda f: not f.tape and f.seen)
        pos = self._count(lambda f: f.tape)
        jtp = self._count(lambda f: f.junction and f.junction_seen)
        jfp = self._count(lambda f: not f.junction and f.junction_seen)
        jpos = self._count(lambda f: f.junction)
        errs = [f.heading_err_deg for f in self.frames if math.isfinite(f.heading_err_deg)]
        floor = [f.floor_err_deg for f in self.frames if math.isfinite(f.floor_err_deg)]
        return {"frames": len(self.frames), "tape_frames": pos, "tape_precision": tp / (tp + fp) if tp + fp else math.nan,
                "tape_recall": tp / pos if pos else math.nan, "false_tape": fp,
                "heading_err_median_deg": float(np.median(errs)) if errs else math.nan,
                "heading_err_max_deg": max(errs) if errs else math.nan, "heading_scored": len(errs),
                **{f"sign_{k}": self._count(lambda f, k=k: f.sign == k) for k in SIGNS},
                "junction_precision": jtp / (jtp + jfp) if jtp + jfp else math.nan,
                "junction_recall": jtp / jpos if jpos else math.nan, "junction_false": jfp,
                "branches": sum(f.branches for f in self.frames), "branches_found": sum(f.branches_found for f in self.frames),
                "line_scored": self._count(lambda f: f.on_tape is not None),
                "line_on_tape": self._count(lambda f: f.on_tape is True),
                "floor_err_median_deg": float(np.median(floor)) if floor else math.nan,
                "floor_err_max_deg": max(floor) if floor else math.nan}


def _image_angle(du: float, dv: float) -> float:
    """Angle [deg] of an image direction from "up", counter-clockwise positive."""
    return math.degrees(math.atan2(-du, -dv))


def _fold(a_deg: float) -> float:
    """An undirected line's angle in (-90, 90]."""
    a = math.remainder(a_deg, 180.0)
    return 90.0 if a == -90.0 else a


def _project(camera: CameraModel, pts: np.ndarray) -> np.ndarray | None:
    h = camera.floor_to_pixel() @ np.vstack([pts.T, np.ones(len(pts))])
    if np.any(h[2] <= 1e-9):
        return None
    return (h[:2] / h[2]).T


def tape_image_angle(obs: TapeObservation, camera: CameraModel) -> float:
    """The reported tape line in the image: its angle [deg, folded] (NaN when it does not project)."""
    a = obs.angle_rad
    p0 = device_offset(obs.offset_m, a) * right_normal(a)
    uv = _project(camera, np.array([p0, p0 + 0.05 * direction(a)]))
    return math.nan if uv is None else _fold(_image_angle(*(uv[1] - uv[0])))


def branch_image_angles(j: JunctionObservation, camera: CameraModel) -> list[float]:
    """Each reported branch's direction in the image [deg, not folded], from the crossing outwards."""
    c = np.array([j.right_m, j.fwd_m])
    out = []
    for a in j.angles_rad:
        uv = _project(camera, np.array([c, c + 0.03 * direction(a)]))
        if uv is not None:
            out.append(_image_angle(*(uv[1] - uv[0])))
    return out


def _line_angle(seg) -> float:
    x1, y1, x2, y2 = (float(v) for v in seg)
    return _image_angle(x2 - x1, y2 - y1)


def _camera(spec: dict, width: int, height: int) -> CameraModel:
    return camera_from_fov(width, height, float(spec.get("diagonal_fov_deg", 77.3)),
                           float(spec.get("height_m", 1.1)), float(spec.get("pitch_deg", 20.0)))


def _calibrated(root: Path, spec: dict | None, name: str, where: str) -> ColorModel:
    """The colour model measured from a calibration frame's labelled tape, or the named default."""
    if not spec:
        return color_model(name)
    img = _read_image(root / str(spec["file"]), where)
    x1, y1, x2, y2 = (float(v) for v in spec["line"])
    v, u = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    length = math.hypot(x2 - x1, y2 - y1)
    n = np.array([y2 - y1, -(x2 - x1)]) / length
    along = ((u - x1) * (x2 - x1) + (v - y1) * (y2 - y1)) / length**2
    strip = (np.abs((u - x1) * n[0] + (v - y1) * n[1]) <= float(spec.get("half_width_px", 5))) & (along >= 0) & (along <= 1)
    model = fit_color_model(name, cv2.cvtColor(img, cv2.COLOR_BGR2HSV)[strip])
    if model is None:
        raise UsageError(f"the calibration frame's tape gives no colour model for {name!r}", where=where)
    return model


def _read_image(path: Path, where: str) -> np.ndarray:
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise UsageError(f"cannot read {path}", where=where, hint="the labels' root is relative to the labels file")
    return img


def _frames(root: Path, item: dict, where: str) -> Iterator[tuple[str, np.ndarray]]:
    """(name, image) of an item's frames: a photo, a video's frame range, or a synthetic negative."""
    if "synthetic" in item:
        from runtime.vision.negatives import negative

        img = negative(str(item["synthetic"]))
        if img is not None:
            yield str(item["synthetic"]), img
        return
    path = root / str(item["file"])
    if "frames" not in item:
        yield path.name, _read_image(path, where)
        return
    first, last = (int(v) for v in item["frames"])
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise UsageError(f"cannot open the video {path}", where=where)
    try:
        k = 0
        while k <= last:
            ok, img = cap.read()
            if not ok:
                break
            if k >= first:
                yield f"{path.name}#{k}", img
            k += 1
    finally:
        cap.release()


def _pipelines(tape: dict, camera: CameraModel, models_for) -> Iterator[tuple[str, object]]:
    from runtime.vision.pipeline import VisionPipeline
    from runtime.vision.rates import EVERY_FRAME

    sets = tape.get("color_sets") or [tape["colors"]]
    for colors in sets:
        left, right = (colors[0], colors[0]) if len(colors) == 1 else (colors[0], colors[1])
        yield "/".join(colors), VisionPipeline(camera, None, "mixed", False, colors=(left, right), rates=EVERY_FRAME,
                                               band_width_m=float(tape["band_width_m"]), color_models=models_for(left, right))


def tape_image_direction(obs: TapeObservation, camera: CameraModel) -> float:
    """The reported tape's direction along it in the image [deg from "up", not folded]; NaN off the image."""
    a = obs.angle_rad
    p0 = device_offset(obs.offset_m, a) * right_normal(a)
    uv = _project(camera, np.array([p0, p0 + 0.05 * direction(a)]))
    return math.nan if uv is None else _image_angle(*(uv[1] - uv[0]))


def _direction(s: dict, item: dict, where: str) -> str | None:
    """The item's ``direction:`` (or its set's); required on an item with tape in view."""
    d = item.get("direction", s.get("direction"))
    if d is None and item.get("tape"):
        raise UsageError(f"{item.get('file') or item.get('synthetic')}: an item with tape in view needs a direction",
                         where=where, hint=f"add direction: one of {', '.join(DIRECTIONS)} to the item or its set")
    if d is not None and d not in DIRECTIONS:
        raise UsageError(f"direction {d!r} is not one of {', '.join(DIRECTIONS)}", where=where)
    if d == "lines" and not item.get("lines"):
        raise UsageError(f"{item.get('file')}: direction: lines needs the item's lines", where=where)
    return d


def _sign(t: TapeObservation, item: dict, camera: CameraModel, how: str | None) -> str:
    """Heading sign of a frame reported with tape (module doc); "" when the labels give no direction."""
    if not t.visible or how is None:
        return ""
    if not t.order_resolved:
        return "unresolved"
    if how == "none":
        return "wrong"  # a direction claimed that nothing in the frame shows
    if how == "forward":
        return "right" if math.cos(t.angle_rad) > 0.0 else "wrong"
    got = tape_image_direction(t, camera)
    if not math.isfinite(got):
        return "wrong"
    wanted = [_line_angle(seg) for seg in item["lines"]]  # the nearest labelled line (by its undirected angle)
    want = min(wanted, key=lambda w: abs(_fold(got - w)))
    return "right" if abs(math.remainder(got - want, 360.0)) < 90.0 else "wrong"


def _to_floor(camera: CameraModel, u: float, v: float) -> np.ndarray | None:
    """The floor point (right, fwd) [m] a pixel sees; None above the horizon."""
    uu, vv = camera.undistort_pixels(np.array([u]), np.array([v]))
    h = camera.pixel_to_floor() @ np.array([float(uu[0]), float(vv[0]), 1.0])
    centre = camera.pixel_to_floor() @ np.array([(camera.width - 1) / 2.0, (camera.height - 1) / 2.0, 1.0])
    if abs(h[2]) < 1e-12 or np.sign(h[2]) != np.sign(centre[2]):
        return None
    return h[:2] / h[2]


def _line_on_tape(t: TapeObservation, segs: list, camera: CameraModel, tape_width_m: float) -> tuple[bool, float]:
    """(on a tape, direction error [deg]) of a reported line against labelled tape chords (module doc)."""
    foot = device_offset(t.offset_m, t.angle_rad) * right_normal(t.angle_rad)
    n = right_normal(t.angle_rad)
    best = (False, math.inf)
    for seg in segs:
        a, b = _to_floor(camera, seg[0], seg[1]), _to_floor(camera, seg[2], seg[3])
        if a is None or b is None:
            continue
        err = abs(math.degrees(math.remainder(angle_of(*(b - a)) - t.angle_rad, math.pi)))
        dist = abs(float((0.5 * (a + b) - foot) @ n))
        if err < best[1]:
            best = (err <= ON_TAPE_DEG and dist <= ON_TAPE_W * tape_width_m, err)
    return best


def _score_frame(r, item: dict, camera: CameraModel, set_name: str, name: str, how: str | None,
                 tape_width_m: float = math.nan) -> FrameScore:
    t, j = r.tape, r.junction
    err = math.nan
    lines = item.get("lines") or []
    if t.visible and lines:
        got = tape_image_angle(t, camera)
        want = _fold(_line_angle(lines[0]))
        err = abs(_fold(got - want))
    sign = _sign(t, item, camera, how)
    on_tape, floor_err = None, math.nan
    segs = (item.get("frame_lines") or {}).get(int(name.rsplit("#", 1)[1])) if "#" in name else None
    if t.visible and segs:
        on_tape, floor_err = _line_on_tape(t, segs, camera, tape_width_m)
    wanted = [_line_angle(b) for b in item.get("branches") or []]
    found = 0
    if j is not None and wanted:
        got = branch_image_angles(j, camera)
        found = sum(1 for w in wanted if any(abs(math.remainder(g - w, 360.0)) <= BRANCH_TOLERANCE_DEG for g in got))
    return FrameScore(set_name, name, bool(item.get("tape")), t.visible, bool(item.get("junction")), j is not None,
                      err, sign, len(wanted), found, on_tape=on_tape, floor_err_deg=floor_err)


def evaluate_labels(path: str | Path) -> LabelScores:
    """Run the vision stage on every labelled frame of a labels file and score it."""
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError, UnicodeDecodeError) as exc:
        raise UsageError(f"cannot read the labels file: {exc}", where=str(path)) from exc
    if not isinstance(raw, dict) or raw.get("format") != FORMAT or not isinstance(raw.get("sets"), list):
        raise UsageError(f"not a labels file (want format: {FORMAT} and a list of sets)", where=str(path))
    scores = LabelScores()
    for s in raw["sets"]:
        where = f"{path}: set {s.get('name', '?')}"
        root = (path.parent / str(s.get("root", "."))).resolve()
        cal = s.get("calibrate")
        if isinstance(cal, dict) and "folds" in cal:
            _score_folds(scores, s, root, where, int(cal["folds"]))
            continue
        cache: dict = {}

        def models_for(left: str, right: str, root=root, cal=cal, where=where, cache=cache):
            key = (left, right)
            if key not in cache:
                cache[key] = (_calibrated(root, cal, left, where), _calibrated(root, cal, right, where)) if cal else None
            return cache[key]

        for item in s.get("items") or []:
            _score_item(scores, s, item, root, where, models_for)
    return scores


def _score_folds(scores: LabelScores, s: dict, root: Path, where: str, folds: int) -> None:
    """Score a set as an installer would calibrate it: its frames (in file order) cut into ``folds``
    contiguous parts; each part is scored with the colour models :func:`calibrate_colors` fitted on
    the other parts' frames, never on its own (no labels are used by the fit)."""
    from runtime.vision.calibrate_colors import calibrate_colors

    tape = s["tape"]
    colors = tape.get("colors") or []
    if tape.get("color_sets") or not 1 <= len(colors) <= 2:
        raise UsageError("a set calibrated by folds names one tape (colors: [one] or [left, right])", where=where)
    left, right = (colors[0], colors[0]) if len(colors) == 1 else (colors[0], colors[1])
    width = float(tape["band_width_m"])
    items = s.get("items") or []
    hows = [_direction(s, item, where) for item in items]
    frames = [(i, name, img) for i, item in enumerate(items) for name, img in _frames(root, item, where)]
    if not frames:
        return
    if folds < 2 or folds > len(frames):
        raise UsageError(f"calibrate folds must be between 2 and the set's {len(frames)} frames, got {folds}",
                         where=where)
    sizes = {img.shape[:2] for _, _, img in frames}
    if len(sizes) != 1:
        raise UsageError("a set calibrated by folds needs frames of one size", where=where)
    h, w = frames[0][2].shape[:2]
    camera = _camera(s.get("camera") or {}, w, h)
    bounds = np.linspace(0, len(frames), folds + 1).round().astype(int)
    for f in range(folds):
        lo, hi = int(bounds[f]), int(bounds[f + 1])
        fitted = calibrate_colors([img for k, (_, _, img) in enumerate(frames) if not lo <= k < hi], camera,
                                  left, right, width)
        if fitted is None:
            models = None
            scores.notes.append(f"{s.get('name')}: frames {lo}-{hi - 1} scored with the default colours "
                                f"(the other frames gave no colour model)")
        else:
            models = (fitted.fits[left].model, fitted.fits[right].model)
            scores.notes.append(f"{s.get('name')}: frames {lo}-{hi - 1} scored with colours fitted on "
                                f"{fitted.frames} other frames: " + "; ".join(
                                    f"{n} {_boxes(fit.model)} (found in {fit.frames_found}, floor "
                                    f"{100 * fit.floor_share:.1f} %)" for n, fit in fitted.fits.items()))
        k = lo
        while k < hi:  # each item's frames of this fold through one pipeline (a video's in order)
            item_index = frames[k][0]
            run = []
            while k < hi and frames[k][0] == item_index:
                run.append(frames[k][1:])
                k += 1
            pipe = next(p for _, p in _pipelines({"colors": colors, "band_width_m": width}, camera,
                                                  lambda _l, _r: models))
            for j, (name, img) in enumerate(run):
                r = pipe.process(FrameSample(0.05 * j, j, img))
                scores.frames.append(_score_frame(r, items[item_index], camera, str(s.get("name")), name,
                                                  hows[item_index], width if left == right else 2.0 * width))


def _boxes(model: ColorModel) -> str:
    return " + ".join(f"H {iv.h_lo}-{iv.h_hi} S {iv.s_lo}-{iv.s_hi} V {iv.v_lo}-{iv.v_hi}" for iv in model.intervals)


def _score_item(scores: LabelScores, s: dict, item: dict, root: Path, where: str, models_for) -> None:
    """Every frame of one item through a fresh pipeline per colour set (a video's frames through one)."""
    how = _direction(s, item, where)
    frames = list(_frames(root, item, where))
    if not frames:
        return
    h, w = frames[0][1].shape[:2]
    camera = _camera(s.get("camera") or {}, w, h)
    for colors, pipe in _pipelines(s["tape"], camera, models_for):
        for k, (name, img) in enumerate(frames):
            r = pipe.process(FrameSample(0.05 * k, k, img))
            label = name if len(list(_pipelines_names(s["tape"]))) == 1 else f"{name} [{colors}]"
            tape_width = float(s["tape"]["band_width_m"]) * (1.0 if "/" not in colors else 2.0)  # the whole tape's
            scores.frames.append(_score_frame(r, item, camera, str(s.get("name")), label, how, tape_width))


def _pipelines_names(tape: dict) -> list[str]:
    return ["/".join(c) for c in (tape.get("color_sets") or [tape["colors"]])]


def label_misses(scores: LabelScores) -> list[str]:
    """The issue-18 targets missed, each as "what: got, want"."""
    t = scores.totals()
    out = []
    if not t["tape_precision"] >= LABEL_TARGETS["tape_precision_min"] and t["tape_precision"] == t["tape_precision"]:
        out.append(f"tape precision {t['tape_precision']:.3f} < {LABEL_TARGETS['tape_precision_min']}")
    if not t["tape_recall"] >= LABEL_TARGETS["tape_recall_min"]:
        out.append(f"tape recall {t['tape_recall']:.3f} < {LABEL_TARGETS['tape_recall_min']}")
    if t["sign_wrong"]:
        out.append(f"heading sign wrong on {t['sign_wrong']} of {t['sign_right'] + t['sign_wrong']} frames "
                   f"with the order resolved")
    if t["junction_false"]:
        out.append(f"{t['junction_false']} junctions on frames without one")
    if t["branches_found"] < t["branches"]:
        out.append(f"{t['branches'] - t['branches_found']} of {t['branches']} labelled branches not within "
                   f"{BRANCH_TOLERANCE_DEG:.0f} deg")
    if t["false_tape"]:
        out.append(f"tape reported on {t['false_tape']} frames without tape")
    if t["line_scored"] and t["line_on_tape"] < LABEL_TARGETS["line_on_tape_min"] * t["line_scored"]:
        out.append(f"the line reported lies on a labelled tape on {t['line_on_tape']} of {t['line_scored']} frames "
                   f"(precision of the line, not the frame: want {LABEL_TARGETS['line_on_tape_min']})")
    return out
