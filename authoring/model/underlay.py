"""Underlays: the floor plans a venue lists (:class:`~runtime.venue.model.Underlay`), read for drawing,
placed, and added to a venue folder.

**Placing an image.** With ``s = px_per_m``, ``(x0, y0) = top_left`` and ``r = rotation_deg``
(CCW), image pixel ``(u, v)`` (u right, v down, the corner of pixel (0, 0) at u = v = 0) lies at

    (x, y) = (x0, y0) + R(r) (u / s, -v / s),

and the inverse is ``(u, -v) = s R(-r) ((x, y) - (x0, y0))``. Two reference points (pixels
``p1, p2`` seen in the image, venue points ``q1, q2`` measured on site) give ``s = |p1' - p2'| /
|q1 - q2|`` and ``r = angle(q2 - q1) - angle(p2' - p1')`` with ``p' = (u, -v)``, then
``top_left = q1 - R(r) p1' / s``: a similarity, the plan neither mirrored nor sheared.

**A floor_info.json beside the image** (the indoor-location-competition format, ``{"map_info":
{"width": W, "height": H}}`` in metres, the image spanning the floor) gives ``s = image width / W``
and ``top_left = (0, H)``: the floor's south-west corner at the venue origin.

Files are read here and only here (the map widgets get arrays and shapes); a file that cannot
be drawn gives a :class:`LoadedUnderlay` with the reason in ``error``, never an exception.
"""

from __future__ import annotations

import json
import math
import struct
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from authoring.errors import EditError
from authoring.plan import Plan
from runtime.imagesize import header_size
from runtime.venue.model import Underlay, Venue

__all__ = ["LoadedUnderlay", "load_underlays", "pixel_to_venue", "venue_to_pixel", "from_two_points",
           "floor_info_placement", "add_underlay_file", "set_underlay", "image_size", "PLANS_DIR", "MAX_SIDE_PX"]

PLANS_DIR = "plans"  # where a plan from outside the venue folder is copied
MAX_SIDE_PX = 4096  # [px] a larger image is drawn from a copy shrunk to this side (the terminal shows far less)
MAX_IMAGE_BYTES = 64 * 1024 * 1024  # [bytes] a larger file is not read
MAX_IMAGE_PIXELS = 100_000_000  # [px] a larger image (by its header) is not decoded: 400 MB of RGBA


@dataclass(frozen=True)
class LoadedUnderlay:
    """One underlay ready to draw: ``rgba`` (float32, premultiplied, 0..1, shrunk by ``scale``) for an
    image, ``plan`` for a GeoJSON plan, or ``error`` saying why it cannot be drawn."""

    underlay: Underlay
    rgba: np.ndarray | None = None
    scale: float = 1.0  # [-] rows of ``rgba`` per image pixel (<= 1 for a shrunk copy)
    size_px: tuple[int, int] = (0, 0)  # (width, height) of the image file
    plan: Plan | None = None
    error: str = ""

    @property
    def bounds(self) -> tuple[float, float, float, float] | None:
        """(min_x, min_y, max_x, max_y) of what is drawn [m]."""
        if self.plan is not None:
            return self.plan.bounds
        if self.rgba is None:
            return None
        w, h = self.size_px
        pts = [pixel_to_venue(self.underlay, u, v) for u, v in ((0, 0), (w, 0), (0, h), (w, h))]
        return min(p[0] for p in pts), min(p[1] for p in pts), max(p[0] for p in pts), max(p[1] for p in pts)


def pixel_to_venue(u: Underlay, px: float, py: float) -> tuple[float, float]:
    """The venue point [m] of image pixel position (px right, py down)."""
    s, (x0, y0), r = u.px_per_m or 1.0, u.top_left, math.radians(u.rotation_deg)
    a, b = px / s, -py / s
    return x0 + a * math.cos(r) - b * math.sin(r), y0 + a * math.sin(r) + b * math.cos(r)


def venue_to_pixel(u: Underlay, x_m: float, y_m: float) -> tuple[float, float]:
    """The image pixel position (right, down) of a venue point [m]."""
    s, (x0, y0), r = u.px_per_m or 1.0, u.top_left, math.radians(u.rotation_deg)
    dx, dy = x_m - x0, y_m - y0
    a, b = dx * math.cos(r) + dy * math.sin(r), -dx * math.sin(r) + dy * math.cos(r)
    return a * s, -b * s


def from_two_points(p1: tuple[float, float], q1: tuple[float, float], p2: tuple[float, float], q2: tuple[float, float]) -> tuple[float, tuple[float, float], float]:
    """(px_per_m, top_left, rotation_deg) placing image pixels ``p1, p2`` at venue points ``q1, q2``.

    Raises:
        EditError: the two pixels or the two venue points coincide.
    """
    (u1, v1), (u2, v2) = p1, p2
    a1, a2 = (u1, -v1), (u2, -v2)
    dp = math.hypot(a2[0] - a1[0], a2[1] - a1[1])
    dq = math.hypot(q2[0] - q1[0], q2[1] - q1[1])
    if dp < 1.0:
        raise EditError("the two reference pixels are less than a pixel apart", hint="pick two points far apart on the plan, e.g. two corners")
    if dq < 0.01:
        raise EditError("the two reference points are at the same place in the venue", hint="give where each really is, measured on site")
    s = dp / dq
    r = math.atan2(q2[1] - q1[1], q2[0] - q1[0]) - math.atan2(a2[1] - a1[1], a2[0] - a1[0])
    x0 = q1[0] - (a1[0] * math.cos(r) - a1[1] * math.sin(r)) / s
    y0 = q1[1] - (a1[0] * math.sin(r) + a1[1] * math.cos(r)) / s
    deg = (math.degrees(r) + 180.0) % 360.0 - 180.0
    return s, (x0, y0), 0.0 if abs(deg) < 1e-9 else deg


def image_size(path: Path) -> tuple[int, int]:
    """(width, height) in pixels of a PNG/JPEG (in points of a PDF's first page).

    Raises:
        EditError: not an image (or PDF) this editor can read.
    """
    _rgba, _scale, size = _read_raster(path)
    return size


def _read_raster(path: Path) -> tuple[np.ndarray, float, tuple[int, int]]:
    """(RGBA uint8, array pixels per file pixel, (width, height) in file pixels) of an image or a PDF's first page."""
    if path.suffix.lower() == ".pdf":
        return _render_pdf(path)
    rgba = _read_image(path)
    return rgba, 1.0, (rgba.shape[1], rgba.shape[0])


def _render_pdf(path: Path) -> tuple[np.ndarray, float, tuple[int, int]]:
    """The first page of a PDF rendered on white, at most :data:`MAX_SIDE_PX` a side (pypdfium2, PDFium)."""
    import pypdfium2 as pdfium

    if not path.is_file():
        raise EditError(f"the plan {path} is not a file", hint="give a PDF file")
    if path.stat().st_size > MAX_IMAGE_BYTES:
        raise EditError(f"the plan {path} is more than {MAX_IMAGE_BYTES // 2**20} MB", hint="export the floor's page alone")
    try:
        pdf = pdfium.PdfDocument(str(path))
        try:
            if len(pdf) < 1:
                raise EditError(f"the PDF {path} has no page", hint="export the plan again")
            page = pdf[0]
            w_pt, h_pt = page.get_size()
            scale = min(MAX_SIDE_PX / max(w_pt, h_pt, 1.0), 8.0)
            bitmap = page.render(scale=scale, fill_color=(255, 255, 255, 255), rev_byteorder=True)
            rgb = np.array(bitmap.to_numpy()[:, :, :3], dtype=np.uint8)
        finally:
            pdf.close()
    except pdfium.PdfiumError as exc:
        raise EditError(f"{path} is not a PDF this editor can read ({exc})", hint="export the plan as PDF, PNG or JPEG") from None
    rgba = np.dstack([rgb, np.full(rgb.shape[:2], 255, np.uint8)])
    return rgba, rgba.shape[1] / w_pt, (int(round(w_pt)), int(round(h_pt)))


def floor_info_placement(image: Path) -> tuple[float, tuple[float, float], str] | None:
    """(px_per_m, top_left, what it came from) from a ``floor_info.json`` beside ``image``, or None."""
    info = image.parent / "floor_info.json"
    try:
        meta = json.loads(info.read_text(encoding="utf-8"))["map_info"]
        width_m, height_m = float(meta["width"]), float(meta["height"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if not (width_m > 0 and height_m > 0 and math.isfinite(width_m) and math.isfinite(height_m)):
        return None
    w_px, _h_px = image_size(image)
    return w_px / width_m, (0.0, round(height_m, 3)), f"{info.name}: the floor is {width_m:.2f} x {height_m:.2f} m"


def _declared_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) the image's header declares (before decoding it); None if not found."""
    try:
        return header_size(data)
    except struct.error:  # a header cut short
        return None


def _read_image(path: Path) -> np.ndarray:
    import cv2

    try:
        if not path.is_file():
            raise EditError(f"the plan {path} is not a file", hint="give a PNG or JPEG file")
        size = path.stat().st_size
        if size > MAX_IMAGE_BYTES:
            raise EditError(f"the plan {path} is {size // 2**20} MB, more than {MAX_IMAGE_BYTES // 2**20} MB",
                            hint="export it at a lower resolution (a few thousand pixels a side is plenty)")
        with path.open("rb") as fh:
            raw = fh.read(MAX_IMAGE_BYTES + 1)
    except OSError as exc:
        raise EditError(f"cannot read the plan {path}: {exc.strerror}", hint="check the path") from None
    declared = _declared_size(raw)
    if declared is not None and declared[0] * declared[1] > MAX_IMAGE_PIXELS:
        raise EditError(f"the plan {path} is {declared[0]} x {declared[1]} pixels, more than {MAX_IMAGE_PIXELS // 10**6} million",
                        hint="export it at a lower resolution (a few thousand pixels a side is plenty)")
    data = np.frombuffer(raw, dtype=np.uint8)
    image = cv2.imdecode(data, cv2.IMREAD_UNCHANGED) if data.size else None
    if image is None or image.ndim not in (2, 3):
        raise EditError(f"{path} is not a PNG or JPEG image this editor can read", hint="export the plan as PNG or JPEG")
    if image.dtype != np.uint8:
        image = cv2.convertScaleAbs(image, alpha=255.0 / max(float(image.max()), 1.0))
    if image.ndim == 2:
        image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGRA)
    elif image.shape[2] == 3:
        image = cv2.cvtColor(image, cv2.COLOR_BGR2BGRA)
    return cv2.cvtColor(image, cv2.COLOR_BGRA2RGBA)


def _load_image(u: Underlay, path: Path) -> LoadedUnderlay:
    import cv2

    rgba, raster_scale, size = _read_raster(path)
    h, w = rgba.shape[:2]
    scale = min(1.0, MAX_SIDE_PX / max(w, h))
    if scale < 1.0:
        rgba = cv2.resize(rgba, (max(int(w * scale), 1), max(int(h * scale), 1)), interpolation=cv2.INTER_AREA)
    f = rgba.astype(np.float32) / 255.0
    f[:, :, :3] *= f[:, :, 3:4]  # premultiplied: averaging never bleeds the colour of transparent pixels
    return LoadedUnderlay(u, rgba=f, scale=scale * raster_scale, size_px=size)


def _load_plan(u: Underlay, path: Path, venue: Venue) -> LoadedUnderlay:
    from authoring.geojson import read_geojson
    from authoring.plan import read_plan

    return LoadedUnderlay(u, plan=read_plan(read_geojson(path), venue.geo, source=u.file))


_CACHE: dict[tuple, LoadedUnderlay] = {}


def load_underlays(venue: Venue, folder: Path) -> list[LoadedUnderlay]:
    """Every underlay of ``venue`` read from ``folder`` (cached while the file and its placement stay the same)."""
    from runtime.errors import AriannaError

    out = []
    for u in venue.underlays:
        path = folder / u.file
        try:
            if not path.resolve().is_relative_to(folder.resolve()):
                out.append(LoadedUnderlay(u, error="it leads outside the venue folder; put the file itself in the folder"))
                continue
            if not path.is_file():
                out.append(LoadedUnderlay(u, error="no such file in the venue folder" if not path.exists() else "not a plain file"))
                continue
            stat = path.stat()
            key = (str(path.resolve()), stat.st_mtime_ns, stat.st_size, u, venue.geo if u.kind == "geojson" else None)
        except OSError as exc:
            out.append(LoadedUnderlay(u, error=f"{u.file}: {exc.strerror or exc}"))
            continue
        if key not in _CACHE:
            try:
                if u.kind == "image":
                    if not u.px_per_m or not math.isfinite(u.px_per_m) or u.px_per_m <= 0:
                        raise EditError("no pixels-per-metre scale", hint="set it with U")
                    loaded = _load_image(u, path)
                elif u.kind == "geojson":
                    loaded = _load_plan(u, path, venue)
                else:
                    loaded = LoadedUnderlay(u, error="not a PNG/JPEG image, a PDF or a GeoJSON plan")
            except AriannaError as exc:
                loaded = LoadedUnderlay(u, error=str(exc))
            if len(_CACHE) > 16:
                _CACHE.clear()
            _CACHE[key] = loaded
        out.append(_CACHE[key])
    return out


def add_underlay_file(folder: Path, source: Path) -> str:
    """The path of ``source`` relative to the venue ``folder``; a file outside it is first copied to ``plans/``.

    Raises:
        EditError: the file does not exist, or a different file of that name is already in plans/.
    """
    from runtime.fsio import atomic_write_bytes

    source = source.expanduser()
    if not source.is_absolute():
        source = (folder / source) if (folder / source).is_file() else source.resolve()
    if not source.is_file():
        raise EditError(f"no file {source}", hint="give the plan's path: inside the venue folder, or anywhere (it is then copied in)")
    try:
        return source.resolve().relative_to(folder.resolve()).as_posix()
    except ValueError:
        pass
    from authoring.errors import disk_error

    name = "".join(c if c.isalnum() or c in "-_." else "_" for c in source.name)[:120] or "plan"
    target = folder / PLANS_DIR / name
    try:
        data = source.read_bytes()
    except OSError as exc:
        raise EditError(f"cannot read {source}: {exc.strerror or exc}", hint="check the file") from None
    if target.exists() and target.read_bytes() != data:
        raise EditError(f"{PLANS_DIR}/{name} already holds another file", hint="rename the plan, or remove the old one from plans/")
    if not target.exists():
        try:
            folder.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(target, data)
        except OSError as exc:  # disk full, read-only folder: said in the form, the venue unchanged
            raise disk_error(exc, f"the copy of the plan in {PLANS_DIR}/ (the venue is unchanged)", target) from None
    return f"{PLANS_DIR}/{name}"


def set_underlay(venue: Venue, index: int | None, underlay: Underlay | None) -> Venue:
    """Add (``index`` None), replace or remove (``underlay`` None) one underlay: a pure edit."""
    items = list(venue.underlays)
    if index is None:
        if underlay is not None:
            items.append(underlay)
    elif underlay is None:
        del items[index]
    else:
        items[index] = underlay
    return replace(venue, underlays=tuple(items))

