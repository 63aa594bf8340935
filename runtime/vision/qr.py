"""QR decoding through zxing-cpp, with a retry ladder, text encodings handled and no decoder error escaping.

Why zxing-cpp (issue 18). OpenCV's ``QRCodeDetector`` decoded 3 of the 8 zxing-cpp ``qrcode-1``
photos (../shared/data/qr-photos) plainly and needed a nine-step ladder of rescaled, ArUco-based and
binarised retries (~33 ms median per photo) to read them all; on zxing-cpp's 74 real photos it read
39, and a byte-mode payload that is not UTF-8 (Latin-1, Shift-JIS without an ECI) raised a
``UnicodeDecodeError`` out of OpenCV's Python binding that crashed ``arianna vision``. zxing-cpp
(PyPI ``zxing-cpp``) reads every photo of the set at its first try in about 1 ms, handles ECI and
Shift-JIS itself and gives the raw bytes. ``arianna bench --qr DIR`` prints both decoders' rates
and times on a folder of photos.

Text. A payload zxing-cpp identified as text (an ECI, or its own charset guess) is its text; a
byte-mode payload it calls binary is decoded from its bytes as UTF-8, else Shift-JIS, else
Latin-1 (the standard's default, which decodes any bytes). Payloads are normalised to ``\\n`` line
ends (some encoders write ``\\r\\n``), so they compare equal to what installers type.

Corners. zxing-cpp gives the symbol's four corners in its own orientation (top-left, top-right,
bottom-right, bottom-left of the printed code, whatever the code's rotation in the image), which is
OpenCV's order too and what the marker pose (:func:`runtime.vision.markers.marker_pose`) needs.

Failure. Every decoder call is guarded: any exception from a decoder (a wrapped C++ error, a text
conversion) is a failed attempt, the ladder goes on, and at worst no code is read from that frame.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import cv2
import numpy as np
import zxingcpp

__all__ = ["QrHit", "decode_bytes", "decode_qr", "finder_like", "normalise_payload", "qr_finder_triple"]

_log = logging.getLogger(__name__)

FINDER_SIDE_RATIO = 1.8  # [1] largest side ratio of two finder patterns of one code (perspective)
FINDER_LEG_RATIO = 1.8  # [1] largest ratio of the two legs of the finder L
FINDER_HYPOT_MIN, FINDER_HYPOT_MAX = 1.1, 1.8  # [1] hypotenuse / mean leg of the L (sqrt 2 square-on)
FINDER_LEG_MIN, FINDER_LEG_MAX = 1.5, 25.0  # [finder sides] leg length: (N - 7) / 7 for an N-module code
FINDER_BLOCK_WIDTH = 0.6  # [finder sides] a similar square this close to a leg blocks it
FINDER_FOURTH_RADIUS = 1.0  # [finder sides] a similar square this close to the L's fourth corner blocks it
FINDER_RING_AT = 0.57  # [1] share of the way from a finder's centre to its corner that lies on the light ring
FINDER_MIN_CONTRAST = 20  # [grey levels] the light ring is at least this much lighter than the dark centre
MAX_TRIPLES_CHECKED = 200  # [1] L-shaped triples whose fourth corner is looked at


@dataclass(frozen=True, slots=True)
class QrHit:
    """A decoded QR code: payload and its 4 corners (TL, TR, BR, BL) in input pixels."""

    payload: str
    corners_px: tuple[tuple[float, float], ...]
    attempt: str


def normalise_payload(text: str) -> str:
    """Payload with ``\\r\\n`` and ``\\r`` line ends turned into ``\\n``."""
    return text.replace("\r\n", "\n").replace("\r", "\n")


def finder_like(quads: np.ndarray, gray: np.ndarray) -> np.ndarray:
    """(n,) which square candidates look like a finder pattern: a dark centre inside a light ring.

    A finder pattern is 7 modules: a dark 3x3 centre, a light ring one module wide, a dark
    border. The centre pixel and the four points ``FINDER_RING_AT`` of the way from the centre to
    each corner (the light ring) are sampled; the ring must be ``FINDER_MIN_CONTRAST`` lighter
    than the centre at every corner. A floor tile framed by grout (the usual false candidate)
    is light in the middle.
    """
    h, w = gray.shape[:2]
    centre = quads.mean(axis=1)
    ring = centre[:, None, :] + FINDER_RING_AT * (quads - centre[:, None, :])
    pts = np.concatenate([centre[:, None, :], ring], axis=1)  # (n, 5, 2)
    u = np.clip(np.rint(pts[..., 0]).astype(int), 0, w - 1)
    v = np.clip(np.rint(pts[..., 1]).astype(int), 0, h - 1)
    g = gray[v, u].astype(np.int16)
    return (g[:, 1:] - g[:, :1] >= FINDER_MIN_CONTRAST).all(axis=1)


def qr_finder_triple(candidates, gray: np.ndarray | None = None) -> bool:
    """Whether three square candidates (e.g. ArUco's rejected ones) could be a QR code's finder patterns.

    The finder patterns of a QR code are three dark squares of one size ``s`` at three corners of
    the code: their centres form an L whose legs are equal, ``(N - 7) / 7 * s`` long for an
    ``N``-module code (at least ``2 s``), with the hypotenuse ``sqrt 2`` times a leg. The tests
    are loose (perspective, blur); a leg with a third similar square on it, or a similar square at
    the fourth corner of the L, is a tile grid, not a code. With the grey image, only candidates
    that look like finder patterns (:func:`finder_like`) count, and the fourth corner is not
    looked at (a code's alignment pattern, dark centre in a light ring too, sits near it). Vectorised over every triple;
    ``candidates`` is a sequence of (4, 2)-reshapeable corner arrays.
    """
    n = len(candidates)
    if n < 3:
        return False
    quads = np.asarray(candidates, np.float64).reshape(n, 4, 2)
    if gray is not None:
        quads = quads[finder_like(quads, gray)]
        n = len(quads)
        if n < 3:
            return False
    centre = quads.mean(axis=1)
    side = np.linalg.norm(quads - np.roll(quads, 1, axis=1), axis=2).mean(axis=1)
    dist = np.linalg.norm(centre[:, None, :] - centre[None, :, :], axis=2)
    similar = np.maximum(side[:, None], side[None, :]) <= FINDER_SIDE_RATIO * np.minimum(side[:, None], side[None, :])
    leg = dist / side[:, None]  # leg i -> j in units of i's side
    leg_ok = similar & (leg >= FINDER_LEG_MIN) & (leg <= FINDER_LEG_MAX) & ~_blocked(centre, side, similar)
    # corner vertex i with legs to j and k: d_ij, d_ik legs, d_jk hypotenuse
    dij, dik, djk = dist[:, :, None], dist[:, None, :], dist[None, :, :]
    legs = 0.5 * (dij + dik)
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = (leg_ok[:, :, None] & leg_ok[:, None, :]
              & (np.maximum(dij, dik) <= FINDER_LEG_RATIO * np.minimum(dij, dik))
              & (djk >= FINDER_HYPOT_MIN * legs) & (djk <= FINDER_HYPOT_MAX * legs))
    if gray is not None:  # finder-like squares only: a code's alignment pattern may sit at the fourth corner
        return bool(ok.any())
    for i, j, k in np.argwhere(ok)[:MAX_TRIPLES_CHECKED]:
        fourth = centre[j] + centre[k] - centre[i]  # a code has no finder there; a tile grid has a tile
        near = np.linalg.norm(centre - fourth, axis=1) < FINDER_FOURTH_RADIUS * side[i]
        if not (near & similar[i]).any():
            return True
    return False


def _blocked(centre: np.ndarray, side: np.ndarray, similar: np.ndarray) -> np.ndarray:
    """(n, n): a third square of similar size lies on the segment i -> j (a floor's tile grid, not a code).

    Between two finder patterns of a QR code there are only data modules, much smaller.
    """
    d = centre[None, :, :] - centre[:, None, :]  # i -> j
    e = centre[None, None, :, :] - centre[:, None, None, :]  # i -> k, indexed [i, 1, k]
    dd = np.maximum(np.einsum("ijc,ijc->ij", d, d), 1e-12)
    along = np.einsum("ijc,ixkc->ijk", d, e) / dd[:, :, None]
    cross = np.abs(d[:, :, None, 0] * e[:, :, :, 1] - d[:, :, None, 1] * e[:, :, :, 0]) / np.sqrt(dd)[:, :, None]
    on = (along > 0.1) & (along < 0.9) & (cross < FINDER_BLOCK_WIDTH * side[:, None, None]) & similar[:, None, :]
    return on.any(axis=2)




def decode_bytes(raw: bytes) -> str:
    """Text of a byte-mode payload with no declared charset: UTF-8, else Shift-JIS, else Latin-1.

    Shift-JIS is taken only without half-width katakana (single bytes 0xA1-0xDF, which are also
    Latin-1's accented letters: ``Stra\\xdfe`` is "Straße", not "Straﾟe").
    """
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        pass
    try:
        text = raw.decode("shift_jis")
        if not any("\uff61" <= c <= "\uff9f" for c in text):
            return text
    except UnicodeDecodeError:
        pass
    return raw.decode("latin-1")


def _payload(code) -> str | None:
    """A decoded symbol's text (see the module's notes), None when it has none."""
    if not code.valid:
        return None
    if code.content_type == zxingcpp.ContentType.Text:
        text = code.text
    else:
        text = decode_bytes(bytes(code.bytes))
    return normalise_payload(text) if text else None


def _corners(code, scale: float) -> tuple[tuple[float, float], ...]:
    p = code.position
    return tuple((float(q.x) / scale, float(q.y) / scale) for q in (p.top_left, p.top_right, p.bottom_right, p.bottom_left))


def _read(img: np.ndarray, scale: float, name: str, **options) -> list[QrHit]:
    """One zxing-cpp attempt; any error in it is a failed attempt (logged), never raised."""
    try:
        codes = zxingcpp.read_barcodes(img, formats=zxingcpp.BarcodeFormat.QRCode, text_mode=zxingcpp.TextMode.Plain,
                                       **options)
        hits = []
        for code in codes:
            text = _payload(code)
            if text is not None:
                hits.append(QrHit(text, _corners(code, scale), name))
        return hits
    except Exception as exc:  # noqa: BLE001 - a decoder's failure must never stop the vision stage
        _log.debug("QR attempt %s failed: %r", name, exc)
        return []


def _resize(gray: np.ndarray, k: float) -> np.ndarray:
    interp = cv2.INTER_AREA if k < 1 else cv2.INTER_CUBIC
    return cv2.resize(gray, None, fx=k, fy=k, interpolation=interp)


def _attempts(gray: np.ndarray, thorough: bool):
    """(name, image, scale, zxing options) in the order they are tried."""
    yield "plain", gray, 1.0, {}
    if not thorough:
        return
    yield "denoise", gray, 1.0, {"try_denoise": True}
    yield "global-histogram", gray, 1.0, {"binarizer": zxingcpp.Binarizer.GlobalHistogram}
    yield "x2", _resize(gray, 2.0), 2.0, {"try_denoise": True}
    if min(gray.shape[:2]) >= 480:
        yield "x0.5", _resize(gray, 0.5), 0.5, {}


def decode_qr(image: np.ndarray, thorough: bool = True) -> list[QrHit]:
    """Every QR code decoded in an image (BGR or grey), trying harder until one decodes.

    Args:
        image: the image (uint8, grey or BGR).
        thorough: False makes one attempt (per-frame use); True runs the whole ladder (still
            photos, the ``arianna vision`` command on images).

    Never raises on any image: a frame that is not a usable uint8 image decodes nothing.
    """
    try:
        gray = np.ascontiguousarray(image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY))
    except (cv2.error, AttributeError, TypeError, ValueError):
        return []
    if gray.dtype != np.uint8 or gray.ndim != 2 or min(gray.shape) < 8:
        return []
    for name, img, scale, options in _attempts(gray, thorough):
        found = _read(img, scale, name, **options)
        if found:
            return found
    return []
