"""Pinhole camera looking at the floor: the pitch homography shared by the simulator and vision.

Frames. The *floor frame* of the phone has its origin at the camera's floor point (straight below
the camera), ``right`` along device +x projected on the floor, ``fwd`` along device +y projected
on the floor (the walking direction), z up. The camera is at height ``h`` above that origin.

The phone is held screen up and pitched by ``theta`` (top edge raised) and rolled by ``phi``
(about device y). With ``R = Rx(theta) @ Ry(phi)`` the device axes in the floor frame are the
columns of R. The rear camera looks along device -z; OpenCV camera axes are
``x_c = +x_dev`` (image u), ``y_c = -y_dev`` (image v grows towards device -y) and
``z_c = -z_dev``, i.e. ``C = R @ diag(1, -1, -1)``. A floor point ``P = (right, fwd, 0)`` maps to

    p_c = C^T (P - (0, 0, h)),      (u, v) = (fx * x_c / z_c + cx, fy * y_c / z_c + cy)

which on the plane z = 0 is the homography ``H = K [C^T e1, C^T e2, -h C^T e3]``. For pitch 0 the
camera looks straight down and the walking direction is the top of the image.

Lens distortion (OpenCV's model: ``k1, k2, p1, p2[, k3, ...]``, ``dist``) is applied to points,
never to whole images: :meth:`CameraModel.undistort_pixels` maps measured pixels to the ideal
pinhole pixels the homography above works in (the floor grid's pixels, marker corners). Without
a calibration a camera gets :func:`camera_from_fov`: square pixels, the principal point in the
middle and a diagonal field of view (the default's 77.3 deg is the 192x144 model's ``fx = 150``),
so that a portrait or odd-sized frame is never given stretched intrinsics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import cv2
import numpy as np

__all__ = ["DEFAULT_CAMERA", "DEFAULT_DIAGONAL_FOV_DEG", "CameraModel", "NominalGeometry", "camera_from_fov",
           "nominal_geometry"]

DEFAULT_DIAGONAL_FOV_DEG = 2.0 * math.degrees(math.atan(120.0 / 150.0))  # [deg] 77.3: fx 150 at 192x144


@dataclass(frozen=True, slots=True)
class CameraModel:
    """Intrinsics plus the phone's nominal height and pitch.

    Attributes:
        width, height: image size [px].
        fx, fy, cx, cy: pinhole intrinsics [px].
        height_m: camera height above the floor [m].
        pitch_deg: tilt of the phone's top edge above horizontal [deg] (0 = flat, looking down).
        dist: OpenCV distortion coefficients (k1, k2, p1, p2[, k3...]); empty for an ideal pinhole.
    """

    width: int = 192
    height: int = 144
    fx: float = 150.0
    fy: float = 150.0
    cx: float = 95.5
    cy: float = 71.5
    height_m: float = 1.1
    pitch_deg: float = 20.0
    dist: tuple[float, ...] = ()

    # ------------------------------------------------------------------ construction

    def scaled(self, width: int, height: int) -> "CameraModel":
        """The same camera at another image size (intrinsics scaled, pose and distortion kept).

        Distortion coefficients act on normalised coordinates, so they do not change with the size.
        """
        sx, sy = width / self.width, height / self.height
        return replace(
            self,
            width=int(width),
            height=int(height),
            fx=self.fx * sx,
            fy=self.fy * sy,
            cx=(self.cx + 0.5) * sx - 0.5,
            cy=(self.cy + 0.5) * sy - 0.5,
        )

    def with_pose(self, *, height_m: float | None = None, pitch_deg: float | None = None) -> "CameraModel":
        """The same intrinsics held at another height or pitch."""
        return replace(
            self,
            height_m=self.height_m if height_m is None else float(height_m),
            pitch_deg=self.pitch_deg if pitch_deg is None else float(pitch_deg),
        )

    def fitted(self, width: int, height: int) -> "CameraModel":
        """This calibration at a frame size of the same aspect ratio (uniform scale, never stretched).

        Raises:
            ValueError: the frame's aspect ratio differs from the calibration's by more than 1 %
                (a crop or a rotated frame: the intrinsics do not apply).
        """
        if (width, height) == (self.width, self.height):
            return self
        if abs(width * self.height - height * self.width) > 0.01 * width * self.height:
            raise ValueError(f"the camera is calibrated at {self.width}x{self.height}, the frames are {width}x{height} "
                             "(another aspect ratio: a crop or a rotated frame)")
        return self.scaled(width, height)

    @property
    def distorted(self) -> bool:
        """Whether the lens model has any non-zero distortion coefficient."""
        return any(c != 0.0 for c in self.dist)

    def undistort_pixels(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Measured pixels -> the ideal pinhole pixels of the same rays (unchanged without distortion)."""
        u = np.asarray(u, np.float64)
        v = np.asarray(v, np.float64)
        if not self.distorted:
            return u, v
        pts = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
        out = cv2.undistortPoints(pts, self.K, np.asarray(self.dist, np.float64), None, None, self.K,
                                  (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 20, 1e-6)).reshape(-1, 2)
        return out[:, 0].reshape(u.shape), out[:, 1].reshape(v.shape)

    def distort_pixels(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Ideal pinhole pixels -> where the lens puts them in the image (unchanged without distortion)."""
        u = np.asarray(u, np.float64)
        v = np.asarray(v, np.float64)
        if not self.distorted:
            return u, v
        rays = np.stack([(u.ravel() - self.cx) / self.fx, (v.ravel() - self.cy) / self.fy, np.ones(u.size)], axis=1)
        out, _ = cv2.projectPoints(rays.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), self.K,
                                   np.asarray(self.dist, np.float64))
        out = out.reshape(-1, 2)
        return out[:, 0].reshape(u.shape), out[:, 1].reshape(v.shape)

    @property
    def K(self) -> np.ndarray:
        """3x3 intrinsic matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    # ------------------------------------------------------------------ geometry

    def camera_axes(self, pitch_rad: float | None = None, roll_rad: float = 0.0) -> np.ndarray:
        """Columns: OpenCV camera axes (x_c, y_c, z_c) expressed in the floor frame."""
        if pitch_rad is None and roll_rad == 0.0:
            return nominal_geometry(self).axes.copy()
        return self._camera_axes(pitch_rad, roll_rad)

    def _camera_axes(self, pitch_rad: float | None, roll_rad: float) -> np.ndarray:
        th = math.radians(self.pitch_deg) if pitch_rad is None else pitch_rad
        c, s = math.cos(th), math.sin(th)
        rx = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
        cr, sr = math.cos(roll_rad), math.sin(roll_rad)
        ry = np.array([[cr, 0.0, sr], [0.0, 1.0, 0.0], [-sr, 0.0, cr]])
        return rx @ ry @ np.diag([1.0, -1.0, -1.0])

    def floor_to_pixel(
        self, pitch_rad: float | None = None, roll_rad: float = 0.0, height_m: float | None = None
    ) -> np.ndarray:
        """Homography H (3x3) taking floor (right_m, fwd_m, 1) to pixel (u, v, 1) up to scale."""
        if pitch_rad is None and roll_rad == 0.0 and height_m is None:
            return nominal_geometry(self).floor_to_pixel.copy()
        return self._floor_to_pixel(pitch_rad, roll_rad, height_m)

    def _floor_to_pixel(self, pitch_rad: float | None, roll_rad: float, height_m: float | None) -> np.ndarray:
        h = self.height_m if height_m is None else height_m
        ct = self._camera_axes(pitch_rad, roll_rad).T
        m = np.column_stack([ct[:, 0], ct[:, 1], -h * ct[:, 2]])
        return self.K @ m

    def pixel_to_floor(
        self, pitch_rad: float | None = None, roll_rad: float = 0.0, height_m: float | None = None
    ) -> np.ndarray:
        """Inverse homography: pixel (u, v, 1) to floor (right_m, fwd_m, 1) up to scale."""
        if pitch_rad is None and roll_rad == 0.0 and height_m is None:
            return nominal_geometry(self).pixel_to_floor.copy()
        return np.linalg.inv(self._floor_to_pixel(pitch_rad, roll_rad, height_m))

    def project(self, right_m: np.ndarray, fwd_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Project floor points with the nominal pose.

        Returns:
            (u, v, in_front): pixel coordinates and a mask of points in front of the camera.
        """
        p = nominal_geometry(self).floor_to_pixel @ np.vstack([np.ravel(right_m), np.ravel(fwd_m), np.ones(np.size(right_m))])
        w = p[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            return p[0] / w, p[1] / w, w > 1e-9

    def unproject(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Floor points (right_m, fwd_m) seen at pixels (u, v), and a mask of rays that hit the floor."""
        geo = nominal_geometry(self)
        pix = np.vstack([np.ravel(u), np.ravel(v), np.ones(np.size(u))])
        p = geo.pixel_to_floor @ pix
        w = p[2]
        # a ray hits the floor when its direction has a negative z component in the floor frame
        rays = geo.pixel_to_ray @ pix
        with np.errstate(divide="ignore", invalid="ignore"):
            return p[0] / w, p[1] / w, rays[2] < -1e-9

    def metres_per_pixel_at(self, fwd_m: float) -> float:
        """Approximate floor size of one pixel at ``fwd_m`` ahead on the centre line [m/px]."""
        u0, v0, _ = self.project(np.array([0.0]), np.array([fwd_m]))
        u1, _, _ = self.project(np.array([0.01]), np.array([fwd_m]))
        return 0.01 / max(abs(float(u1[0] - u0[0])), 1e-9)


@dataclass(frozen=True, slots=True, eq=False)
class NominalGeometry:
    """A camera's matrices at its nominal pose, computed once (read-only arrays; do not modify).

    Attributes:
        axes: camera axes in the floor frame (columns), as ``camera_axes()``.
        floor_to_pixel, pixel_to_floor: the homography and its inverse, as the methods give them.
        pixel_to_ray: ``axes @ K^-1``: pixel (u, v, 1) to its ray direction in the floor frame.
        up_cam: the floor's up direction in camera axes (``axes^T e_z``).
    """

    axes: np.ndarray
    floor_to_pixel: np.ndarray
    pixel_to_floor: np.ndarray
    pixel_to_ray: np.ndarray
    up_cam: np.ndarray


@lru_cache(maxsize=64)
def nominal_geometry(camera: CameraModel) -> NominalGeometry:
    """The nominal-pose matrices of ``camera``, cached per camera model (frames reuse them)."""
    axes = camera._camera_axes(None, 0.0)
    h = camera._floor_to_pixel(None, 0.0, None)
    arrays = (axes, h, np.linalg.inv(h), axes @ np.linalg.inv(camera.K), axes.T @ np.array([0.0, 0.0, 1.0]))
    for a in arrays:
        a.flags.writeable = False
    return NominalGeometry(*arrays)


def camera_from_fov(width: int, height: int, diagonal_fov_deg: float = DEFAULT_DIAGONAL_FOV_DEG,
                    height_m: float = 1.1, pitch_deg: float = 20.0) -> CameraModel:
    """An uncalibrated camera: square pixels, centred principal point, the given diagonal field of view."""
    if not 1.0 < diagonal_fov_deg < 179.0:
        raise ValueError(f"diagonal field of view must be between 1 and 179 deg, got {diagonal_fov_deg}")
    f = 0.5 * math.hypot(width, height) / math.tan(math.radians(diagonal_fov_deg) / 2.0)
    return CameraModel(int(width), int(height), f, f, (width - 1) / 2.0, (height - 1) / 2.0, height_m, pitch_deg)


DEFAULT_CAMERA = CameraModel()
