"""Synthetic frames with no tape in them (issue 18): what a tape detector must call "not visible".

Used by the tests and by ``arianna vision --eval-labels`` (a labels file's ``synthetic:`` items).

Each is seeded and 640x480 BGR: a black screen (a dark monitor with faint noise and a reflection
gradient), uniform random noise, a terrazzo-like floor (stone chips of many colours in a grey
binder), a wood-like floor (planks with grain in browns and ambers, like the real glossy floors),
and OpenCV's desk photo with ArUco markers (../shared/data, when present).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

__all__ = ["NEGATIVES", "negative"]

W, H = 640, 480


def black_screen(rng: np.random.Generator) -> np.ndarray:
    y = np.linspace(0.0, 1.0, H)[:, None, None]
    base = 6 + 10 * y + rng.normal(0, 2.0, (H, W, 3))
    return np.clip(base, 0, 255).astype(np.uint8)


def noise(rng: np.random.Generator) -> np.ndarray:
    return rng.integers(0, 256, (H, W, 3), dtype=np.uint8)


def terrazzo(rng: np.random.Generator) -> np.ndarray:
    img = np.full((H, W, 3), 175, np.float64) + rng.normal(0, 6, (H, W, 1))
    palette = np.array([[40, 40, 45], [200, 200, 205], [60, 80, 150], [150, 120, 70], [90, 90, 95], [30, 60, 110],
                        [120, 160, 200], [70, 50, 40]], np.float64)
    for _ in range(1400):
        c = (int(rng.integers(0, W)), int(rng.integers(0, H)))
        axes = (int(rng.integers(2, 12)), int(rng.integers(2, 9)))
        colour = palette[rng.integers(0, len(palette))] + rng.normal(0, 10, 3)
        cv2.ellipse(img, c, axes, float(rng.uniform(0, 180)), 0, 360, colour.tolist(), -1)
    return np.clip(cv2.GaussianBlur(img, (3, 3), 0.8), 0, 255).astype(np.uint8)


def wood(rng: np.random.Generator) -> np.ndarray:
    """Planks along the image's vertical, grain as warped stripes, a glossy highlight."""
    y, x = np.mgrid[0:H, 0:W].astype(np.float64)
    plank = 80
    k = (x // plank).astype(int)
    phase = rng.uniform(0, 2 * np.pi, k.max() + 1)[k]
    tone = rng.uniform(0.8, 1.15, k.max() + 1)[k]
    warp = 6 * np.sin(y / 37.0 + phase) + 3 * np.sin(y / 11.0 + 2 * phase)
    grain = 0.5 + 0.5 * np.sin((x + warp) / 2.3 + phase)
    rings = 0.5 + 0.5 * np.sin(np.hypot(x - W / 2, (y - 900) * 0.2) / 9.0)
    g = 0.55 * grain + 0.45 * rings
    b = (20 + 25 * g) * tone
    gr = (70 + 55 * g) * tone
    r = (140 + 70 * g) * tone
    img = np.stack([b, gr, r], axis=2)
    img[(x % plank) < 2] *= 0.45  # the seams between planks
    glare = 120 * np.exp(-(((x - 420) / 60) ** 2 + ((y - 200) / 30) ** 2))
    img += glare[..., None]
    img += rng.normal(0, 3, img.shape)
    return np.clip(img, 0, 255).astype(np.uint8)


DESK_PHOTO = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "aruco-photos" / "singlemarkersoriginal.jpg"


def desk_photo(rng: np.random.Generator) -> np.ndarray | None:
    img = cv2.imread(str(DESK_PHOTO)) if DESK_PHOTO.is_file() else None
    return None if img is None else cv2.resize(img, (W, H), interpolation=cv2.INTER_AREA)


NEGATIVES = {"black-screen": black_screen, "noise": noise, "terrazzo": terrazzo, "wood": wood, "desk-markers": desk_photo}


def negative(name: str, seed: int = 0) -> np.ndarray | None:
    """The named negative frame (None: the desk photo's file is absent)."""
    return NEGATIVES[name](np.random.default_rng(seed))
