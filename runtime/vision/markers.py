"""ArUco and QR markers on the floor -> the phone's position and heading in the venue frame.

Detection: one ``cv2.aruco.ArucoDetector`` per dictionary the venue's landmarks use (plus any
extra ones asked for), with sub-pixel corner refinement; QR codes through :func:`qr.decode_qr`.
A detection whose id / payload is not a venue landmark is reported as *unknown* and not used.

Pose: the marker's printed square (side ``s``) has, in the *marker frame* (x along its top edge
to the right, y towards its top, z out of the floor), the corners TL (-s/2, s/2), TR (s/2, s/2),
BR (s/2, -s/2), BL (-s/2, -s/2), in OpenCV's corner order. ``solvePnP`` (IPPE for squares) gives
the camera pose in that frame: the camera centre ``C = -R^T t`` and the device +y axis
``-R^T e_y`` (image v grows towards device -y). Of the two planar solutions the one with the
camera above the floor and the phone's pitch closest to the nominal one is kept (smaller
reprojection error first). With the landmark's surveyed centre ``M`` and top direction
``theta`` (``orientation_deg``, CCW from +x), the marker frame is the venue frame rotated by
``theta - pi/2``, so

    phone (x, y) = M + Rot(theta - pi/2) (C_x, C_y),      heading = theta - pi/2 + atan2(Y_y, Y_x)

with ``Y`` the device +y axis projected on the floor, in the marker frame. The covariance is
diagonal, growing with the floor distance ``d`` from the phone to the marker and with the RMS
reprojection residual ``r`` [px]:

    sigma_xy = 0.02 + 0.03 d^2 + 0.01 d r   [m],     sigma_heading = 1 deg + 2 deg d + 0.5 deg r.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from runtime.camera import CameraModel
from runtime.errors import UsageError
from runtime.values import MarkerDetection, MarkerFix
from runtime.venue.model import Landmark, Venue
from runtime.vision.qr import decode_qr, normalise_payload

__all__ = ["MarkerResult", "MarkerLocator", "aruco_dictionary", "marker_pose", "ARUCO_DICTIONARIES"]

ARUCO_DICTIONARIES = tuple(n for n in dir(cv2.aruco) if n.startswith("DICT_"))
POS_SIGMA0_M = 0.02  # [m] position sigma of a marker fix at zero distance
POS_SIGMA_PER_M2 = 0.03  # [m/m^2] growth with distance squared
POS_SIGMA_RES = 0.01  # [m/(m px)] growth with distance x reprojection residual
HEAD_SIGMA0_RAD = math.radians(1.0)  # [rad] heading sigma at zero distance
HEAD_SIGMA_PER_M = math.radians(2.0)  # [rad/m]
HEAD_SIGMA_RES = math.radians(0.5)  # [rad/px]
MAX_RESIDUAL_PX = 4.0  # [px] fixes with a larger RMS reprojection residual are not used
MAX_FIX_DISTANCE_M = 4.0  # [m] markers farther than this on the floor give no fix


@dataclass(frozen=True, slots=True)
class MarkerResult:
    """Markers seen in one frame: all decoded ones, the fixes from known ones, the unknown ones."""

    detections: tuple[MarkerDetection, ...] = ()
    fixes: tuple[MarkerFix, ...] = ()
    unknown: tuple[MarkerDetection, ...] = field(default=())


def aruco_dictionary(name: str):
    """The OpenCV predefined ArUco dictionary called ``name`` (e.g. "DICT_4X4_50")."""
    if name not in ARUCO_DICTIONARIES:
        raise UsageError(f"unknown ArUco dictionary {name!r}", hint="use an OpenCV name such as DICT_4X4_50 or DICT_6X6_250")
    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))


def _device_pitch_deg(r_marker_cam: np.ndarray) -> float:
    """Tilt of the phone's screen normal from the floor normal [deg], from the camera rotation."""
    dev_z = -r_marker_cam.T[:, 2]  # device z = -camera z, in the marker frame
    return math.degrees(math.acos(max(-1.0, min(1.0, float(dev_z[2])))))


def marker_pose(
    corners_px: np.ndarray, size_m: float, camera: CameraModel
) -> tuple[float, float, float, float] | None:
    """The phone seen from a floor marker: ``(C_x, C_y, heading, residual)``.

    Returns the camera's floor point (C_x, C_y) in the marker frame [m], the direction of the
    device +y axis on the floor in the marker frame [rad, CCW from the marker's x], and the RMS
    reprojection residual [px]; None when no solution has the camera above the floor.
    """
    h = size_m / 2.0
    obj = np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])
    img = np.asarray(corners_px, np.float64).reshape(4, 1, 2)
    try:
        n, rvecs, tvecs, errs = cv2.solvePnPGeneric(obj, img, camera.K, None, flags=cv2.SOLVEPNP_IPPE_SQUARE)
    except cv2.error:
        return None
    best = None
    for k in range(int(n)):
        r, _ = cv2.Rodrigues(rvecs[k])
        c = -r.T @ tvecs[k].reshape(3)
        if c[2] <= 0.05:  # camera must be above the floor
            continue
        err = float(np.ravel(errs[k])[0]) if errs is not None else 0.0
        key = (round(err, 1), abs(_device_pitch_deg(r) - camera.pitch_deg))
        if best is None or key < best[0]:
            y_dev = -r.T[:, 1]
            best = (key, (float(c[0]), float(c[1]), math.atan2(float(y_dev[1]), float(y_dev[0])), err))
    return None if best is None else best[1]


def _fix(t_s: float, lm: Landmark, pose: tuple[float, float, float, float]) -> MarkerFix | None:
    cx, cy, head_m, res = pose
    dist = math.hypot(cx, cy)
    if res > MAX_RESIDUAL_PX or dist > MAX_FIX_DISTANCE_M:
        return None
    rot = math.radians(lm.orientation_deg) - math.pi / 2.0
    c, s = math.cos(rot), math.sin(rot)
    x = lm.x_m + c * cx - s * cy
    y = lm.y_m + s * cx + c * cy
    heading = math.remainder(rot + head_m, 2.0 * math.pi)
    sp = POS_SIGMA0_M + POS_SIGMA_PER_M2 * dist**2 + POS_SIGMA_RES * dist * res
    sh = HEAD_SIGMA0_RAD + HEAD_SIGMA_PER_M * dist + HEAD_SIGMA_RES * res
    cov = (sp * sp, 0.0, 0.0, 0.0, sp * sp, 0.0, 0.0, 0.0, sh * sh)
    return MarkerFix(t_s, lm.id, x, y, heading, cov, dist)


class MarkerLocator:
    """Finds the venue's markers in full-resolution frames and turns them into pose fixes.

    Args:
        camera_full_res: camera model at the frames' resolution (rescaled if a frame differs).
        venue: the venue whose landmarks are looked for (None: decode only, every marker unknown).
        extra_dictionaries: more ArUco dictionaries to decode (reported as unknown unless used).
        qr: look for QR codes (default: when the venue has QR landmarks or no venue is given).
        thorough_qr: run the whole QR retry ladder on every frame (still photos).
    """

    def __init__(
        self,
        camera_full_res: CameraModel,
        venue: Venue | None,
        extra_dictionaries: tuple[str, ...] = (),
        qr: bool | None = None,
        thorough_qr: bool = False,
    ) -> None:
        self.camera = camera_full_res
        lms = venue.landmarks if venue is not None else ()
        self._aruco = {(lm.dictionary, lm.marker_id): lm for lm in lms if lm.kind == "aruco"}
        self._qr = {normalise_payload(lm.payload): lm for lm in lms if lm.kind == "qr"}
        names = sorted({d for d, _ in self._aruco} | set(extra_dictionaries))
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        self._detectors = [(n, cv2.aruco.ArucoDetector(aruco_dictionary(n), params)) for n in names]
        self.qr = bool(self._qr) or venue is None if qr is None else qr
        self.thorough_qr = thorough_qr

    def _camera_for(self, image: np.ndarray) -> CameraModel:
        h, w = image.shape[:2]
        if (w, h) == (self.camera.width, self.camera.height):
            return self.camera
        return self.camera.scaled(w, h)

    def decode(self, t_s: float, image_bgr: np.ndarray) -> list[MarkerDetection]:
        """Every ArUco (of the configured dictionaries) and QR marker decoded in the image."""
        gray = image_bgr if image_bgr.ndim == 2 else cv2.cvtColor(image_bgr, cv2.COLOR_BGR2GRAY)
        out: list[MarkerDetection] = []
        for name, det in self._detectors:
            corners, ids, _ = det.detectMarkers(gray)
            for c, i in zip(corners, [] if ids is None else ids.ravel()):
                pts = tuple((float(u), float(v)) for u, v in c.reshape(4, 2))
                out.append(MarkerDetection(t_s, "aruco", name, int(i), "", pts))
        if self.qr:
            for hit in decode_qr(gray, thorough=self.thorough_qr):
                out.append(MarkerDetection(t_s, "qr", "", -1, hit.payload, hit.corners_px))
        return out

    def detect(self, t_s: float, image_bgr: object) -> MarkerResult:
        """Decode markers in a frame and compute a fix for each known one."""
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
            pose = marker_pose(np.array(d.corners_px), lm.size_m, camera)
            fix = None if pose is None else _fix(t_s, lm, pose)
            if fix is not None:
                fixes.append(fix)
        return MarkerResult(tuple(dets), tuple(fixes), tuple(unknown))
