"""Draw underlays in terminal cells, dimmed, under the venue (pure: loaded underlays + view -> a backdrop).

* **An image** is sampled at two points per cell, the cell's upper and lower half (a cell is about
  twice as tall as wide, so each half is square, ``2 m_per_dot`` a side): the image is first
  shrunk with area averaging to about one pixel per half cell (cached per zoom), then warped with
  the affine map cell -> pixel of :mod:`authoring.model.underlay`. A free cell shows the two
  halves as ``▀`` (upper half in the foreground colour, lower half in the background); a cell
  holding a tape, glyph or label keeps it and gets the mean of both halves as its background.
  Colours are dimmed to :data:`DIM` of their value and laid over the map's background colour by
  their alpha (premultiplied: transparent parts are the map's own background), so tapes, glyphs
  and labels drawn over them stay readable.
* **A GeoJSON plan** is drawn as outlines in braille dots like the tapes, in :data:`OUTLINE_STYLE`,
  in cells no tape uses; a unit's name is written at its centre when it fits inside its outline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from authoring.model.underlay import LoadedUnderlay
from authoring.widgets.map_render import OUTLINE_STYLE, UNIT_LABEL_STYLE, MapView

__all__ = ["Backdrop", "backdrop", "DIM", "OUTLINE_STYLE", "UNIT_LABEL_STYLE"]

DIM = 0.38  # [-] an underlay image's colours are drawn at this fraction of their value
QUANTUM = 6  # [levels of 255] colours are rounded down to a multiple of this (invisible when this dim)
_BITS = ((0x01, 0x08), (0x02, 0x10), (0x04, 0x20), (0x40, 0x80))  # [row][col] braille dot bits


@dataclass
class Backdrop:
    """What the underlays put in each cell: ``halves`` (2 H x W x 3 uint8, upper and lower half of
    each cell) with ``covered`` (H x W, an image is there), outline dot bits and unit labels."""

    halves: np.ndarray | None = None
    covered: np.ndarray | None = None
    dots: dict[tuple[int, int], int] = field(default_factory=dict)
    labels: dict[tuple[int, int], str] = field(default_factory=dict)

    def colors(self, col: int, row: int) -> tuple[str, str] | None:
        """(upper, lower) colours of a cell as ``#rrggbb``, None where no image is drawn."""
        if self.covered is None or not self.covered[row, col]:
            return None
        top, bottom = self.halves[2 * row, col], self.halves[2 * row + 1, col]
        return _hex(top), _hex(bottom)

    def mean(self, col: int, row: int) -> str | None:
        if self.covered is None or not self.covered[row, col]:
            return None
        return _hex((self.halves[2 * row, col].astype(np.uint16) + self.halves[2 * row + 1, col]) // 2)


def _hex(rgb: np.ndarray) -> str:
    return f"#{int(rgb[0]):02x}{int(rgb[1]):02x}{int(rgb[2]):02x}"


_SHRUNK: dict[tuple[int, int], tuple[np.ndarray, float]] = {}


def _shrunk(item: LoadedUnderlay, factor: float) -> tuple[np.ndarray, float]:
    """The image shrunk by area averaging to ``1 / factor`` (factor in powers of 2, cached); (image, scale)."""
    import cv2

    level = max(int(math.floor(math.log2(factor))), 0) if factor > 1 else 0
    key = (id(item.rgba), level)
    if key not in _SHRUNK:
        img = item.rgba
        if level:
            h, w = img.shape[:2]
            img = cv2.resize(img, (max(w >> level, 1), max(h >> level, 1)), interpolation=cv2.INTER_AREA)
        if len(_SHRUNK) > 24:
            _SHRUNK.clear()
        _SHRUNK[key] = (img, img.shape[1] / item.rgba.shape[1])
    return _SHRUNK[key]


def _image(item: LoadedUnderlay, view: MapView) -> np.ndarray:
    """RGBA (premultiplied, 0..1) of the image at the centre of each half cell: (2 H) x W x 4."""
    import cv2

    u = item.underlay
    s = (u.px_per_m or 1.0) * item.scale  # rows of item.rgba per metre
    half_m = 2 * view.m_per_dot  # [m] side of a half cell
    img, k = _shrunk(item, s * half_m)
    s *= k
    r = math.radians(u.rotation_deg)
    x0, y0 = u.top_left
    # half cell (c, h) centre: x = cx + (2c + 1 - W) mpd, y = cy - (2h + 1 - 2H) mpd
    # pixel: a = s ( cos r (x - x0) + sin r (y - y0)),  b = -s (-sin r (x - x0) + cos r (y - y0))  [a right, b down]
    mpd = view.m_per_dot
    ax, ay = view.center_x_m + (1 - view.width) * mpd - x0, view.center_y_m - (1 - 2 * view.height) * mpd - y0
    dxc, dyh = 2 * mpd, -2 * mpd  # venue metres per column, per half row
    c, sn = math.cos(r), math.sin(r)
    m = np.array([
        [s * c * dxc, s * sn * dyh, s * (c * ax + sn * ay)],
        [s * sn * dxc, -s * c * dyh, s * (sn * ax - c * ay)],
    ], dtype=np.float64)
    m[:, 2] -= 0.5  # cv2 puts pixel k's value at coordinate k, the centre of [k, k + 1) in the formulas above
    return cv2.warpAffine(img, m, (view.width, 2 * view.height), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0, 0))


def _outline_dots(rings, view: MapView, dots: dict[tuple[int, int], int]) -> None:
    x_lo, y_hi = view.cell_to_venue(-1, -1)
    x_hi, y_lo = view.cell_to_venue(view.width + 1, view.height + 1)
    step_m = view.m_per_dot / 2
    for ring in rings:
        pts = np.asarray(ring, dtype=np.float64)
        if len(pts) < 2:
            continue
        a, b = pts[:-1], pts[1:]
        keep = ~((np.maximum(a[:, 0], b[:, 0]) < x_lo) | (np.minimum(a[:, 0], b[:, 0]) > x_hi)
                 | (np.maximum(a[:, 1], b[:, 1]) < y_lo) | (np.minimum(a[:, 1], b[:, 1]) > y_hi))
        a, b = a[keep], b[keep]
        if not len(a):
            continue
        n = np.maximum((np.hypot(*(b - a).T) / step_m).astype(np.int64), 1)
        seg = np.repeat(np.arange(len(a)), n + 1)
        start = np.concatenate(([0], np.cumsum(n + 1)[:-1]))
        t = (np.arange(len(seg)) - start[seg]) / n[seg]  # 0, 1/n, ..., 1 along each segment
        p = a[seg] + (b[seg] - a[seg]) * t[:, None]
        u = (p[:, 0] - view.center_x_m) / view.m_per_dot + view.width
        v = (view.center_y_m - p[:, 1]) / view.m_per_dot + 2 * view.height
        col, row = np.floor(u / 2).astype(np.int64), np.floor(v / 4).astype(np.int64)
        ok = (col >= 0) & (col < view.width) & (row >= 0) & (row < view.height - 1)
        bits = np.array(_BITS, dtype=np.int64)[v[ok].astype(np.int64) % 4, u[ok].astype(np.int64) % 2]
        for cc, rr, bb in zip(col[ok].tolist(), row[ok].tolist(), bits.tolist()):
            dots[(cc, rr)] = dots.get((cc, rr), 0) | bb


def _unit_labels(plan, view: MapView, labels: dict[tuple[int, int], str]) -> None:
    taken: set[tuple[int, int]] = set()
    for unit in sorted(plan.units, key=lambda un: -len(un.outline)):
        xs, ys = [p[0] for p in unit.outline], [p[1] for p in unit.outline]
        width_cells = (max(xs) - min(xs)) / (2 * view.m_per_dot)
        height_cells = (max(ys) - min(ys)) / (4 * view.m_per_dot)
        name = unit.name
        if width_cells < len(name) + 2 or height_cells < 1.5:
            continue
        col, row = view.venue_to_cell(*unit.centre)
        start = col - len(name) // 2
        cells = [(start + k, row) for k in range(len(name))]
        if all(0 <= c < view.width and 0 <= r < view.height - 1 and (c, r) not in taken for c, r in cells):
            labels.update(zip(cells, name))
            taken.update(cells)


def backdrop(underlays: list[LoadedUnderlay], view: MapView, base: tuple[int, int, int] = (0, 0, 0)) -> Backdrop:
    """The dimmed underlays for one view, over the map's own background colour ``base``."""
    out = Backdrop()
    images = [u for u in underlays if u.rgba is not None]
    if images:
        acc = np.zeros((2 * view.height, view.width, 4), np.float32)
        for item in images:  # later underlays over earlier ones ("over" with premultiplied alpha)
            layer = _image(item, view)
            acc = layer + acc * (1.0 - layer[:, :, 3:4])
        alpha = acc[:, :, 3]
        over = acc[:, :, :3] * (255.0 * DIM) + np.asarray(base, np.float32) * (1.0 - alpha[:, :, None])
        out.halves = (np.clip(over + 0.5, 0, 255).astype(np.uint8) // QUANTUM) * QUANTUM  # even areas: equal colours, one span
        out.covered = (alpha[0::2] > 0.05) | (alpha[1::2] > 0.05)
    for item in underlays:
        if item.plan is not None:
            _outline_dots(item.plan.rings, view, out.dots)
            _unit_labels(item.plan, view, out.labels)
    return out
