"""A uniform grid over the venue plane: which items may lie within a box, without scanning them all.

Items are points or straight segments, numbered in the order given. A point is filed in its one
cell; a segment in every cell its pieces' bounding boxes overlap (it is cut into pieces no longer
than a cell, each box widened by a hair for rounding), so in every cell it passes through.
:meth:`Grid.box` returns the numbers of the items filed in the cells the box overlaps, ascending
(the caller's original order), and so every item with a point in the box: callers then test each
exactly as they would have tested every item, and get the same result in the same order. A box
spanning more cells than the grid has occupied (and over 256) gives every item (a scan is then
cheaper than visiting the cells).

Cost: O(k + c) per query for k items near the box and c cells in it; memory O(items + cells
crossed by segments).

Example:
    >>> g = Grid.of_points([(0.0, 0.0), (10.0, 0.0), (0.5, 0.5)], cell_m=2.0)
    >>> g.box(-1.0, 1.0, -1.0, 1.0)
    [0, 2]
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["Grid"]


class Grid:
    """Items filed by cell; see the module docstring."""

    def __init__(self, cell_m: float, count: int) -> None:
        self.cell_m = float(cell_m)
        self.count = count
        self._cells: dict[tuple[int, int], list[int]] = {}

    @classmethod
    def of_points(cls, points: Sequence[tuple[float, float]], cell_m: float) -> Grid:
        """A grid of points (non-finite ones are filed nowhere: only a query giving all returns them)."""
        g = cls(cell_m, len(points))
        inv = 1.0 / g.cell_m
        for i, (x, y) in enumerate(points):
            if math.isfinite(x) and math.isfinite(y):
                g._cells.setdefault((math.floor(x * inv), math.floor(y * inv)), []).append(i)
        return g

    def add(self, index: int, x_m: float, y_m: float) -> None:
        """File one more point (numbered ``index``, which should exceed every number filed so far)."""
        self.count = max(self.count, index + 1)
        if math.isfinite(x_m) and math.isfinite(y_m):
            inv = 1.0 / self.cell_m
            self._cells.setdefault((math.floor(x_m * inv), math.floor(y_m * inv)), []).append(index)

    @classmethod
    def of_segments(cls, segments: Sequence[tuple[float, float, float, float]], cell_m: float) -> Grid:
        """A grid of segments ``(ax, ay, bx, by)``: a short one (its widened bounding box within
        2 x 2 cells) in the cells of its box, computed for all at once; a longer one piece by piece."""
        s = np.asarray(segments, dtype=float).reshape(-1, 4)
        g = cls(cell_m, len(s))
        if not len(s):
            return g
        inv = 1.0 / g.cell_m
        ax, ay, bx, by = s[:, 0], s[:, 1], s[:, 2], s[:, 3]
        hair = 1e-9 * (1.0 + np.abs(s).sum(axis=1))
        with np.errstate(invalid="ignore"):
            i0, i1 = np.floor((np.minimum(ax, bx) - hair) * inv), np.floor((np.maximum(ax, bx) + hair) * inv)
            j0, j1 = np.floor((np.minimum(ay, by) - hair) * inv), np.floor((np.maximum(ay, by) + hair) * inv)
        finite = np.isfinite(s).all(axis=1)
        short = finite & (i1 - i0 <= 1) & (j1 - j0 <= 1)
        idx = np.flatnonzero(short)
        ci = np.concatenate([i0[idx], i1[idx], i0[idx], i1[idx]]).astype(np.int64)
        cj = np.concatenate([j0[idx], j0[idx], j1[idx], j1[idx]]).astype(np.int64)
        seg = np.concatenate([idx, idx, idx, idx])
        order = np.lexsort((seg, cj, ci))
        ci, cj, seg = ci[order], cj[order], seg[order]
        keep = np.ones(len(seg), dtype=bool)  # one entry per (cell, segment): i0 == i1 or j0 == j1 repeats
        keep[1:] = (ci[1:] != ci[:-1]) | (cj[1:] != cj[:-1]) | (seg[1:] != seg[:-1])
        ci, cj, seg = ci[keep].tolist(), cj[keep].tolist(), seg[keep].tolist()
        cells = g._cells
        for c, d, k in zip(ci, cj, seg):
            cells.setdefault((c, d), []).append(k)
        for i in np.flatnonzero(finite & ~short).tolist():
            g._file_long(i, *s[i].tolist())
        return g

    def _file_long(self, i: int, ax: float, ay: float, bx: float, by: float) -> None:
        """File a long segment in every cell its pieces (no longer than a cell) touch."""
        inv = 1.0 / self.cell_m
        hair = 1e-9 * (1.0 + abs(ax) + abs(ay) + abs(bx) + abs(by))
        n = max(int(math.ceil(math.hypot(bx - ax, by - ay) * inv)), 1)
        mine: set[tuple[int, int]] = set()
        x0, y0 = ax, ay
        for k in range(1, n + 1):
            x1, y1 = (bx, by) if k == n else (ax + (bx - ax) * k / n, ay + (by - ay) * k / n)
            for ci in range(math.floor((min(x0, x1) - hair) * inv), math.floor((max(x0, x1) + hair) * inv) + 1):
                for cj in range(math.floor((min(y0, y1) - hair) * inv), math.floor((max(y0, y1) + hair) * inv) + 1):
                    mine.add((ci, cj))
            x0, y0 = x1, y1
        for c in mine:
            self._cells.setdefault(c, []).append(i)

    def box(self, x_min: float, x_max: float, y_min: float, y_max: float) -> list[int]:
        """Ascending numbers of the items that may have a point in the box (all of them for a huge
        or non-finite box)."""
        span = self.span(x_min, x_max, y_min, y_max)
        return list(range(self.count)) if span is None else self.in_span(span)

    def span(self, x_min: float, x_max: float, y_min: float, y_max: float) -> tuple[int, int, int, int] | None:
        """The cells ``(i0, i1, j0, j1)`` a box overlaps (first and last column, first and last row),
        None when :meth:`box` gives every item (a huge or non-finite box). Boxes of the same span
        give the same items: a caller may keep :meth:`in_span`'s answer by span."""
        try:
            inv = 1.0 / self.cell_m
            i0, i1 = math.floor(x_min * inv), math.floor(x_max * inv)
            j0, j1 = math.floor(y_min * inv), math.floor(y_max * inv)
        except (OverflowError, ValueError):  # an infinite or NaN bound
            return None
        if (i1 - i0 + 1) * (j1 - j0 + 1) > max(len(self._cells), 256):
            return None
        return i0, i1, j0, j1

    def in_span(self, span: tuple[int, int, int, int]) -> list[int]:
        """Ascending numbers of the items filed in the cells of a :meth:`span`."""
        i0, i1, j0, j1 = span
        cells = self._cells
        found: set[int] = set()
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                items = cells.get((i, j))
                if items:
                    found.update(items)
        return sorted(found)

    def near(self, x_m: float, y_m: float, r_m: float) -> list[int]:
        """:meth:`box` of the square of half-side ``r_m`` around a point."""
        return self.box(x_m - r_m, x_m + r_m, y_m - r_m, y_m + r_m)
