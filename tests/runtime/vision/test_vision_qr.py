"""QR reading through zxing-cpp: every real photo, text encodings, and no decoder error escaping."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import zxingcpp

from runtime.camera import CameraModel
from runtime.cli import main
from runtime.values import FrameSample
from runtime.venue.model import Landmark, Venue
from runtime.vision import qr
from runtime.vision.markers import MarkerLocator
from runtime.vision.pipeline import VisionPipeline
from runtime.vision.qr import decode_bytes, decode_qr

FULL = CameraModel().scaled(640, 480)


def _venue(*landmarks: Landmark) -> Venue:
    return Venue(id="t", name="t", landmarks=tuple(landmarks))


def _code_image(content: str | bytes, size_px: int = 240) -> np.ndarray:
    """A 640x480 BGR photo-like frame with one QR code of ``content`` (bytes: byte mode, no charset)."""
    symbol = zxingcpp.create_barcode(content, zxingcpp.BarcodeFormat.QRCode)
    code = np.asarray(symbol.to_image(scale=1, add_quiet_zones=False))  # the canvas around it is the quiet zone
    img = cv2.resize(code, (size_px, size_px), interpolation=cv2.INTER_NEAREST)
    canvas = np.full((480, 640), 235, np.uint8)
    canvas[100:100 + size_px, 200:200 + size_px] = img
    return cv2.cvtColor(canvas, cv2.COLOR_GRAY2BGR)


def test_every_qr_photo_decodes_exactly_without_an_exception(shared_data) -> None:
    photos = sorted((shared_data / "qr-photos").glob("*.webp"))
    assert len(photos) == 8
    for path in photos:
        expected = path.with_suffix(".txt").read_text(encoding="utf-8")
        img = cv2.imread(str(path))
        for thorough in (True, False):
            hits = decode_qr(img, thorough=thorough)
            assert [h.payload for h in hits] == [expected], (path.name, thorough)
        # the whole vision stage on the photo, as ``arianna vision`` runs it, raises nothing either
        pipe = VisionPipeline(CameraModel().scaled(img.shape[1], img.shape[0]), None)
        pipe.markers.thorough_qr = True
        res = pipe.process(FrameSample(0.0, 0, img))
        assert [d.payload for d in res.detections] == [expected]


def test_the_corners_are_the_codes_own_top_left_top_right_bottom_right_bottom_left() -> None:
    img = _code_image("arianna:corners")
    (hit,) = decode_qr(img)
    assert np.allclose(hit.corners_px, [(200, 100), (440, 100), (440, 340), (200, 340)], atol=3)
    turned = cv2.rotate(img, cv2.ROTATE_90_CLOCKWISE)  # the code's top-left is now at the image's top-right
    (hit,) = decode_qr(turned)
    tl = np.array(hit.corners_px[0])
    assert tl[0] > 300 and tl[1] < 250 and hit.corners_px[1][1] > tl[1] + 150


@pytest.mark.parametrize(("content", "text"), [
    (b"caf\xe9 na\xefve", "café naïve"),  # Latin-1 bytes: OpenCV's binding raised UnicodeDecodeError here
    ("caf\u00e9".encode("utf-8"), "café"),  # UTF-8 bytes without an ECI
    ("日本語テキスト".encode("shift_jis"), "日本語テキスト"),  # Shift-JIS bytes without an ECI
    (b"\xff\xfe\x80\x81", "ÿþ\x80\x81"),  # not text in any charset: Latin-1, never an error
    ("Привет, 日本", "Привет, 日本"),  # text with an ECI (the encoder picks it)
    ("line one\r\nline two", "line one\nline two"),  # line ends normalised
])
def test_text_encodings(content, text) -> None:
    assert [h.payload for h in decode_qr(_code_image(content))] == [text]


def test_opencv_raised_on_a_latin1_payload_the_stage_now_reads_it() -> None:
    """The crash of issue 18: OpenCV's decoder raises UnicodeDecodeError on non-UTF-8 bytes."""
    img = _code_image(b"Stra\xdfe 1")
    with pytest.raises(UnicodeDecodeError):
        cv2.QRCodeDetector().detectAndDecode(img)
    lm = Landmark("q", "qr", 0.0, 1.0, payload="Straße 1")
    res = MarkerLocator(FULL, _venue(lm), thorough_qr=True).detect(0.0, img)
    assert [d.payload for d in res.detections] == ["Straße 1"] and not res.unknown


def test_decode_bytes_falls_back_to_latin1() -> None:
    assert decode_bytes("ü".encode()) == "ü"
    assert decode_bytes("ー".encode("shift_jis")) == "ー"
    assert decode_bytes(b"\xe9") == "é"


@pytest.mark.parametrize("error", [RuntimeError("zxing"), UnicodeDecodeError("utf-8", b"\xff", 0, 1, "bad"),
                                   ValueError("x"), MemoryError()])
def test_a_decoder_error_is_a_failed_attempt_not_a_crash(monkeypatch, error, tmp_path, capsys) -> None:
    def exploding(*args, **kwargs):
        raise error

    monkeypatch.setattr(qr.zxingcpp, "read_barcodes", exploding)
    img = _code_image("x")
    assert decode_qr(img, thorough=True) == [] and decode_qr(img, thorough=False) == []
    loc = MarkerLocator(FULL, _venue(Landmark("q", "qr", 0.0, 1.0, payload="x")))
    assert loc.detect(0.0, img).detections == ()
    path = tmp_path / "code.png"
    cv2.imwrite(str(path), img)
    assert main(["vision", str(path), "--json"]) == 0
    assert '"markers": []' in capsys.readouterr().out


def test_an_aruco_decoder_error_does_not_escape_the_pipeline(monkeypatch) -> None:
    class Exploding:
        def detectMarkers(self, gray):
            raise RuntimeError("synthetic")

    pipe = VisionPipeline(FULL, None, extra_dictionaries=("DICT_4X4_50",))
    pipe.markers._detectors = [("DICT_4X4_50", Exploding())]
    res = pipe.process(FrameSample(0.0, 0, _code_image("y")))
    assert [d.payload for d in res.detections] == ["y"]


def test_odd_images_decode_nothing() -> None:
    for bad in (np.zeros((4, 4), np.uint8), np.zeros((100, 100, 3), np.float32), np.zeros((0, 0), np.uint8)):
        assert decode_qr(bad) == []
    assert decode_qr(np.random.default_rng(1).integers(0, 255, (480, 640, 3), np.uint8)) == []


def test_bench_qr_compares_the_decoders_on_the_photos(shared_data, capsys) -> None:
    import json

    assert main(["bench", "--qr", str(shared_data / "qr-photos"), "--json"]) == 0
    rows = {r["decoder"]: r for r in map(json.loads, capsys.readouterr().out.splitlines()) if r["kind"] == "qr"}
    ours = rows["arianna (zxing-cpp), still photo"]
    assert ours["read"] == ours["photos"] == 8 and ours["wrong"] == ours["errors"] == 0
    assert rows["plain OpenCV QRCodeDetector"]["read"] < 8


def test_bench_qr_on_a_folder_without_photos_is_a_usage_error(tmp_path) -> None:
    assert main(["bench", "--qr", str(tmp_path)]) == 2
