"""An image file's width and height from its header, read before anything is decoded.

A 20000x20000 PNG compresses to about a megabyte and decodes to 1.2 GB of pixels; checking the
pixel count from the header first keeps memory bounded whatever file is given. The formats are
the ones OpenCV reads for the project (PNG, JPEG, BMP, GIF, WebP, TIFF, PNM); each parser reads at
most a few kilobytes. A file whose header is not understood has no size (``None``): callers refuse
it rather than decode an image of unknown size.

>>> import struct, zlib
>>> head = b"\\x89PNG\\r\\n\\x1a\\n" + struct.pack(">I", 13) + b"IHDR" + struct.pack(">II", 640, 480)
>>> header_size(head + bytes(5))
(640, 480)
"""

from __future__ import annotations

import os
import struct
from pathlib import Path

from runtime.errors import VisionError

__all__ = ["DEFAULT_MAX_PIXELS", "header_size", "image_size", "check_pixels"]

DEFAULT_MAX_PIXELS = 50_000_000  # [pixels] 50 MP: above every phone camera's frame (~150 MB decoded)
_HEAD_BYTES = 64 * 1024  # [bytes] how much of a file the JPEG/TIFF parsers may look at


def _png(b: bytes) -> tuple[int, int] | None:
    if b[12:16] != b"IHDR" or len(b) < 24:
        return None
    return struct.unpack(">II", b[16:24])


def _gif(b: bytes) -> tuple[int, int] | None:
    return struct.unpack("<HH", b[6:10]) if len(b) >= 10 else None


def _bmp(b: bytes) -> tuple[int, int] | None:
    if len(b) < 26:
        return None
    if struct.unpack("<I", b[14:18])[0] == 12:  # OS/2 BITMAPCOREHEADER
        w, h = struct.unpack("<HH", b[18:22])
        return w, h
    w, h = struct.unpack("<ii", b[18:26])
    return abs(w), abs(h)


def _webp(b: bytes) -> tuple[int, int] | None:
    chunk = b[12:16]
    if chunk == b"VP8X" and len(b) >= 30:
        w = int.from_bytes(b[24:27], "little") + 1
        h = int.from_bytes(b[27:30], "little") + 1
        return w, h
    if chunk == b"VP8L" and len(b) >= 25:
        bits = int.from_bytes(b[21:25], "little")
        return (bits & 0x3FFF) + 1, ((bits >> 14) & 0x3FFF) + 1
    if chunk == b"VP8 " and len(b) >= 30:
        w, h = struct.unpack("<HH", b[26:30])
        return w & 0x3FFF, h & 0x3FFF
    return None


def _jpeg(b: bytes) -> tuple[int, int] | None:
    i = 2
    while i + 9 < len(b):
        if b[i] != 0xFF:
            i += 1
            continue
        marker = b[i + 1]
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7 or marker == 0xFF:
            i += 1 if marker == 0xFF else 2
            continue
        length = struct.unpack(">H", b[i + 2:i + 4])[0]
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            h, w = struct.unpack(">HH", b[i + 5:i + 9])
            return w, h
        i += 2 + length
    return None


def _tiff(b: bytes) -> tuple[int, int] | None:
    end = "<" if b[:2] == b"II" else ">"
    if len(b) < 8:
        return None
    offset = struct.unpack(end + "I", b[4:8])[0]
    if offset + 2 > len(b):
        return None
    count = struct.unpack(end + "H", b[offset:offset + 2])[0]
    size: dict[int, int] = {}
    for k in range(count):
        entry = b[offset + 2 + 12 * k: offset + 14 + 12 * k]
        if len(entry) < 12:
            break
        tag, kind = struct.unpack(end + "HH", entry[:4])
        if tag in (256, 257):
            size[tag] = struct.unpack(end + ("H" if kind == 3 else "I"), entry[8:10] if kind == 3 else entry[8:12])[0]
    return (size[256], size[257]) if len(size) == 2 else None


def _pnm(b: bytes) -> tuple[int, int] | None:
    words: list[int] = []
    for line in b[2:].split(b"\n"):
        for word in line.split(b"#", 1)[0].split():
            if not word.isdigit():
                return None
            words.append(int(word))
            if len(words) == 2:
                return words[0], words[1]
    return None


def header_size(head: bytes) -> tuple[int, int] | None:
    """(width, height) from the first bytes of an image file, or None when the header is not known."""
    if head.startswith(b"\x89PNG\r\n\x1a\n"):
        return _png(head)
    if head[:2] == b"\xff\xd8":
        return _jpeg(head)
    if head[:6] in (b"GIF87a", b"GIF89a"):
        return _gif(head)
    if head[:2] == b"BM":
        return _bmp(head)
    if head[:4] == b"RIFF" and head[8:12] == b"WEBP":
        return _webp(head)
    if head[:4] in (b"II*\x00", b"MM\x00*"):
        return _tiff(head)
    if head[:1] == b"P" and head[1:2] in b"123456" and len(head) > 2:
        return _pnm(head)
    return None


def image_size(path: str | os.PathLike) -> tuple[int, int] | None:
    """(width, height) of an image file from its header; None when unreadable or not understood."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(_HEAD_BYTES)
    except OSError:
        return None
    try:
        return header_size(head)
    except struct.error:
        return None


def check_pixels(path: str | os.PathLike, max_pixels: int = DEFAULT_MAX_PIXELS) -> tuple[int, int]:
    """The image's (width, height), refusing one over ``max_pixels`` or of unknown size.

    Raises:
        VisionError: the header cannot be read, or the image has more than ``max_pixels`` pixels.
    """
    size = image_size(path)
    if size is None:
        raise VisionError("cannot read the image's size from its header (corrupt, or not a PNG, JPEG, BMP, "
                          "GIF, WebP, TIFF or PNM file)", where=str(Path(path)), hint="convert it to PNG or JPEG")
    w, h = size
    if w <= 0 or h <= 0:
        raise VisionError(f"the image header says {w}x{h} pixels", where=str(Path(path)), hint="the file is corrupt")
    if w * h > max_pixels:
        raise VisionError(f"the image is {w}x{h} = {w * h:,} pixels, more than the {max_pixels:,} allowed",
                          where=str(Path(path)), hint="scale it down, or raise the limit with --max-pixels")
    return w, h
