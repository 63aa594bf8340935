"""ArUco and QR markers on the floor -> the phone's position and heading in the venue frame.

Detection: one ``cv2.aruco.ArucoDetector`` per dictionary the venue's landmarks use (plus any
extra ones asked for), with sub-pixel corner refinement; QR codes through :func:`qr.decode_qr`.
The detector thresholds the image adaptively at window sizes 3 and 13 px, not OpenCV's default
3, 13 and 23: each size is a full thresholding and contour pass (a third of the cost), and on the
simulator's walks, OpenCV's marker photo and the QR photos (whose finder patterns open the QR
gate through the rejected candidates) the 23 px pass found nothing the other two missed.
Contours whose perimeter is under ``ARUCO_MIN_PERIMETER_RATE`` = 10 % of the image's longer side
(19 px at 192 px: squares under ~5 px a side) are not candidates (OpenCV's default 3 %): no 4x4
marker decodes that small (its 6 cells would be under a pixel; the smallest the walks decode has
27 %, the smallest of OpenCV's marker photo 19 %), and the finder patterns of a QR code that small
have modules under a pixel (see :mod:`runtime.vision.rates`). The tiled floors' small contours
were most of the candidates: the pass costs ~17 % less, with the same detections and corners on
every frame of the s-path, q-path, outdoor and demo walks, the same six markers of the photo and
the QR gate open on every QR photo (native and scaled to 192, 320, 640 px) the decoder reads.
A detection whose id / payload is not a venue landmark is reported as *unknown* and not used.

Pose. The marker lies on the floor, so its four image corners map to the floor through the
camera model's inverse homography (nominal pitch and height, or the actual attitude when given):
floor points ``f_i`` in the phone's floor frame (right, fwd). The printed square of side ``s``
has, in the *marker frame* (x along its top edge to the right, y towards its top), the corners
TL (-s/2, s/2), TR (s/2, s/2), BR (s/2, -s/2), BL (-s/2, -s/2) in OpenCV's corner order; a rigid
2D fit (Kabsch) ``f_i ~ R(alpha) m_i + c`` gives the marker centre ``c`` and its top direction
``a = alpha + pi/2`` in the floor frame, and the RMS residual ``r`` [m] of the corners (a wrong
attitude or a bad corner distorts the square). With the landmark's surveyed centre ``M`` and top
direction ``theta`` (``orientation_deg``, CCW from +x):

    heading psi = theta - a + pi/2,      phone (x, y) = M - Rot(psi - pi/2) c

(the floor frame's right axis points at ``psi - pi/2`` in the venue). On the simulator's walks
this planar solution is several times more accurate than ``solvePnP`` at 192x144, whose tilt is
ill-determined from a 20-pixel square. The covariance is diagonal, growing with the floor
distance ``d`` from the phone to the marker centre and with ``r``:

    sigma_xy = 0.01 + 0.025 d^2 + 2 r   [m],      sigma_heading = 0.6 deg + 1.5 deg d + r / s  [rad].
"""

from __future__ import annotations

import functools
import math
import os
from dataclasses import dataclass, field

import cv2
import numpy as np

from runtime.camera import CameraModel
from runtime.errors import UsageError
from runtime.values import MarkerDetection, MarkerFix
from runtime.venue.model import Landmark, Venue
from runtime.vision.qr import decode_qr, normalise_payload, qr_finder_triple

__all__ = ["APRILTAG_FAMILIES", "ARUCO_DICTIONARIES", "MarkerLocator", "MarkerResult", "aruco_dictionary", "marker_pose"]

ARUCO_DICTIONARIES = tuple(n for n in dir(cv2.aruco) if n.startswith("DICT_"))
POS_SIGMA0_M = 0.01  # [m] position sigma of a marker fix at zero distance
POS_SIGMA_PER_M2 = 0.025  # [m/m^2] growth with distance squared
POS_SIGMA_RES = 2.0  # [1] growth with the corners' RMS residual [m/m]
HEAD_SIGMA0_RAD = math.radians(0.6)  # [rad] heading sigma at zero distance
HEAD_SIGMA_PER_M = math.radians(1.5)  # [rad/m]
MAX_RESIDUAL_REL = 0.15  # [1] fixes whose corner residual exceeds this share of the side are not used
MAX_FIX_DISTANCE_M = 3.0  # [m] markers farther than this on the floor give no fix
ARUCO_MAX_WINDOW_PX = 13  # [px] largest adaptive-threshold window: sizes 3 and 13 (OpenCV's default adds 23)
ARUCO_MIN_PERIMETER_RATE = 0.1  # [1] smallest candidate's perimeter / the image's longer side (OpenCV's default 0.03)


@dataclass(frozen=True, slots=True)
class MarkerResult:
    """Markers seen in one frame: all decoded ones, the fixes from known ones, the unknown ones."""

    detections: tuple[MarkerDetection, ...] = ()
    fixes: tuple[MarkerFix, ...] = ()
    unknown: tuple[MarkerDetection, ...] = field(default=())


APRILTAG_FAMILIES = {"tag16h5": "DICT_APRILTAG_16h5", "tag25h9": "DICT_APRILTAG_25h9",
                     "tag36h10": "DICT_APRILTAG_36h10", "tag36h11": "DICT_APRILTAG_36h11"}
DICTIONARY_FILE_SUFFIXES = (".yml", ".yaml", ".json", ".xml")


def aruco_dictionary(name: str):
    """An ArUco dictionary: an OpenCV predefined name ("DICT_4X4_50", "DICT_APRILTAG_36h11"), an
    AprilTag family name ("tag36h11") or an OpenCV dictionary file (``nmarkers``, ``markersize``,
    ``maxCorrectionBits``, ``marker_0``..., as ``cv2.aruco.Dictionary.writeDictionary`` writes)."""
    name = APRILTAG_FAMILIES.get(name, name)
    if name in ARUCO_DICTIONARIES:
        return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))
    if name.lower().endswith(DICTIONARY_FILE_SUFFIXES):
        return _dictionary_file(name)
    raise UsageError(f"unknown ArUco dictionary {name!r}",
                     hint="use an OpenCV name such as DICT_4X4_50 or DICT_6X6_250, an AprilTag family such as "
                          "tag36h11, or an OpenCV dictionary file (.yml)")


@functools.lru_cache(maxsize=16)
def _dictionary_file(path: str):
    hint = "an OpenCV dictionary file has nmarkers, markersize, maxCorrectionBits and marker_0, marker_1, ..."
    if not os.path.isfile(path):
        raise UsageError(f"no such ArUco dictionary file: {path}", hint=hint)
    fs = cv2.FileStorage(path, cv2.FILE_STORAGE_READ)
    try:
        d = cv2.aruco.Dictionary()
        ok = fs.isOpened() and d.readDictionary(fs.root())
        n = int(fs.getNode("nmarkers").real()) if ok else 0
    except cv2.error as exc:
        raise UsageError(f"cannot read the ArUco dictionary: {exc.err}", where=path, hint=hint) from exc
    finally:
        fs.release()
    if not ok or n <= 0 or d.markerSize < 3 or d.bytesList is None or len(d.bytesList) != n:
        raise UsageError("not a readable ArUco dictionary", where=path, hint=hint)
    return d


def marker_pose(
    corners_px: np.ndarray, size_m: float, camera: CameraModel, attitude: tuple[float, ...] | None = None
) -> tuple[float, float, float, float] | None:
    """A floor marker seen by the phone: ``(c_right, c_fwd, a, residual)``.

    Args:
        corners_px: the 4 image corners (TL, TR, BR, BL of the printed marker) as measured; with
            lens distortion in the camera model they are undistorted first.
        size_m: printed side [m].
        camera: camera model at the image's size.
        attitude: actual ``(pitch_rad, roll_rad[, height_m])``; default the nominal pose.

    Returns:
        the marker centre in the phone's floor frame [m], the direction its top faces there [rad,
        CCW from the floor frame's right axis] and the corners' RMS residual from a square [m];
        None when a corner does not map to the floor.
    """
    g = camera.pixel_to_floor(*(attitude or ()))
    c = np.asarray(corners_px, np.float64).reshape(4, 2)
    if camera.distorted:  # the lens bends the square's sides: its corners are measured, the homography is ideal
        c = np.stack(camera.undistort_pixels(c[:, 0], c[:, 1]), axis=1)
    h = g @ np.vstack([c[:, 0], c[:, 1], np.ones(4)])
    front = np.sign((g @ np.array([camera.cx, camera.cy, 1.0]))[2])
    if not np.all(np.sign(h[2]) == front):
        return None
    f = (h[:2] / h[2]).T
    half = size_m / 2.0
    m = np.array([[-half, half], [half, half], [half, -half], [-half, -half]])
    fc, mc = f.mean(axis=0), m.mean(axis=0)
    cov = (m - mc).T @ (f - fc)
    alpha = math.atan2(cov[0, 1] - cov[1, 0], cov[0, 0] + cov[1, 1])
    rot = np.array([[math.cos(alpha), -math.sin(alpha)], [math.sin(alpha), math.cos(alpha)]])
    fitted = (m - mc) @ rot.T + fc
    residual = float(np.sqrt(np.mean(np.sum((f - fitted) ** 2, axis=1))))
    return float(fc[0]), float(fc[1]), alpha + math.pi / 2.0, residual


def _fix(t_s: float, lm: Landmark, pose: tuple[float, float, float, float]) -> MarkerFix | None:
    cx, cy, up_rad, res = pose
    dist = math.hypot(cx, cy)
    if res > MAX_RESIDUAL_REL * lm.size_m or dist > MAX_FIX_DISTANCE_M:
        return None
    psi = math.radians(lm.orientation_deg) - up_rad + math.pi / 2.0
    rot = psi - math.pi / 2.0
    c, s = math.cos(rot), math.sin(rot)
    x = lm.x_m - (c * cx - s * cy)
    y = lm.y_m - (s * cx + c * cy)
    sp = POS_SIGMA0_M + POS_SIGMA_PER_M2 * dist**2 + POS_SIGMA_RES * res
    sh = HEAD_SIGMA0_RAD + HEAD_SIGMA_PER_M * dist + res / lm.size_m
    cov = (sp * sp, 0.0, 0.0, 0.0, sp * sp, 0.0, 0.0, 0.0, sh * sh)
    return MarkerFix(t_s, lm.id, x, y, math.remainder(psi, 2.0 * math.pi), cov, dist)


class MarkerLocator:
    """Finds the venue's markers in full-resolution frames and turns them into pose fixes.

    Args:
        camera_full_res: camera model at the frames' resolution (rescaled if a frame differs).
        venue: the venue whose landmarks are looked for (None: decode only, every marker unknown).
        extra_dictionaries: more ArUco dictionaries to decode (reported as unknown unless used).
        qr: look for QR codes (default: when the venue has QR landmarks or no venue is given).
        thorough_qr: run the whole QR retry ladder on every frame (still photos).
        qr_gate: on a stream, decode QR only when the ArUco pass found three square candidates
            that could be a QR code's finder patterns (:func:`qr.qr_finder_triple`), or when
            ``qr_period_s`` passed since the last attempt (see :mod:`runtime.vision.rates`).
    """

    def __init__(
        self,
        camera_full_res: CameraModel,
        venue: Venue | None,
        extra_dictionaries: tuple[str, ...] = (),
        qr: bool | None = None,
        thorough_qr: bool = False,
        qr_gate: bool = False,
        qr_period_s: float = math.inf,
    ) -> None:
        self.camera = camera_full_res
        lms = venue.landmarks if venue is not None else ()
        self._aruco = {(lm.dictionary, lm.marker_id): lm for lm in lms if lm.kind == "aruco"}
        self._qr = {normalise_payload(lm.payload): lm for lm in lms if lm.kind == "qr"}
        names = sorted({d for d, _ in self._aruco} | set(extra_dictionaries))
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        params.adaptiveThreshWinSizeMax = ARUCO_MAX_WINDOW_PX
        params.minMarkerPerimeterRate = ARUCO_MIN_PERIMETER_RATE
        self._detectors = [(n, cv2.aruco.ArucoDetector(aruco_dictionary(n), params)) for n in names]
        self._candidates = cv2.aruco.ArucoDetector(aruco_dictionary("DICT_4X4_50"), cv2.aruco.DetectorParameters())
        self.qr = bool(self._qr) or venue is None if qr is None else qr
        self.thorough_qr = thorough_qr
        self.qr_gate = bool(qr_gate)
        self.qr_period_s = float(qr_period_s)
        self._last_qr_t = -math.inf
        self.qr_attempts = 0

    def _camera_for(self, image: np.ndarray) -> CameraModel:
        h, w = image.shape[:2]
        if (w, h) == (self.camera.width, self.camera.height):
            return self.camera
        return self.camera.scaled(w, h)

    def decode(self, t_s: float, image_bgr: np.ndarray) -> list[MarkerDetection]:
        """Every ArUco (of the configured dictionaries) and QR marker decoded in the image."""
        gray = image_bgr if image_bgr.ndim == 2 else cv2.cvtColor(image_bgr, cv2.COLOR_BGR2GRAY)
        out: list[MarkerDetection] = []
        rejected: list[np.ndarray] = []
        for name, det in self._detectors:
            try:
                corners, ids, rej = det.detectMarkers(gray)
            except Exception:  # noqa: BLE001 - an OpenCV assertion on a pathological frame: no markers from it
                continue
            rejected.extend(rej)
            for c, i in zip(corners, [] if ids is None else ids.ravel()):
                pts = tuple((float(u), float(v)) for u, v in c.reshape(4, 2))
                out.append(MarkerDetection(t_s, "aruco", name, int(i), "", pts))
        if self.qr and self._qr_due(t_s, gray, rejected):
            self._last_qr_t = t_s
            self.qr_attempts += 1
            for hit in decode_qr(gray, thorough=self.thorough_qr):
                out.append(MarkerDetection(t_s, "qr", "", -1, hit.payload, hit.corners_px))
        return out

    def _qr_due(self, t_s: float, gray: np.ndarray, rejected: list[np.ndarray]) -> bool:
        """Gate off: always. Gate on: a finder-like triple among the square candidates, or the period passed."""
        if not self.qr_gate or not 0.0 <= t_s - self._last_qr_t < self.qr_period_s:
            return True
        if not self._detectors:  # no ArUco pass to borrow candidates from: find them here
            try:
                rejected = list(self._candidates.detectMarkers(gray)[2])
            except Exception:  # noqa: BLE001 - as in decode: no candidates from this frame, the gate stays shut
                return False
        return qr_finder_triple(rejected, gray)

    def detect(self, t_s: float, image_bgr: object, attitude: tuple[float, ...] | None = None) -> MarkerResult:
        """Decode markers in a frame and compute a fix for each known one.

        Args:
            attitude: actual ``(pitch_rad, roll_rad[, height_m])`` of the phone when known.
        """
        if not isinstance(image_bgr, np.ndarray) or image_bgr.dtype != np.uint8 or image_bgr.ndim not in (2, 3):
            return MarkerResult()
        if min(image_bgr.shape[:2]) < 16:
            return MarkerResult()
        camera = self._camera_for(image_bgr)
        dets = self.decode(t_s, image_bgr)
        fixes, unknown = [], []
        for d in dets:
            lm = self._aruco.get((d.dictionary, d.marker_id)) if d.kind == "aruco" else self._qr.get(d.payload)
            if lm is None:
                unknown.append(d)
                continue
            pose = marker_pose(np.array(d.corners_px), lm.size_m, camera, attitude)
            fix = None if pose is None else _fix(t_s, lm, pose)
            if fix is not None:
                fixes.append(fix)
        return MarkerResult(tuple(dets), tuple(fixes), tuple(unknown))
