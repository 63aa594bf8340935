"""Camera frames: the floor canvas seen through the pitch homography, then what a phone camera adds.

Geometry. For a phone at floor point ``p`` with yaw ``psi``, pitch, roll and height (the true values
of that instant), venue -> floor frame is ``right = (q - p) . (sin psi, -cos psi)``,
``fwd = (q - p) . (cos psi, sin psi)``; floor -> pixel is ``CameraModel.floor_to_pixel``. A frame is
rendered at ``SS = supersample`` times the output size (default 1; pixel centres
``u_ss = SS u + (SS - 1) / 2``) as

    image_ss = warpPerspective(canvas, S H_fp T_vf C^-1)

with ``C`` the venue -> canvas map, then each marker bitmap is warped straight in (a pyramid level
matched to the pixel size so it neither aliases nor blurs), the walker's shoes are filled as floor
polygons (they swing forwards through the bottom of the image at each step), and the image is
reduced to the output size with area averaging.

Photometry (each switchable, seeded per frame from ``(seed, frame)``): a light level that drifts
slowly (sum of incommensurate sines, ``light_variation``) with vignetting and a small white-balance
cast; motion blur along the image's vertical over ``speed * exposure_s`` of floor; fingers over the
lens (``occlusions_per_min`` episodes of 0.5-2 s); Gaussian sensor noise ``sensor_noise_dn`` (grown
as the light drops); JPEG compression at ``jpeg_quality``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from runtime.camera import CameraModel
from runtime.sim.canvas import TileCanvas
from runtime.sim.config import SimConfig
from runtime.sim.markers import MarkerPrint, bitmap_to_venue

__all__ = ["FramePose", "FrameRenderer"]

_MAX_RANGE_M = 8.0  # [m] floor farther than this is drawn as the background color
_FOOT_BEHIND_M = 0.35  # [m] body (feet) behind the phone's floor point
_SHOE_BGR = (45, 40, 40)


@dataclass(frozen=True, slots=True)
class FramePose:
    """The phone at one frame: floor point [m], yaw/pitch/roll [rad], height [m], gait phase, speed."""

    t_s: float
    x_m: float
    y_m: float
    yaw_rad: float
    pitch_rad: float
    roll_rad: float
    height_m: float
    phase: float = 0.0
    speed_mps: float = 0.0


def _venue_to_floor(pose: FramePose) -> np.ndarray:
    s, c = math.sin(pose.yaw_rad), math.cos(pose.yaw_rad)
    return np.array([
        [s, -c, -(s * pose.x_m - c * pose.y_m)],
        [c, s, -(c * pose.x_m + s * pose.y_m)],
        [0.0, 0.0, 1.0],
    ])


class FrameRenderer:
    """Renders frames of one walk.

    Args:
        canvas: the venue floor; markers: printed landmarks; camera: intrinsics at output size;
        cfg: photometric switches; seed: the walk's seed; duration_s: walk length (occlusion plan).
    """

    def __init__(self, canvas: TileCanvas, markers: list[MarkerPrint], camera: CameraModel, cfg: SimConfig, seed: int, duration_s: float) -> None:
        self.canvas, self.markers, self.camera, self.cfg, self.seed = canvas, markers, camera, cfg, int(seed)
        self.ss = int(cfg.supersample)
        w, h = camera.width * self.ss, camera.height * self.ss
        self.size_ss = (w, h)
        k = float(self.ss)
        self._S = np.array([[k, 0.0, (k - 1) / 2], [0.0, k, (k - 1) / 2], [0.0, 0.0, 1.0]])
        self._corners = np.array([[0, 0, 1], [w - 1, 0, 1], [w - 1, h - 1, 1], [0, h - 1, 1], [w / 2, 0, 1]], float).T
        yy, xx = np.mgrid[0:camera.height, 0:camera.width]
        r2 = ((xx - camera.cx) / camera.width) ** 2 + ((yy - camera.cy) / camera.height) ** 2
        rng = np.random.default_rng([self.seed, 21])
        self._light_phases = rng.uniform(0, 2 * math.pi, 3)
        cast = 1.0 + 0.04 * rng.standard_normal(3)
        vignette = (1.0 - 0.35 * r2)[:, :, None] * cast[None, None, :]
        self._shading = vignette.astype(np.float32) if cfg.light_variation > 0 else None
        n_occ = rng.poisson(cfg.occlusions_per_min * duration_s / 60.0) if cfg.occlusions_per_min > 0 else 0
        self._occlusions = sorted((float(rng.uniform(0, duration_s)), float(rng.uniform(0.5, 2.0)), int(rng.integers(4)), float(rng.uniform(0.25, 0.45))) for _ in range(n_occ))
        self._noise_bank = rng.standard_normal((4, camera.height + 16, camera.width + 16, 3)).astype(np.float32) if cfg.sensor_noise_dn > 0 else None

    # ------------------------------------------------------------------ geometry

    def venue_to_image_ss(self, pose: FramePose) -> np.ndarray:
        """3x3 homography venue (x, y, 1) -> supersampled image pixel at ``pose``."""
        h_fp = self.camera.floor_to_pixel(pose.pitch_rad, pose.roll_rad, pose.height_m)
        return self._S @ h_fp @ _venue_to_floor(pose)

    def _floor(self, pose: FramePose, v2i: np.ndarray) -> np.ndarray:
        c = self.canvas
        v2c = c.venue_to_pixel()
        i2v = np.linalg.inv(v2i)
        q = i2v @ self._corners
        q = q[:2] / q[2]
        d = q - np.array([[pose.x_m], [pose.y_m]])
        far = np.hypot(d[0], d[1]) > _MAX_RANGE_M
        q[:, far] = np.array([[pose.x_m], [pose.y_m]]) + d[:, far] * (_MAX_RANGE_M / np.hypot(d[0], d[1])[far])
        px = v2c @ np.vstack([q, np.ones(q.shape[1])])
        col0, row0 = int(math.floor(px[0].min())) - 2, int(math.floor(px[1].min())) - 2
        col1, row1 = int(math.ceil(px[0].max())) + 3, int(math.ceil(px[1].max())) + 3
        src, col0, row0 = c.tile_mosaic(col0, row0, col1, row1)
        shift = np.array([[1.0, 0.0, col0], [0.0, 1.0, row0], [0.0, 0.0, 1.0]])
        m = v2i @ np.linalg.inv(v2c) @ shift
        return cv2.warpPerspective(src, m, self.size_ss, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=c.background)

    def _markers(self, img: np.ndarray, pose: FramePose, v2i: np.ndarray) -> None:
        mpp = pose.height_m / (self.camera.fx * self.ss)  # [m/px] at the floor point, supersampled
        for mp in self.markers:
            dist = math.hypot(mp.x_m - pose.x_m, mp.y_m - pose.y_m)
            if dist > 4.0:
                continue
            level = mp.level_for(0.5 * mpp * (1.0 + dist / max(pose.height_m, 0.3)))
            m = v2i @ bitmap_to_venue(mp, level)
            bgr = cv2.cvtColor(mp.levels[level], cv2.COLOR_GRAY2BGR)
            cv2.warpPerspective(bgr, m, self.size_ss, dst=img, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_TRANSPARENT)

    def _feet(self, img: np.ndarray, pose: FramePose) -> None:
        if not self.cfg.feet or pose.speed_mps < 0.05:
            return
        L = max(pose.speed_mps / max(self.cfg.cadence_hz, 0.5), 0.2)
        h_fp = self._S @ self.camera.floor_to_pixel(pose.pitch_rad, pose.roll_rad, pose.height_m)
        t = np.linspace(0, 2 * math.pi, 24)
        for side, shift in ((-0.11, 0.0), (0.11, 0.5)):
            u = (pose.phase / 2.0 + shift) % 1.0
            rel = L / 2 - 2 * L * u if u < 0.5 else -L / 2 + L * (3 * (2 * u - 1) ** 2 - 2 * (2 * u - 1) ** 3)
            fwd = -_FOOT_BEHIND_M + rel + 0.13 * np.cos(t)
            right = side + 0.05 * np.sin(t)
            p = h_fp @ np.vstack([right, fwd, np.ones_like(t)])
            if np.any(p[2] <= 1e-6):
                continue
            pts = (p[:2] / p[2]).T
            cv2.fillPoly(img, [np.round(pts * 16).astype(np.int32)], _SHOE_BGR, cv2.LINE_AA, 4)

    # ------------------------------------------------------------------ photometry

    def _light(self, t_s: float) -> float:
        a = self.cfg.light_variation
        ph = self._light_phases
        wave = (math.sin(0.21 * t_s + ph[0]) + 0.6 * math.sin(0.057 * t_s + ph[1]) + 0.3 * math.sin(1.3 * t_s + ph[2])) / 1.9
        return 1.0 + a * wave

    def _occlude(self, img: np.ndarray, t_s: float) -> None:
        for t0, dur, corner, size in self._occlusions:
            if t0 <= t_s < t0 + dur:
                h, w = img.shape[:2]
                cx, cy = (0 if corner in (0, 3) else w), (0 if corner in (0, 1) else h)
                mask = np.zeros((h, w), np.float32)
                cv2.ellipse(mask, (cx, cy), (int(size * w * 1.3), int(size * h * 1.6)), 30.0 * corner, 0, 360, 1.0, -1)
                mask = cv2.GaussianBlur(mask, (0, 0), max(w, h) * 0.03)[:, :, None]
                skin = np.array([90, 120, 190], np.float32)
                img[:] = (img * (1 - mask) + skin * mask).astype(np.uint8)

    def _photometry(self, img: np.ndarray, pose: FramePose, index: int, compress: bool = True) -> np.ndarray:
        cfg = self.cfg
        if cfg.motion_blur and pose.speed_mps > 0.05:
            mpp = pose.height_m / self.camera.fy / max(math.cos(pose.pitch_rad), 0.3)
            k = int(round(pose.speed_mps * cfg.exposure_s / mpp))
            if k >= 2:
                img = cv2.blur(img, (1, k))
        self._occlude(img, pose.t_s)
        gain = self._light(pose.t_s) if self._shading is not None else 1.0
        if self._shading is not None or self._noise_bank is not None:
            out = img * self._shading * np.float32(gain) if self._shading is not None else img.astype(np.float32)
            if self._noise_bank is not None:
                rng = np.random.default_rng([self.seed, 31, index])
                b, dy, dx = int(rng.integers(4)), int(rng.integers(16)), int(rng.integers(16))
                h, w = img.shape[:2]
                sigma = np.float32(cfg.sensor_noise_dn / math.sqrt(max(gain, 0.2)))
                out += self._noise_bank[b, dy : dy + h, dx : dx + w] * sigma
            img = np.clip(out, 0, 255, out=out).astype(np.uint8)
        if compress and cfg.jpeg_quality > 0:
            ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, int(cfg.jpeg_quality)])
            if ok:
                img = cv2.imdecode(buf, cv2.IMREAD_COLOR)
        return img

    # ------------------------------------------------------------------ frames

    def render(self, pose: FramePose, index: int, compress: bool = True) -> np.ndarray:
        """The BGR uint8 frame (camera height x width) seen at ``pose``.

        ``compress=False`` leaves out the JPEG step (for writers that compress the frame themselves).
        """
        v2i = self.venue_to_image_ss(pose)
        img = self._floor(pose, v2i)
        self._markers(img, pose, v2i)
        self._feet(img, pose)
        if self.ss != 1:
            img = cv2.resize(img, (self.camera.width, self.camera.height), interpolation=cv2.INTER_AREA)
        return self._photometry(img, pose, index, compress)
