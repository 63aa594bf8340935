"""Venue markers as real bitmaps on the floor: ArUco (``cv2.aruco``) and QR (``cv2.QRCodeEncoder``).

Geometry. A landmark's ``size_m`` is the printed side of the code itself (the ArUco black border
included; the QR symbol without its quiet zone). It is printed on white paper with a quiet zone
(``ARUCO_MARGIN`` of the side for ArUco, 4 modules for QR, as the QR standard asks). The top edge
of the print faces ``orientation_deg`` (CCW from +x): with ``u = (cos o, sin o)`` and the print's
right ``r = (sin o, -cos o)``, bitmap pixel ``(i, j)`` of an ``n``-pixel bitmap of side ``S`` metres
lies at ``c + ((i + 0.5) / n - 0.5) S r + (0.5 - (j + 0.5) / n) S u``. :func:`bitmap_to_venue`
returns that affine map as a 3x3 matrix.

Bitmaps are made with ``PX_PER_MODULE`` pixels per module and kept with a mip pyramid, so the frame
renderer can pick a level whose pixels are about the size of an output pixel (no aliasing).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from runtime.errors import UsageError
from runtime.venue.model import Landmark

__all__ = ["ARUCO_MARGIN", "PX_PER_MODULE", "MarkerPrint", "marker_print", "bitmap_to_venue"]

ARUCO_MARGIN = 0.25  # [-] white margin on each side, as a fraction of the marker side
QR_QUIET_MODULES = 4  # [modules]
PX_PER_MODULE = 12  # [px]


@dataclass(frozen=True, eq=False)
class MarkerPrint:
    """A landmark's printed sheet: gray bitmap levels (finest first), side [m], centre and top direction."""

    landmark_id: str
    levels: tuple[np.ndarray, ...]
    side_m: float
    x_m: float
    y_m: float
    orientation_rad: float

    def level_for(self, metres_per_px: float) -> int:
        """The coarsest pyramid level whose pixels are still finer than ``metres_per_px``."""
        fine_m = self.side_m / self.levels[0].shape[0]
        k = int(math.floor(math.log2(max(metres_per_px / fine_m, 1.0))))
        return min(max(k, 0), len(self.levels) - 1)


def _aruco_bitmap(lm: Landmark) -> tuple[np.ndarray, float]:
    name = lm.dictionary or "DICT_4X4_50"
    code = getattr(cv2.aruco, name, None)
    if not isinstance(code, int):
        raise UsageError(f"landmark {lm.id}: unknown ArUco dictionary {name!r}", hint="use e.g. DICT_4X4_50")
    dictionary = cv2.aruco.getPredefinedDictionary(code)
    modules = dictionary.markerSize + 2
    if not 0 <= lm.marker_id < dictionary.bytesList.shape[0]:
        raise UsageError(f"landmark {lm.id}: marker id {lm.marker_id} is not in {name}")
    side_px = modules * PX_PER_MODULE
    marker = cv2.aruco.generateImageMarker(dictionary, lm.marker_id, side_px, borderBits=1)
    margin = int(round(ARUCO_MARGIN * side_px))
    sheet = cv2.copyMakeBorder(marker, margin, margin, margin, margin, cv2.BORDER_CONSTANT, value=255)
    return sheet, lm.size_m * (1.0 + 2.0 * ARUCO_MARGIN)


def _qr_bitmap(lm: Landmark) -> tuple[np.ndarray, float]:
    payload = lm.payload or lm.id
    raw = cv2.QRCodeEncoder.create().encode(payload)
    if raw is None or raw.size == 0:
        raise UsageError(f"landmark {lm.id}: OpenCV cannot encode the QR payload {payload!r}")
    ys, xs = np.nonzero(raw < 128)
    symbol = raw[ys.min() : ys.max() + 1, xs.min() : xs.max() + 1]
    modules = symbol.shape[0]
    big = cv2.resize(symbol, (modules * PX_PER_MODULE,) * 2, interpolation=cv2.INTER_NEAREST)
    q = QR_QUIET_MODULES * PX_PER_MODULE
    sheet = cv2.copyMakeBorder(big, q, q, q, q, cv2.BORDER_CONSTANT, value=255)
    return sheet, lm.size_m * (modules + 2 * QR_QUIET_MODULES) / modules


def marker_print(lm: Landmark) -> MarkerPrint:
    """The printed sheet of a landmark (paper white 235, ink 25, as a camera sees print)."""
    if lm.kind == "aruco":
        sheet, side = _aruco_bitmap(lm)
    elif lm.kind == "qr":
        sheet, side = _qr_bitmap(lm)
    else:
        raise UsageError(f"landmark {lm.id}: unknown kind {lm.kind!r}", hint="use aruco or qr")
    sheet = (25 + sheet.astype(np.float32) * (210.0 / 255.0)).astype(np.uint8)
    levels = [sheet]
    while levels[-1].shape[0] > 24:
        half = (levels[-1].shape[0] + 1) // 2  # resize maps the full extent, so side_m still holds
        levels.append(cv2.resize(cv2.GaussianBlur(levels[-1], (3, 3), 0.6), (half, half), interpolation=cv2.INTER_AREA))
    return MarkerPrint(lm.id, tuple(levels), side, lm.x_m, lm.y_m, math.radians(lm.orientation_deg))


def bitmap_to_venue(mp: MarkerPrint, level: int = 0) -> np.ndarray:
    """3x3 matrix taking bitmap pixel (i, j, 1) of ``level`` to venue (x, y, 1)."""
    n = mp.levels[level].shape[0]
    o = mp.orientation_rad
    up = np.array([math.cos(o), math.sin(o)])
    right = np.array([math.sin(o), -math.cos(o)])
    k = mp.side_m / n
    centre = np.array([mp.x_m, mp.y_m])
    offset = centre + (0.5 * k - 0.5 * mp.side_m) * right + (0.5 * mp.side_m - 0.5 * k) * up
    return np.array([
        [k * right[0], -k * up[0], offset[0]],
        [k * right[1], -k * up[1], offset[1]],
        [0.0, 0.0, 1.0],
    ])
