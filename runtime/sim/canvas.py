"""The venue floor as a top-down raster, rendered lazily in square tiles and cached.

Pixel grid. Global canvas pixel ``(col, row)`` has its centre at venue
``x = (col + 0.5) res``, ``y = -(row + 0.5) res`` (rows grow southwards, like an image of the
plan). Tile ``(i, j)`` holds columns ``[i N, (i+1) N)`` and rows ``[j N, (j+1) N)``.
:meth:`TileCanvas.venue_to_pixel` is that map as a 3x3 matrix.

What a tile shows: the floor texture of the nearest tape's ``surface`` (bands of
``SURFACE_BAND_M`` around each edge whose surface differs from the venue's most common one), the
two tape bands of every edge (``left`` color on the left walking from->to, the edge's ``band_width_m`` each, else the venue's;
exact shapely single-sided buffers filled with sub-pixel precision; where tapes meet each runs on by
one band width, as an installer overlaps them, so corners have no notch), tape wear (smooth value noise:
where it is high the floor shows through), and hard shadows fixed in the world (dark quadrilaterals
crossing the tapes at random angles, ~1 per 15 m of tape indoors and per 6 m outdoors). Markers are not drawn here; the frame
renderer warps their full-resolution bitmaps straight into each frame.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import cv2
import numpy as np
from shapely.geometry import LineString, Polygon

from runtime.sim.config import SimConfig
from runtime.sim.floor import render_texture, surface_for
from runtime.venue.model import Venue

__all__ = ["TAPE_BGR", "TileCanvas", "edge_line"]

#: printed tape colors as a camera sees them (BGR)
TAPE_BGR: dict[str, tuple[int, int, int]] = {
    "blue": (165, 75, 15), "yellow": (25, 205, 235), "red": (35, 35, 200), "green": (60, 150, 30),
    "white": (235, 235, 235), "orange": (20, 120, 240), "magenta": (160, 40, 190), "black": (30, 30, 30),
}
TILE_PX = 256  # [px]
SURFACE_BAND_M = 2.5  # [m] full width of an edge's own floor
_WEAR_CELL_M = 0.04  # [m]
_SHADOW_EVERY_M = {"indoor": 15.0, "outdoor": 6.0}  # [m] mean tape length between hard shadows
_TILE_BLUR_PX = 0.6  # [px] lens blur of the canvas (keeps thin joints from breaking up when sampled)


def edge_line(venue: Venue, edge_id: str) -> LineString:
    """The edge's polyline from its from-node through its points to its to-node."""
    e = venue.edge(edge_id)
    a, b = venue.node(e.from_node), venue.node(e.to_node)
    return LineString([(a.x_m, a.y_m), *e.points, (b.x_m, b.y_m)])


@dataclass(frozen=True, eq=False)
class _Shape:
    ring: np.ndarray  # (k, 2) venue coordinates
    bounds: tuple[float, float, float, float]
    value: tuple[int, int, int] | float


def _extend(line: LineString, head_m: float, tail_m: float) -> LineString:
    """The line run on straight by ``head_m`` before its start and ``tail_m`` after its end."""
    pts = np.asarray(line.coords, dtype=float)
    if len(pts) < 2 or line.length <= 0:
        return line
    d0, d1 = pts[0] - pts[1], pts[-1] - pts[-2]
    pts[0] = pts[0] + d0 / max(np.hypot(*d0), 1e-12) * head_m
    pts[-1] = pts[-1] + d1 / max(np.hypot(*d1), 1e-12) * tail_m
    return LineString(pts)


def _rings(geom) -> list[np.ndarray]:
    polys = getattr(geom, "geoms", [geom])
    return [np.asarray(p.exterior.coords) for p in polys if isinstance(p, Polygon) and not p.is_empty]


def _bounds(ring: np.ndarray) -> tuple[float, float, float, float]:
    return float(ring[:, 0].min()), float(ring[:, 1].min()), float(ring[:, 0].max()), float(ring[:, 1].max())


class TileCanvas:
    """Lazily rendered top-down floor of a venue.

    Args:
        venue: the venue; cfg: simulator settings (surface, wear, shadows); seed: the walk's seed;
        res_m: canvas pixel size [m]; cache_tiles: tiles kept in memory.
    """

    def __init__(self, venue: Venue, cfg: SimConfig, seed: int, res_m: float, cache_tiles: int = 256) -> None:
        self.venue, self.cfg, self.seed, self.res_m = venue, cfg, int(seed), float(res_m)
        self.tile_m = TILE_PX * self.res_m
        self._cache: OrderedDict[tuple[int, int], np.ndarray] = OrderedDict()
        self._capacity = int(cache_tiles)
        self.tiles_rendered = 0
        self._last_mosaic: tuple[tuple[int, int, int, int], np.ndarray] | None = None
        lines = {e.id: edge_line(venue, e.id) for e in venue.edges}
        self._lines = lines
        surfaces = {e.id: surface_for(cfg.surface or e.surface, e.environment) for e in venue.edges}
        weight: dict[str, float] = {}
        for e in venue.edges:
            weight[surfaces[e.id]] = weight.get(surfaces[e.id], 0.0) + lines[e.id].length
        outdoor = sum(lines[e.id].length for e in venue.edges if e.environment == "outdoor")
        fallback = surface_for("", "outdoor" if outdoor > 0.5 * sum(weight.values() or [0]) else "indoor")
        self.base_surface = max(weight, key=weight.get) if weight else fallback
        self._surface_bands = [
            (surfaces[e.id], np.asarray(lines[e.id].coords)) for e in venue.edges if surfaces[e.id] != self.base_surface
        ]
        self._tapes = self._tape_shapes()
        self._shadows = self._shadow_shapes(outdoor > 0.5 * sum(weight.values() or [0]))
        self.background = tuple(int(v) for v in render_texture(self.base_surface, 0, 0, 0.05, (8, 8), self.seed).mean((0, 1)))

    # ------------------------------------------------------------------ geometry

    def venue_to_pixel(self) -> np.ndarray:
        """3x3 matrix taking venue (x, y, 1) to global canvas pixel (col, row, 1)."""
        r = self.res_m
        return np.array([[1.0 / r, 0.0, -0.5], [0.0, -1.0 / r, -0.5], [0.0, 0.0, 1.0]])

    def _tape_shapes(self) -> list[_Shape]:
        shapes = []
        degree: dict[str, int] = {}
        for e in self.venue.edges:
            for n in (e.from_node, e.to_node):
                degree[n] = degree.get(n, 0) + 1
        for e in self.venue.edges:
            left, right = self.venue.edge_colors(e)
            w = self.venue.edge_band_width(e)  # its own width, else the venue's
            # where tapes meet, each runs on by a band width so a corner has no notch (as laid)
            line = _extend(self._lines[e.id], w if degree[e.from_node] > 1 else 0.0, w if degree[e.to_node] > 1 else 0.0)
            for dist, color in ((w, left), (-w, right)):
                band = line.buffer(dist, single_sided=True, cap_style="flat", join_style="mitre")
                for ring in _rings(band):
                    shapes.append(_Shape(ring, _bounds(ring), TAPE_BGR.get(color, (128, 128, 128))))
        return shapes

    def _shadow_shapes(self, outdoor: bool) -> list[_Shape]:
        if not self.cfg.shadows:
            return []
        rng = np.random.default_rng([self.seed, 11])
        dark = 0.45 if outdoor else 0.7  # [-] brightness inside a shadow
        shapes = []
        for e in self.venue.edges:
            line = self._lines[e.id]
            every_m = _SHADOW_EVERY_M["outdoor" if e.environment == "outdoor" else "indoor"]
            for _ in range(rng.poisson(line.length / every_m)):
                p = line.interpolate(rng.uniform(0, line.length))
                a = rng.uniform(0, math.pi)
                width, length = rng.uniform(0.15, 1.0), rng.uniform(2.0, 4.0)
                d, n = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
                c = np.array([p.x, p.y]) + n * rng.uniform(-0.3, 0.3)
                ring = np.array([c - d * length / 2, c + d * length / 2, c + d * length / 2 + n * width, c - d * length / 2 + n * width])
                shapes.append(_Shape(ring, _bounds(ring), dark))
        return shapes

    # ------------------------------------------------------------------ tiles

    def tile(self, i: int, j: int) -> np.ndarray:
        """The BGR tile (TILE_PX x TILE_PX) at tile index (i, j), rendered on first use."""
        key = (i, j)
        img = self._cache.get(key)
        if img is not None:
            self._cache.move_to_end(key)
            return img
        img = self._render_tile(i, j)
        self._cache[key] = img
        self.tiles_rendered += 1
        if len(self._cache) > self._capacity:
            self._cache.popitem(last=False)
        return img

    def tile_mosaic(self, col0: int, row0: int, col1: int, row1: int) -> tuple[np.ndarray, int, int]:
        """Whole tiles covering canvas pixels [row0, row1) x [col0, col1), and the global (col, row)
        of the mosaic's first pixel; the last mosaic is reused while the tile range is the same."""
        i0, i1 = col0 // TILE_PX, (col1 - 1) // TILE_PX
        j0, j1 = row0 // TILE_PX, (row1 - 1) // TILE_PX
        key = (i0, i1, j0, j1)
        if self._last_mosaic is None or self._last_mosaic[0] != key:
            img = self.mosaic(i0 * TILE_PX, j0 * TILE_PX, (i1 + 1) * TILE_PX, (j1 + 1) * TILE_PX)
            self._last_mosaic = (key, img)
        return self._last_mosaic[1], i0 * TILE_PX, j0 * TILE_PX

    def mosaic(self, col0: int, row0: int, col1: int, row1: int) -> np.ndarray:
        """Canvas pixels [row0, row1) x [col0, col1) (global indices) assembled from tiles."""
        out = np.empty((row1 - row0, col1 - col0, 3), np.uint8)
        for j in range(row0 // TILE_PX, (row1 - 1) // TILE_PX + 1):
            for i in range(col0 // TILE_PX, (col1 - 1) // TILE_PX + 1):
                t = self.tile(i, j)
                r_a, r_b = max(row0, j * TILE_PX), min(row1, (j + 1) * TILE_PX)
                c_a, c_b = max(col0, i * TILE_PX), min(col1, (i + 1) * TILE_PX)
                out[r_a - row0 : r_b - row0, c_a - col0 : c_b - col0] = t[r_a - j * TILE_PX : r_b - j * TILE_PX, c_a - i * TILE_PX : c_b - i * TILE_PX]
        return out

    def _to_tile_px(self, ring: np.ndarray, i: int, j: int) -> np.ndarray:
        col = ring[:, 0] / self.res_m - 0.5 - i * TILE_PX
        row = -ring[:, 1] / self.res_m - 0.5 - j * TILE_PX
        return np.round(np.column_stack([col, row]) * 16).astype(np.int32)

    def _tile_bounds(self, i: int, j: int, margin_m: float = 0.0) -> tuple[float, float, float, float]:
        x0, y1 = i * self.tile_m, -j * self.tile_m
        return x0 - margin_m, y1 - self.tile_m - margin_m, x0 + self.tile_m + margin_m, y1 + margin_m

    def _render_tile(self, i: int, j: int) -> np.ndarray:
        shape = (TILE_PX, TILE_PX)
        x0, y_top, res = i * self.tile_m, -j * self.tile_m, self.res_m
        floor = render_texture(self.base_surface, x0, y_top, res, shape, self.seed, j * TILE_PX, i * TILE_PX)
        bx0, by0, bx1, by1 = self._tile_bounds(i, j, SURFACE_BAND_M)
        for surface, coords in self._surface_bands:
            if coords[:, 0].max() < bx0 or coords[:, 0].min() > bx1 or coords[:, 1].max() < by0 or coords[:, 1].min() > by1:
                continue
            mask = np.zeros(shape, np.uint8)
            cv2.polylines(mask, [self._to_tile_px(coords, i, j)], False, 255, int(SURFACE_BAND_M / res), cv2.LINE_8, 4)
            if mask.any():
                other = render_texture(surface, x0, y_top, res, shape, self.seed, j * TILE_PX, i * TILE_PX)
                floor[mask > 0] = other[mask > 0]
        img = floor.copy()
        self._draw(img, self._tapes, i, j)
        if self.cfg.tape_wear > 0:
            self._wear(img, floor, i, j)
        if self._shadows:
            self._shade(img, i, j)
        return cv2.GaussianBlur(img, (3, 3), _TILE_BLUR_PX)

    def _visible(self, shapes: list[_Shape], i: int, j: int) -> list[_Shape]:
        bx0, by0, bx1, by1 = self._tile_bounds(i, j, 0.01)
        return [s for s in shapes if not (s.bounds[2] < bx0 or s.bounds[0] > bx1 or s.bounds[3] < by0 or s.bounds[1] > by1)]

    def _draw(self, img: np.ndarray, shapes: list[_Shape], i: int, j: int) -> None:
        for s in self._visible(shapes, i, j):
            cv2.fillPoly(img, [self._to_tile_px(s.ring, i, j)], s.value, cv2.LINE_AA, 4)

    def _wear(self, img: np.ndarray, floor: np.ndarray, i: int, j: int) -> None:
        tape = np.any(img != floor, axis=2)
        if not tape.any():
            return
        cells = TILE_PX * self.res_m / _WEAR_CELL_M
        n = int(math.ceil(cells)) + 2
        ci = np.floor(i * cells) + np.arange(n)
        cj = np.floor(j * cells) + np.arange(n)
        from runtime.sim.floor import _hash01  # the same stateless cell hash as the textures

        grid = _hash01(ci[None, :], cj[:, None], self.seed + 5)
        off_c, off_r = (i * cells) % 1.0, (j * cells) % 1.0
        m = np.array([[cells / TILE_PX, 0, off_c], [0, cells / TILE_PX, off_r]], np.float32)
        noise = cv2.warpAffine(grid, m, (TILE_PX, TILE_PX), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_REFLECT)
        threshold = 1.0 - self.cfg.tape_wear
        alpha = np.clip((noise - threshold) / 0.15, 0.0, 0.75) * tape
        img[:] = (img * (1.0 - alpha[:, :, None]) + floor * alpha[:, :, None]).astype(np.uint8)

    def _shade(self, img: np.ndarray, i: int, j: int) -> None:
        for s in self._visible(self._shadows, i, j):
            mask = np.zeros(img.shape[:2], np.uint8)
            cv2.fillPoly(mask, [self._to_tile_px(s.ring, i, j)], 255, cv2.LINE_8, 4)
            sel = mask > 0
            img[sel] = (img[sel] * s.value).astype(np.uint8)
