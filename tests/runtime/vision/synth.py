"""A small, exact renderer of camera frames of a floor with tapes and markers, for known answers.

World (venue-like) frame: metres, x right, y up; phone pose (x, y, yaw) with yaw = device +y
direction CCW from +x. Every (supersampled) image pixel is mapped to the floor through the
camera model's inverse homography (with optional true pitch / roll / height), then to the world;
the tape bands are classified analytically, the floor texture and marker bitmaps are sampled
with cv2.remap, and the result is area-averaged down to the camera size.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from runtime.camera import CameraModel

BGR = {
    "blue": (200, 90, 20),
    "yellow": (30, 210, 235),
    "red": (40, 40, 210),
    "green": (60, 170, 40),
    "white": (245, 245, 245),
    "black": (25, 25, 28),
}
TEXTURE_M_PER_PX = 0.005  # [m] floor texture resolution
TEXTURE_HALF_M = 5.0  # [m] texture covers [-5, 5] in x and y


@dataclass(frozen=True)
class TapeRay:
    """A straight tape piece: from (x0, y0) along bearing_rad for length_m (inf = whole line)."""

    x0: float
    y0: float
    bearing_rad: float
    left: str = "blue"
    right: str = "yellow"
    band_width_m: float = 0.05
    length_m: float = math.inf
    both_ways: bool = True  # infinite in both directions (a full line through x0, y0)


@dataclass(frozen=True)
class FloorMarker:
    """A marker bitmap lying on the floor: centre, top-side direction, printed size."""

    bitmap: np.ndarray
    x_m: float
    y_m: float
    orientation_rad: float
    size_m: float


@dataclass
class Scene:
    tapes: list[TapeRay] = field(default_factory=list)
    markers: list[FloorMarker] = field(default_factory=list)
    texture_seed: int = 0
    tiles: bool = True
    shadow_x_above: float | None = None  # world x beyond which a hard shadow darkens everything
    shadow_y_above: float | None = None  # world y beyond which a hard shadow darkens everything
    shadow_gain: float = 0.45

    def texture(self) -> np.ndarray:
        return make_texture(self.texture_seed, self.tiles)


@functools.lru_cache(maxsize=4)
def make_texture(seed: int, tiles: bool) -> np.ndarray:
    """A seeded grey-beige floor with blotches, speckles and (optionally) tile grout every 0.3 m."""
    rng = np.random.default_rng(seed)
    n = int(2 * TEXTURE_HALF_M / TEXTURE_M_PER_PX)
    low = cv2.resize(rng.normal(0, 1, (n // 25, n // 25)).astype(np.float32), (n, n), interpolation=cv2.INTER_CUBIC)
    fine = cv2.GaussianBlur(rng.normal(0, 1, (n, n)).astype(np.float32), (0, 0), 1.5)
    grey = 150 + 12 * low + 30 * fine
    if tiles:
        idx = np.arange(n) * TEXTURE_M_PER_PX
        grout = (np.abs(((idx + 0.15) % 0.3) - 0.15) > 0.145)  # ~4 mm wide grout lines
        grey[grout, :] -= 45
        grey[:, grout] -= 45
    grey = np.clip(grey, 0, 255)
    img = np.stack([grey * 0.92, grey * 0.97, grey], axis=-1)
    return img.astype(np.uint8)


def floor_points(camera: CameraModel, ss: int, pitch_rad=None, roll_rad=0.0, height_m=None):
    """Floor (right, fwd) of every supersampled pixel centre, and a hit mask."""
    w, h = camera.width * ss, camera.height * ss
    u, v = np.meshgrid((np.arange(w) + 0.5) / ss - 0.5, (np.arange(h) + 0.5) / ss - 0.5)
    g = camera.pixel_to_floor(pitch_rad, roll_rad, height_m)
    p = g @ np.vstack([u.ravel(), v.ravel(), np.ones(u.size)])
    rays = camera.camera_axes(pitch_rad, roll_rad) @ (np.linalg.inv(camera.K) @ np.vstack([u.ravel(), v.ravel(), np.ones(u.size)]))
    with np.errstate(divide="ignore", invalid="ignore"):
        r, f = p[0] / p[2], p[1] / p[2]
    hit = rays[2] < -1e-9
    return r.reshape(h, w), f.reshape(h, w), hit.reshape(h, w)


def render(camera: CameraModel, scene: Scene, x_m: float, y_m: float, yaw_rad: float, *,
           ss: int = 3, pitch_rad=None, roll_rad: float = 0.0, height_m=None, gain: float = 1.0) -> np.ndarray:
    """BGR uint8 frame of the scene seen by the phone at (x, y, yaw)."""
    r, f, hit = floor_points(camera, ss, pitch_rad, roll_rad, height_m)
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    wx = x_m + f * c + r * s
    wy = y_m + f * s - r * c
    tex = scene.texture()
    mx = ((wx + TEXTURE_HALF_M) / TEXTURE_M_PER_PX - 0.5).astype(np.float32)
    my = ((TEXTURE_HALF_M - wy) / TEXTURE_M_PER_PX - 0.5).astype(np.float32)
    img = cv2.remap(tex, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT).astype(np.float32)
    for tape in scene.tapes:
        _paint_tape(img, tape, wx, wy)
    for mk in scene.markers:
        _paint_marker(img, mk, wx, wy)
    if scene.shadow_x_above is not None:
        img[wx > scene.shadow_x_above] *= scene.shadow_gain
    if scene.shadow_y_above is not None:
        img[wy > scene.shadow_y_above] *= scene.shadow_gain
    img *= gain
    img[~hit] = (90, 90, 90)
    img = np.clip(img, 0, 255).astype(np.uint8)
    return cv2.resize(img, (camera.width, camera.height), interpolation=cv2.INTER_AREA)


def _paint_tape(img, tape: TapeRay, wx, wy) -> None:
    b = tape.bearing_rad
    dx, dy = wx - tape.x0, wy - tape.y0
    along = dx * math.cos(b) + dy * math.sin(b)
    across = dx * math.sin(b) - dy * math.cos(b)  # + to the right of the bearing
    w = tape.band_width_m
    inside = np.abs(across) <= w
    if not tape.both_ways:
        inside &= along >= -w  # start cap
    if math.isfinite(tape.length_m):
        inside &= along <= tape.length_m + w
    img[inside & (across < 0)] = BGR[tape.left]
    img[inside & (across >= 0)] = BGR[tape.right]


def _paint_marker(img, mk: FloorMarker, wx, wy) -> None:
    th = mk.orientation_rad
    dx, dy = wx - mk.x_m, wy - mk.y_m
    b = dx * math.cos(th) + dy * math.sin(th)  # along the marker's up
    a = dx * math.sin(th) - dy * math.cos(th)  # along the marker's right
    quiet = 1.4  # white margin of 20 % each side
    inq = (np.abs(a) <= quiet * mk.size_m / 2) & (np.abs(b) <= quiet * mk.size_m / 2)
    img[inq] = (250, 250, 250)
    n = mk.bitmap.shape[0]
    col = ((a / mk.size_m + 0.5) * n - 0.5).astype(np.float32)
    row = ((0.5 - b / mk.size_m) * n - 0.5).astype(np.float32)
    bm = cv2.cvtColor(mk.bitmap, cv2.COLOR_GRAY2BGR) if mk.bitmap.ndim == 2 else mk.bitmap
    vals = cv2.remap(bm, col, row, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=(250, 250, 250))
    inm = (np.abs(a) <= mk.size_m / 2) & (np.abs(b) <= mk.size_m / 2)
    img[inm] = vals[inm]


def expected_tape(tape: TapeRay, x_m: float, y_m: float, yaw_rad: float) -> tuple[float, float]:
    """(angle_rad relative to device +y, offset_m + when the tape is on the device's right)."""
    b = tape.bearing_rad
    angle = math.remainder(b - yaw_rad, 2 * math.pi)
    offset = (tape.x0 - x_m) * math.sin(b) - (tape.y0 - y_m) * math.cos(b)  # along the tape's right normal
    return angle, offset if math.cos(angle) >= 0 else -offset
