"""QR decoders compared on a folder of photos (``arianna bench --qr DIR``).

Each photo ``NAME.{webp,png,jpg}`` with its expected payload in ``NAME.txt`` is decoded by the
runtime's decoder (:func:`runtime.vision.qr.decode_qr`, one attempt as on a live frame and the
whole ladder as on a still photo) and by plain OpenCV (``QRCodeDetector().detectAndDecode``, whose
exceptions are counted, not raised). A photo counts as read when the expected payload (line ends
normalised) is among the decoded ones; the time is the median over the photos of the best of
``passes`` decodes, on one thread.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass
from pathlib import Path

import cv2

from runtime.errors import UsageError
from runtime.vision.qr import decode_qr, normalise_payload

__all__ = ["QrBenchRow", "bench_qr", "qr_photos"]

PHOTO_SUFFIXES = (".webp", ".png", ".jpg", ".jpeg", ".bmp")


@dataclass(frozen=True, slots=True)
class QrBenchRow:
    """One decoder on the folder: photos read exactly, wrong payloads, exceptions, median ms per photo."""

    decoder: str
    photos: int
    read: int
    wrong: int
    errors: int
    median_ms: float


def qr_photos(folder: Path) -> list[tuple[Path, str]]:
    """(photo, expected payload) for every photo with a ``.txt`` beside it."""
    if not folder.is_dir():
        raise UsageError(f"no such folder: {folder}", hint="give a folder of QR photos with NAME.txt payloads")
    out = [(p, normalise_payload(p.with_suffix(".txt").read_text(encoding="utf-8", errors="replace")))
           for p in sorted(folder.iterdir()) if p.suffix.lower() in PHOTO_SUFFIXES and p.with_suffix(".txt").is_file()]
    if not out:
        raise UsageError(f"{folder}: no photo with a NAME.txt payload beside it", hint="e.g. ../shared/data/qr-photos")
    return out


def _opencv(gray) -> list[str]:
    text = cv2.QRCodeDetector().detectAndDecode(gray)[0]
    return [normalise_payload(text)] if text else []


def _decoders():
    return [("arianna (zxing-cpp), per frame", lambda g: [h.payload for h in decode_qr(g, thorough=False)]),
            ("arianna (zxing-cpp), still photo", lambda g: [h.payload for h in decode_qr(g, thorough=True)]),
            ("plain OpenCV QRCodeDetector", _opencv)]


def bench_qr(folder: Path, passes: int = 3) -> list[QrBenchRow]:
    """Every decoder's row on the photos in ``folder``."""
    cv2.setNumThreads(1)
    photos = [(cv2.cvtColor(cv2.imread(str(p)), cv2.COLOR_BGR2GRAY), want) for p, want in qr_photos(folder)]
    rows = []
    for name, fn in _decoders():
        read = wrong = errors = 0
        times = []
        for gray, want in photos:
            best, got = float("inf"), []
            for _ in range(passes):
                t0 = time.perf_counter()
                try:
                    got = fn(gray)
                except Exception:  # noqa: BLE001 - counted: this is what the comparison is about
                    got = None
                best = min(best, time.perf_counter() - t0)
            times.append(best)
            if got is None:
                errors += 1
            else:
                read += want in got
                wrong += any(g != want for g in got)
        rows.append(QrBenchRow(name, len(photos), read, wrong, errors, 1e3 * statistics.median(times)))
    return rows
