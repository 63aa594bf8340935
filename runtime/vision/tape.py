"""The tape detector: colour, geometric or mixed scheme on the working-size image.

Mixed scheme (the paper's): the colour scheme runs on every frame; every ``resample_period_s``
(and at most every ``RETRY_PERIOD_S`` while the colour scheme sees nothing) the geometric scheme
delimits the tape and the HSV boxes of both colours are re-sampled from the pixels inside the
bands (:func:`colors.fit_color_model`, bimodal when a shadow covers part of a band). While the
colour fit with the current boxes is *confident* -- both bands seen, each as wide as one straight
band, confidence (seen length x width plausibility) at least ``MIN_CONFIDENT`` -- the boxes
demonstrably work and the pass waits ``CONFIDENT_PERIOD_FACTOR`` periods (10 s); any frame whose
fit is not confident (a shadow or a light change the boxes miss, floor passing as tape, a corner,
lost tape, or a fit made with the default boxes fallen back to) gets the pass at once when
``resample_period_s`` has gone by since the last one. A slow light drift therefore costs no
more than it did with a shorter wait: it shows first as an unconfident fit, which gets the pass.
On the bench's 200 s demo walk 55 geometric passes (with a 3 s wait 95, 6 s 63); most of the
rest are on frames whose yellow boxes catch the museum's wood floor beside the band, and on the
tape's corners. A pass looking around the colour blobs costs ~1.2 ms (replayed; ~1.6 line fits
each), one over the whole image ~4 ms (frames with one band seen, 4 of the 55; the region-first
pass found no tape on 2); a re-sampling ~0.3 ms. Also tried and left out: a pass that could not
make an unconfident fit confident making the next one wait as long (95 -> 47 passes, but on the
outdoor walk of seed 2 the low-confidence frames went 37 -> 164 of 1496, and 37 -> 195 with bent
fits only: a re-sampling refused in one view of a shadow or of the wood succeeds a second later
in the next). On the bundled venues' vision walks (mixed, nominal attitude, whole walks, seeds
1-3) 3 s -> 10 s left offset RMS within 0.01 cm, detection and false detections as they were
(crossings found on the demo walk of seed 1 34 -> 35; its low-confidence frames 68 -> 79 of
1242, seed 2 155 -> 155, seed 3 171 -> 170). A re-sampled model is accepted only if it is
plausible (:mod:`tape_resample`). When the colour scheme sees nothing but the
geometric one does, the geometric observation is returned for that frame. The colour pass runs
first on every frame; when it saw both bands, the periodic geometric pass looks only around its
blobs (``REGION_MARGIN_PX`` around them: on the 60 s demo walk a third of the Canny pixels are
elsewhere, wood grain and grout) and over the whole image only when that finds no resolved tape;
an accepted re-sampling then runs the colour pass again with the new boxes.

The colour scheme and the re-sampling work on a *sampled grid*, every ``COLOR_STEP``-th row of the
working image (192x72 of 192x144; :func:`floorgrid.sampled_camera`): the floor moments of a band
blob are area-weighted sums, and half the rows, each weighing the floor of two, estimate them at
half the HSV thresholding and moment cost; the boxes' percentiles and the plausibility shares are
statistics of the band pixels, which half of them estimate as well. Rows, not columns: walking
along the tape it runs up the image, and its lateral offset is a horizontal position, kept at
full resolution. On the bundled venues' vision walks (true attitude, the detector's own error)
the offset RMS stays within 0.05 mm and the heading deviation within 0.01 deg of the full
grid's; every 2nd pixel of every 2nd row (96x72) was ~35 us per frame cheaper but raised them
by 0.4-0.6 mm and 0.02-0.06 deg (farm nominal offset RMS 1.99 -> 2.01 cm, over the 2 cm target).
The geometric scheme and the junction search (whose Hough outline wants every pixel: on a
96x72 grid the roma lab walk's crossings came out 1-3 cm farther from the bend, and with the
4-neighbour outline only 254 of its 335 junctions were found) keep the full working image. The
junction search runs when both bands look wider than straight and still do without their specks
(on the demo museum's wood floor, grain of the yellow band's colour beside a straight tape
widened both blobs on half of the 51 frames that asked for a search on the 60 s demo walk; none
of those found a junction).

No false tape (issue 18): a colour fit is reported only when its blob is a band of tape
(:mod:`tape_check`: width in tolerance, a strip along it full of the tape's colours and clear
floor beside it on both sides, straight or in smoothly curving pieces), and a junction only when
every branch is such a band; anything else is "no tape" (a floor, a screen, noise of the tape's
colours). With the same colour left and right (single-colour tape) there is one band and no
colour order: the observation says so (``order_resolved`` False, the direction folded to point
ahead) and the direction along the tape is the tracker's to take from the IMU heading and the
graph; the mixed scheme's geometric pass (which looks for two bands) does not run.

Input frames of any size are area-downscaled to the camera model's working size first; invalid
frames (None, wrong dtype or shape, empty, all one value) give a "no tape" observation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import cv2
import numpy as np

from runtime.camera import CameraModel
from runtime.errors import UsageError
from runtime.values import JunctionObservation, TapeObservation
from runtime.vision.attitude import correct_for_attitude, correct_junction
from runtime.vision.colors import ColorModel, color_mask, color_model
from runtime.vision.floorgrid import FloorGrid, sampled_camera
from runtime.vision.geometry import direction, principal_axis, right_normal
from runtime.vision.junction import detect_junction, main_blobs
from runtime.vision.stages import to_hsv
from runtime.vision.tape_check import CHUNK_W, FLANK_FROM, WIDTH_TOLERANCE, bent_ok, branches_ok, curved_ok, tape_ok
from runtime.vision.tape_color import ColorTapeFit, detect_color_tape
from runtime.vision.tape_geometric import GeometricTapeFit, detect_geometric_tape
from runtime.vision.tape_resample import resample_models, resample_single

__all__ = ["SCHEMES", "WORKING_SIZE", "TapeDetector", "TapeResult", "prepare_frame", "working_camera"]

SCHEMES = ("color", "geometric", "mixed")
WORKING_SIZE = (192, 144)  # [px] width, height the tape detector and optical flow work at
RETRY_PERIOD_S = 0.25  # [s] geometric retry period while the colour scheme sees no tape
CONFIDENT_PERIOD_FACTOR = 10.0  # [1] the geometric pass waits this x resample_period_s while the colour fit is confident
MIN_CONFIDENT = 0.75  # [1] colour fit confidence (coverage x width plausibility) that counts as confident
PRIOR_MEMORY_S = 2.0  # [s] a resolved direction is used to fold one-colour sightings this long
PARALLEL_RAD = math.radians(20.0)  # [rad] two pieces' axes this close are parallel (a lane), not a bend
SIDE_BY_SIDE_W = 3.0  # [W] a second piece this far across the first one's axis is another tape
SECOND_PIECE_SHARE = 0.3  # [1] a second blob piece this large (of the largest) makes the blob two things, not one curve
MAX_PIECES = 3  # [1] largest pieces of a blob that failed the evidence tried one by one
COLOR_STEP = 2  # [rows] the colour pass and the re-sampling look at every 2nd row (every pixel of it)
REGION_MARGIN_PX = 2  # [sampled px] the mixed scheme's geometric pass looks this far around the colour blobs
_REGION_KERNEL = np.ones((2 * REGION_MARGIN_PX + 1, 2 * REGION_MARGIN_PX + 1), np.uint8)


@dataclass(frozen=True, slots=True)
class TapeResult:
    """What the detector saw in one frame."""

    tape: TapeObservation
    junction: JunctionObservation | None = None
    resampled: bool = False


def working_camera(camera: CameraModel) -> CameraModel:
    """The working-size (192x144) model of a recording's camera (intrinsics scaled, pose kept)."""
    if (camera.width, camera.height) == WORKING_SIZE:
        return camera
    return camera.scaled(*WORKING_SIZE)


def prepare_frame(image_bgr: object, width: int, height: int) -> np.ndarray | None:
    """A BGR uint8 (height, width, 3) frame, area-downscaled; None for an unusable frame.

    The vision pipeline prepares each frame once and hands the result to the tape detector and
    the flow with ``prepared=True``.
    """
    if not isinstance(image_bgr, np.ndarray) or image_bgr.dtype != np.uint8 or image_bgr.size == 0:
        return None
    img = image_bgr
    if img.ndim == 2:
        img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    elif img.ndim != 3 or img.shape[2] not in (3, 4):
        return None
    elif img.shape[2] == 4:
        img = cv2.cvtColor(img, cv2.COLOR_BGRA2BGR)
    if img.shape[0] < 8 or img.shape[1] < 8:
        return None
    if img.shape[:2] != (height, width):
        img = cv2.resize(img, (width, height), interpolation=cv2.INTER_AREA)
    img = np.ascontiguousarray(img)
    lo, hi, _, _ = cv2.minMaxLoc(img.reshape(img.shape[0], -1))  # one pass over a one-channel view
    if lo == hi:
        return None  # blank (all zeros, all white, or one flat value): nothing to see
    return img


class TapeDetector:
    """Tape direction and lateral offset from camera frames.

    Args:
        camera: working-size camera model (see :func:`working_camera`).
        left_color, right_color: tape colour names (left band walking the tape's direction).
        band_width_m: nominal width of one band [m].
        scheme: "color", "geometric" or "mixed".
        resample_period_s: mixed scheme: period of the geometric re-sampling [s]
            (``CONFIDENT_PERIOD_FACTOR`` times longer while the colour fit is confident).
        models: calibrated (left, right) colour models to start from instead of the named defaults.
    """

    def __init__(
        self,
        camera: CameraModel,
        left_color: str = "blue",
        right_color: str = "yellow",
        band_width_m: float = 0.05,
        scheme: str = "mixed",
        resample_period_s: float = 1.0,
        models: tuple[ColorModel, ColorModel] | None = None,
    ) -> None:
        if scheme not in SCHEMES:
            raise UsageError(f"unknown tape scheme {scheme!r}", hint=f"use one of {', '.join(SCHEMES)}")
        if not band_width_m > 0:
            raise UsageError(f"tape band width must be positive, got {band_width_m}")
        self.camera = camera
        self.grid = FloorGrid(camera)
        self.color_grid = FloorGrid(sampled_camera(camera, COLOR_STEP, 1))
        self.left_name, self.right_name = left_color, right_color
        # single-colour tape: one band, no colour order (the direction along it is the tracker's, from
        # the IMU heading and the graph); the geometric pass and its re-sampling look for two bands
        self.single = left_color == right_color
        # calibrated colour models (a venue's, ``arianna vision --eval-labels``'s) or the named defaults
        self.defaults = models if models is not None else (color_model(left_color), color_model(right_color))
        self.models: tuple[ColorModel, ColorModel] = self.defaults
        self.band_width_m = float(band_width_m)
        self.scheme = scheme
        self.resample_period_s = float(resample_period_s)
        self._last_geometric_t = -math.inf
        self._prior: tuple[float, float] | None = None  # (t_s, angle) of the last resolved direction
        self.n_resampled = 0

    # ------------------------------------------------------------------ public

    def detect(self, t_s: float, image_bgr: object, attitude: tuple[float, ...] | None = None,
               prepared: bool = False) -> TapeResult:
        """Detect the tape in one frame (any size; downscaled to the working size).

        Args:
            t_s: frame time [s].
            image_bgr: the frame; with ``prepared``, already :func:`prepare_frame`'s result (or None).
            attitude: the phone's actual ``(pitch_rad, roll_rad)`` or ``(pitch_rad, roll_rad,
                height_m)`` when known (e.g. from the IMU's gravity estimate); the observation is
                then corrected from the camera model's nominal pose (:mod:`attitude`).
        """
        img = image_bgr if prepared else prepare_frame(image_bgr, self.camera.width, self.camera.height)
        result = self._detect(t_s, img)
        if attitude is None or not result.tape.visible:
            return result
        junction = None if result.junction is None else correct_junction(result.junction, self.camera, *attitude)
        return replace(result, tape=correct_for_attitude(result.tape, self.camera, *attitude), junction=junction)

    def _detect(self, t_s: float, img: np.ndarray | None) -> TapeResult:
        if img is None:
            return TapeResult(TapeObservation(t_s, False, scheme=self.scheme))
        frame = _Frame(img)
        prior = self._prior_angle(t_s)
        if self.scheme == "geometric":
            geo = self._geometric(t_s, frame, prior)
            return self._finish(TapeResult(geo.observation))
        fit, models = self._color(t_s, frame.sampled_hsv, prior, fall_back=True)
        geo, resampled = None, False
        if self.scheme == "mixed" and not self.single:
            fit, models, geo, resampled = self._mixed_pass(t_s, frame, prior, fit, models)
        elif self.scheme == "mixed":
            fit, models, resampled = self._single_pass(t_s, frame, prior, fit, models)
        obs = fit.observation
        junction, bent_tape, searched = None, False, None
        if fit.branching and obs.visible and self._still_branching(t_s, frame, fit, prior, models):
            searched = self._junction(t_s, frame, fit, models, obs)
            junction, found = searched
            bent_tape = found >= 2  # a corner's two pieces are tape, whatever the other branches are
        passed = (self._is_tape(t_s, frame, fit, prior, models)
                  if obs.visible and junction is None and not bent_tape else None)
        if passed is not None:
            obs = passed  # the fit's own, or its main blobs' when specks spoiled it
        elif (obs.visible and junction is None and not bent_tape
                and not (not fit.straight  # the search's answer when it ran already (the same fit: the same answer)
                         and (searched or self._junction(t_s, frame, fit, models, obs))[1] >= 2)):
            # tape colours, but the whole is no band of tape: one of its pieces may be (two tapes in
            # view, or a tape and floor clutter of its colour far from it), else no tape
            piece = self._piece(t_s, frame.sampled_hsv, fit, prior, models)
            obs = piece if piece is not None else TapeObservation(t_s, False, scheme=self.scheme)
        if geo is not None and not obs.visible and geo.observation.visible and not fit.observation.visible:
            obs = replace(geo.observation, scheme=self.scheme)  # the geometric scheme checks its bands' contrast itself
        return self._finish(TapeResult(obs, junction, resampled))

    def _junction(self, t_s: float, frame: "_Frame", fit: ColorTapeFit, models: tuple[ColorModel, ColorModel],
                  obs: TapeObservation) -> tuple[JunctionObservation | None, int]:
        """The junction search on the full-size blobs, and how many of its branches are bands of tape
        (:func:`tape_check.branches_ok`); the junction is None unless every branch is."""
        left, right = _full_masks(frame, fit, models)  # the outline at full size: the sampled blobs' is too coarse
        if self.single:
            right = np.zeros_like(left)
        # one band of the full width (single colour) is what two bands of half its width are to the search
        half = 0.5 * self.band_width_m if self.single else self.band_width_m
        junction = detect_junction(t_s, replace(fit, mask_left=left, mask_right=right, band_moments=None), self.grid, half)
        if junction is None:
            return None, 0
        found = branches_ok(self.grid, cv2.bitwise_or(left, right), junction, self._tape_width(obs))
        # a branch without a band of tape along it (clutter, or tape under a marker): no junction said
        return (junction if found == len(junction.angles_rad) else None), found

    def _tape_width(self, obs: TapeObservation) -> float:
        """The tape's total nominal width in view: both bands when the order is resolved, else the one seen."""
        return 2.0 * self.band_width_m if obs.order_resolved else self.band_width_m

    def _is_tape(self, t_s: float, frame: "_Frame", fit: ColorTapeFit, prior: float | None,
                 models: tuple[ColorModel, ColorModel]) -> TapeObservation | None:
        """The observation of the tape when the colour fit passes the band evidence
        (:func:`tape_check.tape_ok`) on the sampled grid -- the fit's own --; else when its main blobs
        (:func:`junction.main_blobs`: the specks of the tape's colours beside it dropped) are one
        straight band -- that fit's --; else when the whole blob is one curving or bent tape
        (:func:`tape_check.curved_ok`, :func:`tape_check.bent_ok`) -- the fit's own --; None when
        none is.

        The main blobs' straight band comes before the bent pieces: a speck far off in the view does
        not stop the whole blob's pieces being bands when cut across one of its axes, so the bent-tape
        test passes it, but the speck turns the whole blob's line (its floor area weighs most): a
        rendered straight tape with one 4 cm speck near the view's far corner was reported 5-9 deg
        and centimetres off, 0.4-0.5 m wide, where its main blob's line is the tape's; on the real
        DeepPiCar video frame 24 (one tape 1.4 m long, specks of 4-9 cm^2) was reported 78 deg off,
        0.38 m wide, and is now 6 deg (the line on a labelled tape). On the simulator's demo walk
        (seed 7) 67 frames changed: heading error against the true tape under the phone median 1.12
        -> 0.29 deg, worst 174 (the direction reversed) -> 0.9 deg, offset RMS 4.0 -> 2.0 cm, and
        the spoken "23 metres to Cafe" (true remaining distance then 22.42 m) became "22 metres"
        (true 22.15 m), 0.2 s later.
        """
        o = fit.observation
        union = cv2.bitwise_or(fit.mask_left, fit.mask_right)
        width = self._tape_width(o)
        if tape_ok(self.color_grid, union, o.angle_rad, width, self.band_width_m, o.band_width_m, fit.union_moments()):
            return o
        blobs, again = self._main_fit(t_s, frame, fit, prior, models, union)
        if again is not None:
            a = again.observation
            if a.visible and tape_ok(self.color_grid, blobs, a.angle_rad, self._tape_width(a), self.band_width_m,
                                     a.band_width_m, again.union_moments()):
                return a
        if (self._one_piece(union, width)
                and (curved_ok if fit.straight else bent_ok)(self.color_grid, union, o.angle_rad, width, self.band_width_m)):
            return o
        return None

    def _main_fit(self, t_s: float, frame: "_Frame", fit: ColorTapeFit, prior: float | None,
                  models: tuple[ColorModel, ColorModel], union: np.ndarray) -> tuple[np.ndarray, ColorTapeFit | None]:
        """The colour fit's main blobs (:func:`junction.main_blobs` of the union of both) and the colour
        fit of those alone (None when no speck is dropped); made once per frame and fit (both the
        branching test and the band evidence ask for it)."""
        key = (fit, models)
        if frame.main_fit is not None and frame.main_fit[0][0] is fit and frame.main_fit[0][1] is models:
            return frame.main_fit[1]
        blobs = main_blobs(union)
        again = None
        if blobs is not union:
            masks = (cv2.bitwise_and(fit.mask_left, blobs), cv2.bitwise_and(fit.mask_right, blobs))
            again = detect_color_tape(t_s, frame.sampled_hsv, self.color_grid, *models, self.band_width_m, prior,
                                      self.scheme, masks, self.single)
        frame.main_fit = (key, (blobs, again))
        return blobs, again

    def _one_piece(self, union: np.ndarray, width_m: float) -> bool:
        """The colour blobs on the floor are one tape: no second piece of at least ``SECOND_PIECE_SHARE``
        of the largest one's area parallel to it (axes within ``PARALLEL_RAD``) and beside it (its
        centroid over ``SIDE_BY_SIDE_W`` tape widths across the largest piece's axis). Two tapes in view (a lane) cut into slices along them pass the
        curved-tape test slice by slice, but their fit is the line between them; a tape that a shadow
        or a marker cuts in two has its pieces end to end."""
        union = cv2.bitwise_and(union, self.color_grid.valid_u8)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(union, connectivity=8, ltype=cv2.CV_16U)
        if n <= 2:
            return True
        order = np.argsort(-stats[1:, cv2.CC_STAT_AREA]) + 1
        first, second = int(order[0]), int(order[1])
        if stats[second, cv2.CC_STAT_AREA] < SECOND_PIECE_SHARE * stats[first, cv2.CC_STAT_AREA]:
            return True
        a = self.color_grid.moments(cv2.compare(labels, first, cv2.CMP_EQ))
        b = self.color_grid.moments(cv2.compare(labels, second, cv2.CMP_EQ))
        if a is None or b is None:
            return True
        axis, _, _ = principal_axis(a.cov())
        axis_b, _, _ = principal_axis(b.cov())
        if abs(math.remainder(axis - axis_b, math.pi)) > PARALLEL_RAD:
            return True  # pieces at an angle: a bend or a crossing cut by a marker or a shadow, one tape
        n_r = right_normal(axis)
        across = abs((b.centroid_m[0] - a.centroid_m[0]) * n_r[0] + (b.centroid_m[1] - a.centroid_m[1]) * n_r[1])
        return across <= SIDE_BY_SIDE_W * width_m

    def _piece(self, t_s: float, hsv: np.ndarray, fit: ColorTapeFit, prior: float | None,
               models: tuple[ColorModel, ColorModel]) -> TapeObservation | None:
        """The observation of the largest connected piece of the colour blobs that is a band of tape on
        its own (:func:`tape_check.tape_ok`, or :func:`tape_check.curved_ok` for a curving one), among
        the ``MAX_PIECES`` largest; None when none is. Runs only on frames whose blobs as a whole failed
        the evidence (two tapes in view, a lane; a tape and a rug's edge of its colour). The line
        reported is the piece's stretch nearest the camera (:meth:`_near_fit`) when that is a straight
        band, else the piece's own."""
        # pieces of the floor only: above the horizon a curtain or a wall of the tape's colour joins the
        # tape's far ends into one piece
        union = cv2.bitwise_and(cv2.bitwise_or(fit.mask_left, fit.mask_right), self.color_grid.valid_u8)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(union, connectivity=8, ltype=cv2.CV_16U)
        if n <= 2:
            return None
        order = np.argsort(-stats[1:, cv2.CC_STAT_AREA])[:MAX_PIECES] + 1
        for k in order:
            piece = cv2.compare(labels, int(k), cv2.CMP_EQ)
            masks = (cv2.bitwise_and(fit.mask_left, piece), cv2.bitwise_and(fit.mask_right, piece))
            again = detect_color_tape(t_s, hsv, self.color_grid, *models, self.band_width_m, prior, self.scheme, masks, self.single)
            o = again.observation
            if not o.visible:
                continue
            width = self._tape_width(o)
            if (tape_ok(self.color_grid, piece, o.angle_rad, width, self.band_width_m, o.band_width_m,
                        again.union_moments())
                    or curved_ok(self.color_grid, piece, o.angle_rad, width, self.band_width_m)):
                local = self._near_fit(t_s, hsv, piece, masks, o.angle_rad, width, prior, models)
                return local if local is not None else o
        return None

    def _near_fit(self, t_s: float, hsv: np.ndarray, piece: np.ndarray, masks: tuple[np.ndarray, np.ndarray],
                  angle_rad: float, width_m: float, prior: float | None,
                  models: tuple[ColorModel, ColorModel]) -> TapeObservation | None:
        """The colour fit of a blob's stretch nearest the camera (:meth:`_near_stretch`; ``masks`` are the
        blob's band masks), None when there is no such stretch or it is no straight band of tape
        (:func:`tape_check.tape_ok`)."""
        near = self._near_stretch(piece, angle_rad, width_m)
        if near is None:
            return None
        masks = (cv2.bitwise_and(masks[0], near), cv2.bitwise_and(masks[1], near))
        again = detect_color_tape(t_s, hsv, self.color_grid, *models, self.band_width_m, prior, self.scheme,
                                  masks, self.single)
        o = again.observation
        ok = o.visible and tape_ok(self.color_grid, cv2.bitwise_or(*masks), o.angle_rad, self._tape_width(o),
                                   self.band_width_m, o.band_width_m, again.union_moments())
        return o if ok else None

    def _near_stretch(self, piece: np.ndarray, angle_rad: float, width_m: float) -> np.ndarray | None:
        """The pixels of a tape piece along its stretch nearest the camera: the nearest ``CHUNK_W`` x W of
        it along its axis fixes a line (the tape's local direction where the phone is), and the piece's
        pixels within ``FLANK_FROM`` x W of that line are its straight stretch from there (sampled-grid
        mask); None when that nearest part is no band (too short, or not a band's width across).

        A piece seen from near to far (a forward-looking camera sees 2-3 m of floor) is a curving
        tape's chord as a whole: its fit weighs the far part, whose floor area per pixel is largest and
        where the camera model is least sure, and on the DeepPiCar video the lane's near tape was so
        reported 10-16 deg off its near part, although the piece passed the band evidence. The
        tracker needs the tape's direction where the phone is. On a straight tape the stretch is the
        whole piece, and its line the same."""
        g = self.color_grid
        on = (piece > 0) & g.valid  # (one 8-connected piece of the floor: _piece labels them so)
        x, y, a = g.right_m[on], g.fwd_m[on], g.area_m2[on].astype(np.float64)
        if len(x) < 3:
            return None
        d = direction(angle_rad)
        t = x * d[0] + y * d[1]
        k = int(np.argmin(x * x + y * y))
        t0 = float(t[k])
        far = 1.0 if float(np.average(t, weights=a)) >= t0 else -1.0
        sel = (far * (t - t0) >= 0.0) & (far * (t - t0) <= CHUNK_W * width_m)
        w = a[sel]
        if not w.sum() > 0:
            return None
        cx, cy = float(np.average(x[sel], weights=w)), float(np.average(y[sel], weights=w))
        dx, dy = x[sel] - cx, y[sel] - cy
        cov = np.array([[np.average(dx * dx, weights=w), np.average(dx * dy, weights=w)],
                        [np.average(dx * dy, weights=w), np.average(dy * dy, weights=w)]])
        near_angle, major, minor = principal_axis(cov)
        across, length = math.sqrt(12.0 * max(minor, 0.0)), math.sqrt(12.0 * max(major, 0.0))
        if not (width_m / WIDTH_TOLERANCE <= across <= width_m * WIDTH_TOLERANCE and length >= across):
            return None
        n = right_normal(near_angle)
        c = np.abs((g.right_m - cx) * n[0] + (g.fwd_m - cy) * n[1])
        return cv2.bitwise_and(piece, ((c <= FLANK_FROM * width_m) & g.valid).astype(np.uint8) * np.uint8(255))

    def _mixed_pass(self, t_s: float, frame: _Frame, prior: float | None, fit: ColorTapeFit,
                    models: tuple[ColorModel, ColorModel]) -> tuple[ColorTapeFit, tuple[ColorModel, ColorModel],
                                                                    GeometricTapeFit | None, bool]:
        """The mixed scheme's geometric pass and re-sampling on this frame when due: the colour fit and
        boxes to use, the geometric fit (None when no pass ran) and whether the boxes were re-sampled."""
        since = self._since_geometric(t_s)
        if since >= self._period(fit, models):
            region = self._region(fit)  # due whatever the colour scheme sees; around the colour blobs first
        elif not fit.observation.visible and since >= RETRY_PERIOD_S:
            region = None
        else:
            return fit, models, None, False
        geo = self._geometric(t_s, frame, prior, region)
        masks = self._resample(frame.sampled_hsv, geo)
        if masks is not None:
            fit, models = self._color(t_s, frame.sampled_hsv, prior, fall_back=False, masks=masks)
        return fit, models, geo, masks is not None

    def _single_pass(self, t_s: float, frame: _Frame, prior: float | None, fit: ColorTapeFit,
                     models: tuple[ColorModel, ColorModel]) -> tuple[ColorTapeFit, tuple[ColorModel, ColorModel], bool]:
        """Single-colour tape's re-sampling every ``resample_period_s`` while a blob is seen
        (:func:`tape_resample.resample_single`, grown by contrast: there is no second band for the
        geometric pass); its boxes' fit is used for this frame when it is tape (the band evidence)
        or a junction whose every branch is, and the boxes are not kept: kept, on the simulator's single-colour demo walk
        (blue both sides, seed 1) the boxes grown over the blended edge pixels lost the tape on 528
        of 838 frames against 309 without the pass; used for the frame only, on 309 as before."""
        if not fit.observation.visible or self._since_geometric(t_s) < self.resample_period_s:
            return fit, models, False
        self._last_geometric_t = t_s
        out = resample_single(frame.sampled_hsv, _sample(frame.bgr), fit.mask_left, self.color_grid, models[0],
                              self.defaults[0])
        if out is None:
            return fit, models, False
        old, self.models = self.models, (out[0], out[0])
        again, used = self._color(t_s, frame.sampled_hsv, prior, fall_back=False, masks=(out[1], out[1]))
        self.models = old
        if again.observation.visible and (self._is_tape(t_s, frame, again, prior, used) is not None or (
                again.branching and self._junction(t_s, frame, again, used, again.observation)[0] is not None)):
            self.n_resampled += 1
            return again, used, True
        return fit, models, False

    def _still_branching(self, t_s: float, frame: "_Frame", fit: ColorTapeFit, prior: float | None,
                         models: tuple[ColorModel, ColorModel]) -> bool:
        """Both bands of a branching colour fit still wider than straight without their specks (each
        blob within :func:`junction.main_blobs` of the union of both): floor clutter of a band's colour
        beside the tape widens a band as a corner does."""
        union = cv2.bitwise_or(fit.mask_left, fit.mask_right)
        _, again = self._main_fit(t_s, frame, fit, prior, models, union)
        return again is None or (again.observation.visible and again.branching)

    def reset_colors(self) -> None:
        """Forget re-sampled colour boxes (back to the default ones)."""
        self.models = self.defaults

    # ------------------------------------------------------------------ internals

    def _prior_angle(self, t_s: float) -> float | None:
        if self._prior is None or abs(t_s - self._prior[0]) > PRIOR_MEMORY_S:
            return None
        return self._prior[1]

    def _finish(self, result: TapeResult) -> TapeResult:
        if result.tape.visible and result.tape.order_resolved:
            self._prior = (result.tape.t_s, result.tape.angle_rad)
        return result

    def _geometric(self, t_s: float, frame: _Frame, prior: float | None,
                   region: np.ndarray | None = None) -> GeometricTapeFit:
        """The geometric pass; within ``region`` first when given, the whole image when that finds no resolved tape."""
        self._last_geometric_t = t_s
        args = (t_s, frame.bgr, frame.hsv, self.grid, self.left_name, self.right_name, self.band_width_m, prior,
                self.scheme)
        if region is not None:
            geo = detect_geometric_tape(*args, region=region)
            if geo.observation.visible and geo.observation.order_resolved:
                return geo
        return detect_geometric_tape(*args)

    def _region(self, fit: ColorTapeFit) -> np.ndarray | None:
        """Where a colour fit that saw both bands puts the tape: its blobs, dilated by ``REGION_MARGIN_PX``, full size."""
        if not (fit.observation.visible and fit.observation.order_resolved):
            return None
        union = cv2.bitwise_or(fit.mask_left, fit.mask_right)
        near = cv2.dilate(union, _REGION_KERNEL)
        return cv2.resize(near, (self.camera.width, self.camera.height), interpolation=cv2.INTER_NEAREST)

    def _period(self, fit: ColorTapeFit, models: tuple[ColorModel, ColorModel]) -> float:
        """Period of the geometric pass: ``resample_period_s``, ``CONFIDENT_PERIOD_FACTOR`` times longer
        while the colour fit with the current boxes is confident."""
        if self._confident(fit, models):
            return CONFIDENT_PERIOD_FACTOR * self.resample_period_s
        return self.resample_period_s

    def _confident(self, fit: ColorTapeFit, models: tuple[ColorModel, ColorModel]) -> bool:
        """The colour fit with the current boxes (``models``, not the default ones fallen back to) saw
        both bands, straight, with confidence ``MIN_CONFIDENT``."""
        o = fit.observation
        return (models is self.models and o.visible and o.order_resolved and fit.straight
                and o.confidence >= MIN_CONFIDENT)

    def _since_geometric(self, t_s: float) -> float:
        """Time since the last geometric pass [s]; infinite when time went backwards (a new recording)."""
        since = t_s - self._last_geometric_t
        return math.inf if since < 0 else since

    def _color(self, t_s: float, hsv: np.ndarray, prior: float | None, fall_back: bool,
               masks: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[ColorTapeFit, tuple[ColorModel, ColorModel]]:
        """The colour scheme on the sampled grid with the current boxes (and the boxes it used);
        with ``fall_back``, the default boxes when those see nothing.

        ``masks`` are the current boxes' masks of this frame when the re-sampling made them already.
        """
        models = self.models
        if self.single:  # one mask: the left band's, nothing of a right band
            left = color_mask(hsv, models[0]) if masks is None else masks[0]
            masks = (left, np.zeros_like(left))
        fit = detect_color_tape(t_s, hsv, self.color_grid, *models, self.band_width_m, prior, self.scheme, masks, self.single)
        if fall_back and not fit.observation.visible and models is not self.defaults:
            models = self.defaults
            fit = detect_color_tape(t_s, hsv, self.color_grid, *models, self.band_width_m, prior, self.scheme,
                                    single=self.single)
        return fit, models

    def _resample(self, hsv: np.ndarray, geo: GeometricTapeFit) -> tuple[np.ndarray, np.ndarray] | None:
        """Re-sample both colour models from the delimited bands (:func:`tape_resample.resample_models`);
        the new models' masks when accepted, else None."""
        out = resample_models(hsv, geo, self.color_grid, self.defaults)
        if out is None:
            return None
        self.models, masks = out
        self.n_resampled += 1
        return masks


class _Frame:
    """One prepared frame and its HSV images, each converted when first asked for."""

    __slots__ = ("_hsv", "_sampled", "bgr", "main_fit")

    def __init__(self, bgr: np.ndarray) -> None:
        self.bgr = bgr
        self._hsv: np.ndarray | None = None
        self._sampled: np.ndarray | None = None
        self.main_fit: tuple | None = None  # ((fit, models), (main blobs, their colour fit)): TapeDetector._main_fit

    @property
    def has_hsv(self) -> bool:
        """The whole frame's HSV is converted already."""
        return self._hsv is not None

    @property
    def hsv(self) -> np.ndarray:
        """HSV of the whole frame (the geometric pass, the junction outline)."""
        if self._hsv is None:
            if self._sampled is None:
                self._hsv = to_hsv(self.bgr)
            else:  # the sampled rows are converted already: only the others (the conversion is per pixel)
                hsv = np.empty_like(self.bgr)
                hsv[::COLOR_STEP] = self._sampled
                for r in range(1, COLOR_STEP):
                    hsv[r::COLOR_STEP] = to_hsv(self.bgr[r::COLOR_STEP])
                self._hsv = hsv
        return self._hsv

    @property
    def sampled_hsv(self) -> np.ndarray:
        """HSV of the sampled grid ``bgr[::COLOR_STEP]`` (the colour pass, the re-sampling)."""
        if self._sampled is None:
            # the same pixels' HSV either way (the conversion is per pixel)
            # (cvtColor reads the row-strided view itself and writes a contiguous image)
            self._sampled = _sample(self._hsv) if self._hsv is not None else to_hsv(self.bgr[::COLOR_STEP])
        return self._sampled


def _full_masks(frame: _Frame, fit: ColorTapeFit, models: tuple[ColorModel, ColorModel]) -> tuple[np.ndarray, np.ndarray]:
    """The colour fit's blobs over the whole frame: ``color_mask`` of the full HSV, built from the
    fit's sampled rows and the other rows thresholded now (the same pixels, the same boxes: the
    same masks, without converting the sampled rows again)."""
    if frame.has_hsv:
        return color_mask(frame.hsv, models[0]), color_mask(frame.hsv, models[1])
    shape = frame.bgr.shape[:2]
    others = [(r, to_hsv(frame.bgr[r::COLOR_STEP])) for r in range(1, COLOR_STEP)]
    out = []
    for sampled, model in ((fit.mask_left, models[0]), (fit.mask_right, models[1])):
        full = np.empty(shape, np.uint8)
        full[::COLOR_STEP] = sampled
        for r, hsv in others:
            full[r::COLOR_STEP] = color_mask(hsv, model)
        out.append(full)
    return out[0], out[1]


def _sample(img: np.ndarray) -> np.ndarray:
    """``img[::COLOR_STEP]``, contiguous."""
    return np.ascontiguousarray(img[::COLOR_STEP])
