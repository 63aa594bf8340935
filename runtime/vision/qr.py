"""QR decoding with retries: the plain detector first, then rescaled, ArUco-based and binarised tries.

OpenCV's plain ``QRCodeDetector.detectAndDecode`` misses codes that are small, blurred or seen at
a slant. The ladder below was chosen on the zxing-cpp ``qrcode-1`` photos (../shared/data: plain
decodes 3 of 8, the ladder all 8, each payload exact): each step is tried only when the previous
ones decoded nothing, and corners found on a rescaled image
are scaled back to the input's pixels. Payloads are normalised to ``\\n`` line ends (some
encoders write ``\\r\\n``), so they compare equal to what installers type.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["QrHit", "decode_qr", "finder_like", "normalise_payload", "qr_finder_triple"]

SHARPEN_KERNEL = np.array([[0, -1, 0], [-1, 5, -1], [0, -1, 0]], np.float32)
CLAHE = cv2.createCLAHE(clipLimit=3.0, tileGridSize=(4, 4))  # local contrast for low-contrast codes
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


def _resize(gray: np.ndarray, k: float) -> np.ndarray:
    interp = cv2.INTER_AREA if k < 1 else cv2.INTER_CUBIC
    return cv2.resize(gray, None, fx=k, fy=k, interpolation=interp)


def _attempts(gray: np.ndarray, thorough: bool):
    """(name, image, scale, detector kind) in the order they are tried."""
    yield "plain", gray, 1.0, "plain"
    yield "x2", _resize(gray, 2.0), 2.0, "plain"
    if not thorough:
        return
    yield "x1.5-aruco", _resize(gray, 1.5), 1.5, "aruco"
    yield "x0.5-aruco", _resize(gray, 0.5), 0.5, "aruco"
    yield "plain-aruco", gray, 1.0, "aruco"
    yield "adaptive", cv2.adaptiveThreshold(gray, 255, cv2.ADAPTIVE_THRESH_GAUSSIAN_C, cv2.THRESH_BINARY, 31, 5), 1.0, "plain"
    yield "sharpen", cv2.filter2D(gray, -1, SHARPEN_KERNEL), 1.0, "plain"
    yield "x3", _resize(gray, 3.0), 3.0, "plain"
    blocky = cv2.resize(gray, None, fx=2.5, fy=2.5, interpolation=cv2.INTER_AREA)  # keeps module edges hard
    yield "x2.5-clahe", CLAHE.apply(blocky), 2.5, "plain"


def _decode_multi(detector, img: np.ndarray) -> list[tuple[str, np.ndarray]]:
    try:
        ok, texts, points, _ = detector.detectAndDecodeMulti(img)
    except cv2.error:  # OpenCV asserts on some degenerate candidate quadrangles: nothing decoded
        return []
    if not ok or points is None:
        return []
    return [(t, p) for t, p in zip(texts, points) if t]


def _decode_one(detector, img: np.ndarray) -> list[tuple[str, np.ndarray]]:
    try:
        text, points, _ = detector.detectAndDecode(img)
    except cv2.error:  # as above: a failed attempt, the ladder goes on
        return []
    if not text or points is None:
        return []
    return [(text, points.reshape(-1, 2))]


def decode_qr(image: np.ndarray, thorough: bool = True) -> list[QrHit]:
    """Every QR code decoded in an image (BGR or grey), trying harder until one decodes.

    Args:
        image: the image.
        thorough: False stops after the plain and x2 attempts (per-frame use); True runs the whole
            ladder (still photos, the ``arianna vision`` command on images).
    """
    gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    plain, aruco = cv2.QRCodeDetector(), cv2.QRCodeDetectorAruco()
    for name, img, scale, kind in _attempts(gray, thorough):
        det = plain if kind == "plain" else aruco
        found = _decode_multi(det, img) if name == "plain" else _decode_one(det, img)
        if found:
            return [
                QrHit(normalise_payload(t), tuple((float(u) / scale, float(v) / scale) for u, v in pts.reshape(-1, 2)), name)
                for t, pts in found
            ]
    return []
