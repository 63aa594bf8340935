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

__all__ = ["QrHit", "decode_qr", "normalise_payload"]

SHARPEN_KERNEL = np.array([[0, -1, 0], [-1, 5, -1], [0, -1, 0]], np.float32)
CLAHE = cv2.createCLAHE(clipLimit=3.0, tileGridSize=(4, 4))  # local contrast for low-contrast codes


@dataclass(frozen=True, slots=True)
class QrHit:
    """A decoded QR code: payload and its 4 corners (TL, TR, BR, BL) in input pixels."""

    payload: str
    corners_px: tuple[tuple[float, float], ...]
    attempt: str


def normalise_payload(text: str) -> str:
    """Payload with ``\\r\\n`` and ``\\r`` line ends turned into ``\\n``."""
    return text.replace("\r\n", "\n").replace("\r", "\n")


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
