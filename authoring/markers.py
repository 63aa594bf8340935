"""Printable marker sheets: every landmark's ArUco marker or QR code at its true printed size.

A page is an A4 sheet (210 x 297 mm; a marker larger than the paper is cut into tiles at true size) drawn by matplotlib on axes whose data units are
millimetres and which fill the figure exactly, so one data unit prints as one millimetre:

    figure = (W_mm / 25.4) x (H_mm / 25.4) inches;  a marker of side s_m spans 1000 * s_m units.

A PDF therefore prints at true size (print at 100 %, no "fit to page"); a PNG at ``dpi`` dots
per inch has ``1000 * s_m / 25.4 * dpi`` pixels per marker side and carries that dpi in its
pHYs chunk. ``size_m`` is the black square's side: for ArUco the black border included, for QR
the symbol without its quiet zone (a white margin of four modules is printed around it).

Each card holds the marker, its landmark id, name and dictionary/id or payload, its true size, and
placement instructions: the venue coordinates and a small plan (x right, y up) with an arrow
showing where the marker's top edge must point (``orientation_deg``, CCW from +x). Cards are
packed in rows, several per page (nine 5 cm or four 8 cm markers fit an A4 sheet; a 15 cm one fills
it); every sheet carries one 10 cm calibration bar to check the print scale with a ruler.
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from authoring.errors import MarkerSheetError
from runtime.venue.model import Landmark, Venue

__all__ = ["PAPERS", "DEFAULT_DPI", "marker_image", "layout_cards", "choose_paper", "write_marker_sheets"]

#: paper name -> (width, height) [mm], portrait
PAPERS = {"a4": (210.0, 297.0), "a3": (297.0, 420.0), "letter": (215.9, 279.4)}
MARGIN_MM = 8.0  # [mm] page margin
GAP_MM = 6.0  # [mm] between cards
TEXT_MM = 30.0  # [mm] below the marker: id, kind, placement texts and the orientation plan
CARD_MIN_W_MM = 58.0  # [mm] narrowest card (room for the texts and the plan)
BAR_MM = 100.0  # [mm] calibration bar length (10 cm), one per sheet
MAX_PAGE_PIXELS = 100_000_000  # [pixels] largest PNG page rendered (~400 MB of RGBA; A4 up to ~1000 dpi)
FOOTER_MM = 24.0  # [mm] reserved at the bottom of a sheet for the calibration bar
QUIET_MODULES = 4  # [modules] white margin around a QR code
DEFAULT_DPI = 300  # [dots/inch] PNG resolution
MM_PER_INCH = 25.4


def _aruco_dictionary(name: str):
    code = getattr(cv2.aruco, name, None) if name.startswith("DICT_") else None
    if code is None:
        raise MarkerSheetError(f"unknown ArUco dictionary {name!r}", hint="use an OpenCV name such as DICT_4X4_50")
    return cv2.aruco.getPredefinedDictionary(code)


def marker_image(landmark: Landmark) -> tuple[np.ndarray, int]:
    """The marker as a small uint8 image (one pixel per bit/module) and its quiet zone in pixels.

    The black square (what ``size_m`` measures) spans the image minus ``quiet`` pixels each side.
    """
    if landmark.kind == "aruco":
        dictionary = _aruco_dictionary(landmark.dictionary)
        bits = dictionary.markerSize + 2  # black border of one bit each side
        if not 0 <= landmark.marker_id < dictionary.bytesList.shape[0]:
            raise MarkerSheetError(f"marker id {landmark.marker_id} is outside {landmark.dictionary}", where=f"landmark {landmark.id}")
        return cv2.aruco.generateImageMarker(dictionary, landmark.marker_id, bits, borderBits=1), 0
    if landmark.kind == "qr":
        if not landmark.payload:
            raise MarkerSheetError("QR landmark has no payload", where=f"landmark {landmark.id}", hint="set the text the code carries")
        code = cv2.QRCodeEncoder.create().encode(landmark.payload)
        if code is None or code.size == 0:
            raise MarkerSheetError("cannot encode this QR payload", where=f"landmark {landmark.id}")
        rows, cols = np.nonzero(code < 128)
        symbol = code[rows.min() : rows.max() + 1, cols.min() : cols.max() + 1]
        return np.pad(symbol, QUIET_MODULES, constant_values=255), QUIET_MODULES
    raise MarkerSheetError(f"landmark kind {landmark.kind!r} has no printable marker", where=f"landmark {landmark.id}")


@dataclass(frozen=True, slots=True)
class Card:
    """One landmark placed on a page: its top-left corner and the marker's outer side [mm]."""

    landmark: Landmark
    page: int
    x_mm: float
    y_mm: float
    outer_mm: float
    width_mm: float
    crop_mm: tuple[float, float, float, float] | None = None  # (x, y, w, h) of the marker on this tile, None = whole
    tile: str = ""  # "tile 2 of 4 (row 1, column 2)" for a marker larger than the paper


def _outer_mm(landmark: Landmark) -> float:
    image, quiet = marker_image(landmark)
    side_mm = landmark.size_m * 1000.0
    return side_mm * image.shape[0] / (image.shape[0] - 2 * quiet)


def layout_cards(landmarks: tuple[Landmark, ...] | list[Landmark], paper: str = "a4") -> list[Card]:
    """Pack one card per landmark in rows on pages of ``paper`` (top-left origin, y down, mm)."""
    page_w, page_h = PAPERS[paper]
    usable_w, usable_h = page_w - 2 * MARGIN_MM, page_h - 2 * MARGIN_MM - FOOTER_MM
    cards: list[Card] = []
    page, x, y, row_h = 0, MARGIN_MM, MARGIN_MM, 0.0
    for lm in landmarks:
        outer = _outer_mm(lm)
        w, h = max(outer, CARD_MIN_W_MM), outer + TEXT_MM
        if w > usable_w or h > usable_h:
            if cards and cards[-1].page == page:
                page += 1
            tiles = _tiles(lm, outer, page, usable_w, usable_h - TEXT_MM)
            cards.extend(tiles)
            page, x, y, row_h = tiles[-1].page + 1, MARGIN_MM, MARGIN_MM, 0.0
            continue
        if x + w > MARGIN_MM + usable_w + 1e-9:
            x, y, row_h = MARGIN_MM, y + row_h + GAP_MM, 0.0
        if y + h > MARGIN_MM + usable_h + 1e-9:
            page, x, y, row_h = page + 1, MARGIN_MM, MARGIN_MM, 0.0
        cards.append(Card(lm, page, x, y, outer, w))
        x, row_h = x + w + GAP_MM, max(row_h, h)
    return cards


def _tiles(lm: Landmark, outer: float, first_page: int, tile_w: float, tile_h: float) -> list[Card]:
    """A marker larger than the paper, cut into pages at true size (printed, trimmed and butted edge to edge)."""
    cols, rows = math.ceil(outer / tile_w - 1e-9), math.ceil(outer / tile_h - 1e-9)
    cw, ch = outer / cols, outer / rows
    out = []
    for r in range(rows):
        for c in range(cols):
            k = r * cols + c
            label = f"tile {k + 1} of {rows * cols} (row {r + 1}, column {c + 1}): trim on the grey lines, butt the edges"
            out.append(Card(lm, first_page + k, MARGIN_MM, MARGIN_MM, outer, max(cw, CARD_MIN_W_MM), (c * cw, r * ch, cw, ch), label))
    return out


def _describe(lm: Landmark) -> str:
    if lm.kind == "aruco":
        return f"ArUco {lm.dictionary} id {lm.marker_id}, {lm.size_m * 100:.1f} cm"
    return f"QR \"{lm.payload}\", {lm.size_m * 100:.1f} cm"


TITLE_MM_PER_CHAR = 1.8  # [mm] average width of a bold 8 pt character
TITLE_LINES = 3


def caption_lines(title: str, width_mm: float) -> list[str]:
    """The card's title wrapped to the room left of the plan (at most :data:`TITLE_LINES`, the last one shortened with "...")."""
    chars = max(int((width_mm - 16.0) / TITLE_MM_PER_CHAR), 12)
    lines = textwrap.wrap(title, chars) or [""]
    if len(lines) > TITLE_LINES:
        lines = lines[:TITLE_LINES]
        lines[-1] = lines[-1][: chars - 3].rstrip() + "..."
    return lines


def _draw_card(ax, card: Card) -> None:
    lm, x0, y0, outer = card.landmark, card.x_mm, card.y_mm, card.outer_mm
    image, _ = marker_image(lm)
    if card.crop_mm is None:
        ax.imshow(image, cmap="gray", vmin=0, vmax=255, interpolation="none", extent=(x0, x0 + outer, y0 + outer, y0))
        shown_h = outer
    else:
        cx, cy, cw, ch = card.crop_mm
        im = ax.imshow(image, cmap="gray", vmin=0, vmax=255, interpolation="none", extent=(x0 - cx, x0 - cx + outer, y0 - cy + outer, y0 - cy))
        frame = _rect(x0, y0, cw, ch)
        frame.set(fill=False, color="0.6", lw=0.3)
        ax.add_patch(frame)
        im.set_clip_path(frame)
        shown_h = ch
    ty = y0 + shown_h + 3
    title = f"{lm.id}" + (f" - {lm.text}" if lm.text else "")
    lines = caption_lines(title, card.width_mm)
    for k, line in enumerate(lines):
        ax.text(x0, ty + 3.5 * k, line, fontsize=8, weight="bold", va="top")
    ty += 3.5 * (len(lines) - 1)
    ax.text(x0, ty + 4.5, _describe(lm) + (f"; {card.tile}" if card.tile else ""), fontsize=6, va="top")
    ax.text(x0, ty + 8.5, f"centre: x = {lm.x_m:.2f} m, y = {lm.y_m:.2f} m", fontsize=6, va="top")
    ax.text(x0, ty + 12.5, f"top edge: {lm.orientation_deg % 360:.0f} deg CCW from +x", fontsize=6, va="top")
    ax.text(x0, ty + 16.5, f"black square = {lm.size_m * 1000:.0f} mm", fontsize=6, va="top")
    _draw_plan(ax, x0 + card.width_mm - 14, y0 + shown_h + 9, lm.orientation_deg)


def _draw_bar(ax, page_h_mm: float) -> None:
    """The sheet's 10 cm calibration bar, at the bottom left, ticks every centimetre."""
    x0, by = MARGIN_MM, page_h_mm - MARGIN_MM - FOOTER_MM + 8
    ax.add_patch(_rect(x0, by, BAR_MM, 2.0))
    for cm in range(11):
        ax.plot([x0 + 10 * cm] * 2, [by + 2.0, by + (4.5 if cm % 5 == 0 else 3.5)], color="black", lw=0.6)
    ax.text(x0, by + 6, "10 cm calibration bar: it must measure exactly 100 mm, or the markers on this sheet are not at true size", fontsize=6, va="top")


def _rect(x: float, y: float, w: float, h: float):
    from matplotlib.patches import Rectangle

    return Rectangle((x, y), w, h, color="black", lw=0)


def _draw_plan(ax, cx: float, cy: float, orientation_deg: float) -> None:
    """A 14 mm plan: x right, y up, and a red arrow where the marker's top edge points."""
    r = 7.0  # [mm] plan radius
    ox, oy = cx + r, cy + r
    ax.annotate("", xy=(ox + r, oy), xytext=(ox - r, oy), arrowprops={"arrowstyle": "->", "lw": 0.5, "color": "gray"})
    ax.annotate("", xy=(ox, oy - r), xytext=(ox, oy + r), arrowprops={"arrowstyle": "->", "lw": 0.5, "color": "gray"})
    ax.text(ox + r, oy + 1, "x", fontsize=5, va="top", color="gray")
    ax.text(ox + 0.8, oy - r, "y", fontsize=5, va="top", color="gray")
    a = math.radians(orientation_deg)
    ax.annotate("", xy=(ox + 0.9 * r * math.cos(a), oy - 0.9 * r * math.sin(a)), xytext=(ox, oy), arrowprops={"arrowstyle": "-|>", "lw": 1.2, "color": "red"})


def choose_paper(landmarks: tuple[Landmark, ...] | list[Landmark]) -> str:
    """A4: a marker larger than A4 is cut into A4 tiles, so one big QR never forces every sheet to A3."""
    return "a4"


def _page_figure(paper: str):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    page_w, page_h = PAPERS[paper]
    fig = Figure(figsize=(page_w / MM_PER_INCH, page_h / MM_PER_INCH))
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, page_w)
    ax.set_ylim(page_h, 0)
    ax.set_axis_off()
    return fig, ax


def _page_paths(out: Path, pages: int) -> list[Path]:
    if out.suffix.lower() == ".pdf" or pages == 1:
        return [out]
    return [out] + [out.with_name(f"{out.stem}-{k + 1}{out.suffix}") for k in range(1, pages)]


def _check_request(venue: Venue, out: Path, dpi: int, paper: str) -> None:
    if out.suffix.lower() not in (".pdf", ".png"):
        raise MarkerSheetError(f"cannot write marker sheets as {out.suffix or 'a file without extension'}", where=str(out), hint="name the output FILE.pdf or FILE.png")
    if not venue.landmarks:
        raise MarkerSheetError(f"venue {venue.id} has no landmarks", hint="add landmarks in `arianna author` first")
    if not 72 <= dpi <= 2400:
        raise MarkerSheetError(f"dpi {dpi} is outside 72..2400")
    if paper != "auto" and paper not in PAPERS:
        raise MarkerSheetError(f"unknown paper {paper!r}", hint=f"use auto or one of {', '.join(PAPERS)}")


def _check_png_size(out: Path, dpi: int, paper: str) -> None:
    """A PNG page is a bitmap of the whole sheet: refuse one over :data:`MAX_PAGE_PIXELS` before rendering."""
    if out.suffix.lower() != ".png":
        return  # a PDF is vector: its size does not grow with --dpi
    w_in, h_in = (side / MM_PER_INCH for side in PAPERS[paper])
    pixels = round(w_in * dpi) * round(h_in * dpi)
    if pixels > MAX_PAGE_PIXELS:
        best = int(math.sqrt(MAX_PAGE_PIXELS / (w_in * h_in)))
        raise MarkerSheetError(
            f"a {paper.upper()} page at {dpi} dpi is {round(w_in * dpi)}x{round(h_in * dpi)} = {pixels:,} pixels, more "
            f"than the {MAX_PAGE_PIXELS:,} a PNG page may have", where=str(out),
            hint=f"use --dpi {best} or less for {paper.upper()} (600 is plenty for markers), or write a PDF, "
                 "which prints at true size at any resolution")


def _save(figures: list, paths: list[Path], dpi: int) -> None:
    """Render in memory, then write each file atomically (one PDF of all pages, or one PNG per page)."""
    from io import BytesIO

    from runtime.fsio import atomic_write_bytes

    if paths[0].suffix.lower() == ".pdf":
        from matplotlib.backends.backend_pdf import PdfPages

        buf = BytesIO()
        with PdfPages(buf) as pdf:
            for fig in figures:
                pdf.savefig(fig)
        atomic_write_bytes(paths[0], buf.getvalue())
        return
    for fig, path in zip(figures, paths):
        buf = BytesIO()
        fig.savefig(buf, format="png", dpi=dpi)
        atomic_write_bytes(path, buf.getvalue())


def write_marker_sheets(venue: Venue, out: str | Path, *, dpi: int = DEFAULT_DPI, paper: str = "auto") -> list[Path]:
    """Write the sheets as one PDF (one page per sheet) or PNGs (``out``, ``out-2.png``, ...).

    ``paper`` is "a4", "a3", "letter" or "auto" (A4); a marker larger than the paper is printed in tiles.
    Written atomically (rendered in memory, then :func:`runtime.fsio.atomic_write_bytes`).

    Raises:
        MarkerSheetError: no landmarks, an unknown output type, a marker that does not fit.
    """
    out = Path(out)
    _check_request(venue, out, dpi, paper)
    paper = choose_paper(venue.landmarks) if paper == "auto" else paper
    _check_png_size(out, dpi, paper)
    cards = layout_cards(venue.landmarks, paper)
    pages = max(c.page for c in cards) + 1
    figures = []
    for page in range(pages):
        fig, ax = _page_figure(paper)
        ax.text(MARGIN_MM, PAPERS[paper][1] - 4, f"ARIANNA venue {venue.id} - marker sheet {page + 1}/{pages} ({paper.upper()}) - print at 100 % (no fit to page)", fontsize=6, color="gray")
        for card in cards:
            if card.page == page:
                _draw_card(ax, card)
        _draw_bar(ax, PAPERS[paper][1])
        figures.append(fig)
    paths = _page_paths(out, pages)
    _save(figures, paths, dpi)
    return paths


def write_charuco_sheet(out: str | Path, *, dpi: int = DEFAULT_DPI, paper: str = "a4") -> Path:
    """The camera-calibration sheet (``arianna calibrate-camera``): the ChArUco board of
    :data:`runtime.vision.charuco.SHEET` at true size, centred, with the 10 cm bar. PDF or PNG, atomic."""
    from runtime.vision.charuco import SHEET

    out = Path(out)
    if out.suffix.lower() not in (".pdf", ".png"):
        raise MarkerSheetError(f"cannot write the sheet as {out.suffix or 'a file without extension'}", where=str(out),
                               hint="name the output FILE.pdf or FILE.png")
    if not 72 <= dpi <= 2400:
        raise MarkerSheetError(f"dpi {dpi} is outside 72..2400")
    paper = "a4" if paper == "auto" else paper
    if paper not in PAPERS:
        raise MarkerSheetError(f"unknown paper {paper!r}", hint=f"use one of {', '.join(PAPERS)}")
    _check_png_size(out, dpi, paper)
    w_mm, h_mm = SHEET.cols * SHEET.square_m * 1000, SHEET.rows * SHEET.square_m * 1000
    page_w, page_h = PAPERS[paper]
    px_per_mm = 20  # the board's bitmap: 0.05 mm per pixel, far under any printer's dot
    image = SHEET.board().generateImage((round(w_mm * px_per_mm), round(h_mm * px_per_mm)), marginSize=0, borderBits=1)
    fig, ax = _page_figure(paper)
    x0, y0 = (page_w - w_mm) / 2, MARGIN_MM + 14
    ax.imshow(image, cmap="gray", vmin=0, vmax=255, interpolation="none", extent=(x0, x0 + w_mm, y0 + h_mm, y0))
    ax.text(MARGIN_MM, MARGIN_MM + 2, "ARIANNA camera calibration sheet - print at 100 % (no fit to page), lay flat",
            fontsize=8, weight="bold", va="top")
    ax.text(MARGIN_MM, MARGIN_MM + 7, f"{SHEET.describe()}; photograph it 10-20 times from different angles, "
            "then run arianna calibrate-camera PHOTOS --device MODEL", fontsize=6, va="top")
    _draw_bar(ax, page_h)
    _save([fig], [out], dpi)
    return out
