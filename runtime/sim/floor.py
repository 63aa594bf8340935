"""Floor textures with the regular patterns that fool a tape detector: tiles, planks, pavement, carpet.

Every texture is a pure function of venue coordinates, so adjacent canvas bands join seamlessly and
a seed gives the same floor every time. A canvas pixel ``(col, row)`` of a band starting at
``(x0_m, y_top_m)`` covers the venue point ``x = x0 + (col + 0.5) res``, ``y = y_top - (row + 0.5) res``.

* ``tiles``: square tiles (0.3-0.6 m) with dark grout lines (4 mm), per-tile tone, fine speckle;
* ``wood``: planks 0.14 m wide and 1.2 m long in staggered rows, grain stripes, dark joints;
* ``pavement``: outdoor pavers 0.2 x 0.1 m in running bond, gravel noise, wide dark joints;
* ``carpet``: fine high-frequency fibre noise, low-contrast 5 cm pattern;
* ``concrete``: smooth grey with stains and expansion joints every 2 m;
* ``stone``: large pale slabs (0.6 x 0.4 m) with soft veins and thin joints.

Other names found in venue files are mapped by :data:`SURFACE_ALIASES` (``marble`` -> stone,
``parquet`` -> wood, ...); an unknown name falls back to the environment's default.

Per-cell randomness comes from an integer hash of the cell indices and the seed (no state).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = ["SURFACES", "SURFACE_ALIASES", "default_surface", "surface_for", "render_texture"]

SURFACES = ("tiles", "wood", "pavement", "carpet", "concrete", "stone")
SURFACE_ALIASES = {
    "tile": "tiles", "ceramic": "tiles", "terrazzo": "tiles", "marble": "stone", "granite": "stone",
    "slab": "stone", "parquet": "wood", "planks": "wood", "laminate": "wood", "floorboards": "wood",
    "paving": "pavement", "pavers": "pavement", "cobbles": "pavement", "asphalt": "concrete",
    "cement": "concrete", "rug": "carpet", "linoleum": "concrete",
}
_NOISE_TILE_PX = 257  # [px] side of the periodic speckle patch (prime, so no visible grid)


def default_surface(environment: str) -> str:
    """The floor assumed when an edge names none: tiles indoors, pavement outdoors."""
    return "pavement" if environment == "outdoor" else "tiles"


def surface_for(name: str, environment: str) -> str:
    """The texture drawn for an edge's ``surface`` name in its ``environment``."""
    key = (name or "").strip().lower()
    if key in SURFACES:
        return key
    return SURFACE_ALIASES.get(key, default_surface(environment))


def _hash01(i: np.ndarray, j: np.ndarray, salt: int) -> np.ndarray:
    """Deterministic pseudo-random value in [0, 1) per integer cell (i, j)."""
    h = (i.astype(np.int64) * 73856093) ^ (j.astype(np.int64) * 19349663) ^ (salt * 83492791)
    h = (h ^ (h >> 13)) * 1274126177
    h = h ^ (h >> 16)
    return (h & 0xFFFFFF).astype(np.float32) / float(0x1000000)


@lru_cache(maxsize=8)
def _speckle_patch(seed: int) -> np.ndarray:
    return np.random.default_rng([seed, 7]).standard_normal((_NOISE_TILE_PX, _NOISE_TILE_PX)).astype(np.float32)


def _speckle(rows: np.ndarray, cols: np.ndarray, seed: int, scale: float) -> np.ndarray:
    patch = _speckle_patch(int(seed))
    return patch[np.ix_(rows % _NOISE_TILE_PX, cols % _NOISE_TILE_PX)] * np.float32(scale)


def _grid(x0_m: float, y_top_m: float, res_m: float, shape: tuple[int, int], row0: int, col0: int):
    rows = np.arange(shape[0]) + row0
    cols = np.arange(shape[1]) + col0
    x = (x0_m + (np.arange(shape[1]) + 0.5) * res_m)[None, :]
    y = (y_top_m - (np.arange(shape[0]) + 0.5) * res_m)[:, None]
    return x, y, rows, cols


def _tiles(x, y, seed, res_m):
    size = 0.3 + 0.3 * float(np.random.default_rng([seed, 1]).random())
    i, j = np.floor(x / size), np.floor(y / size)
    tone = 0.93 + 0.1 * _hash01(i, j, seed)
    fx, fy = x / size - i, y / size - j
    grout_w = max(0.004, res_m) / size
    grout = (fx < grout_w) | (fy < grout_w)
    base = np.array([200.0, 205.0, 210.0], np.float32)
    return base, tone, grout, np.float32(0.45)


def _wood(x, y, seed, res_m):
    width, length = 0.14, 1.2
    j = np.floor(y / width)
    shift = _hash01(j, j * 0 + 3, seed) * length
    xs = x + shift
    i = np.floor(xs / length)
    tone = 0.85 + 0.25 * _hash01(i, j, seed)
    grain = 0.06 * np.sin(2 * np.pi * (y / 0.011 + 3.0 * np.sin(xs / 0.37 + j)))
    fx, fy = xs / length - i, y / width - j
    joint = (fy < max(0.002, res_m) / width) | (fx < max(0.002, res_m) / length)
    base = np.array([70.0, 115.0, 160.0], np.float32)
    return base, tone + grain, joint, np.float32(0.55)


def _pavement(x, y, seed, res_m):
    w, h = 0.2, 0.1
    j = np.floor(y / h)
    xs = x + (j % 2) * (w / 2)
    i = np.floor(xs / w)
    tone = 0.8 + 0.35 * _hash01(i, j, seed)
    fx, fy = xs / w - i, y / h - j
    joint_w = max(0.008, res_m)
    joint = (fx < joint_w / w) | (fy < joint_w / h)
    base = np.array([135.0, 145.0, 150.0], np.float32)
    return base, tone, joint, np.float32(0.5)


def _carpet(x, y, seed, res_m):
    i, j = np.floor(x / 0.05), np.floor(y / 0.05)
    tone = 0.95 + 0.05 * ((i + j) % 2)
    base = np.array([90.0, 80.0, 120.0], np.float32)
    return base, tone, np.zeros(np.broadcast(x, y).shape, bool), np.float32(0.8)


def _concrete(x, y, seed, res_m):
    tone = 0.92 + 0.08 * np.sin(x / 0.9 + 2.0 * np.sin(y / 1.3)) * np.sin(y / 0.7)
    fx, fy = x / 2.0 - np.floor(x / 2.0), y / 2.0 - np.floor(y / 2.0)
    joint = (fx < max(0.005, res_m) / 2.0) | (fy < max(0.005, res_m) / 2.0)
    base = np.array([165.0, 168.0, 170.0], np.float32)
    return base, tone, joint, np.float32(0.6)


def _stone(x, y, seed, res_m):
    w, h = 0.6, 0.4
    j = np.floor(y / h)
    xs = x + (j % 2) * (w / 3)
    i = np.floor(xs / w)
    tone = 0.92 + 0.08 * _hash01(i, j, seed)
    wave = np.abs(np.sin(xs / 0.21 + 2.5 * np.sin(y / 0.17 + 3.0 * i) + 1.7 * j))
    vein = -0.12 * (wave < 0.03) * (_hash01(i, j, seed + 1) > 0.5)  # thin dark veins on half the slabs
    fx, fy = xs / w - i, y / h - j
    joint = (fx < max(0.002, res_m) / w) | (fy < max(0.002, res_m) / h)
    base = np.array([190.0, 200.0, 212.0], np.float32)
    return base, tone + vein, joint, np.float32(0.7)


_MAKERS = {"tiles": _tiles, "wood": _wood, "pavement": _pavement, "carpet": _carpet, "concrete": _concrete, "stone": _stone}
_SPECKLE = {"tiles": 6.0, "wood": 5.0, "pavement": 18.0, "carpet": 22.0, "concrete": 9.0, "stone": 5.0}  # [DN]


def render_texture(
    surface: str, x0_m: float, y_top_m: float, res_m: float, shape: tuple[int, int], seed: int,
    row0: int = 0, col0: int = 0,
) -> np.ndarray:
    """A BGR uint8 image (shape) of ``surface`` covering the band at ``(x0_m, y_top_m)``.

    Args:
        surface: one of :data:`SURFACES`.
        res_m: canvas pixel size [m]; row0, col0: the band's offset in the whole canvas (for the
            periodic speckle, so that bands join).
    """
    if surface not in _MAKERS:
        raise ValueError(f"unknown floor surface {surface!r}; use one of {', '.join(SURFACES)}")
    x, y, rows, cols = _grid(x0_m, y_top_m, res_m, shape, row0, col0)
    base, tone, lines, line_dark = _MAKERS[surface](x, y, seed, res_m)
    tone = np.broadcast_to(tone, shape).astype(np.float32)
    tone = np.where(np.broadcast_to(lines, shape), tone * line_dark, tone)
    img = tone[:, :, None] * base[None, None, :]
    img += _speckle(rows, cols, seed, _SPECKLE[surface])[:, :, None]
    return np.clip(img, 0, 255).astype(np.uint8)
