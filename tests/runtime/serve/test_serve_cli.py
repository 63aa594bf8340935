"""``arianna serve`` as a user starts it: refused options, the printed URL and QR code, Ctrl-C, TLS."""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import cv2
import pytest

from runtime.cli import main as cli_main
from runtime.serve import tls

ROOT = Path(__file__).resolve().parents[3]


@pytest.mark.parametrize("argv, words", [
    (["serve", "demo-museum"], "HTTPS needs a certificate"),
    (["serve", "demo-museum", "--insecure-http", "--host", "0.0.0.0"], "loopback only"),
    (["serve", "demo-museum", "--cert", "c.pem"], "--cert and --key go together"),
    (["serve", "demo-museum", "--self-signed", "--insecure-http"], "choose one of"),
    (["serve", "no-such-venue", "--insecure-http"], "no venue"),
    (["serve", "demo-museum", "--insecure-http", "--qr-from", "nowhere"], "is not a place of venue"),
])
def test_unusable_options_exit_2_with_a_reason(argv, words, capsys):
    assert cli_main(argv) == 2
    assert words in capsys.readouterr().err


def test_serve_prints_the_url_and_qr_and_stops_on_ctrl_c(tmp_path):
    png = tmp_path / "entrance.png"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "runtime.cli", "serve", "demo-museum", "--insecure-http", "--port", "0",
                             "--qr-png", str(png)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        url = proc.stdout.readline().strip()
        started_s = time.monotonic() - t0
        assert url.startswith("http://127.0.0.1:") and url.endswith("/v/demo-museum")
        base = url.rsplit("/v/", 1)[0]
        with urllib.request.urlopen(base + "/api/venues/demo-museum", timeout=10) as r:
            summary = json.loads(r.read())
        assert summary["id"] == "demo-museum" and {"id": "cafe", "name": "Cafe"}.items() <= next(
            d for d in summary["destinations"] if d["id"] == "cafe").items()
        image = cv2.imread(str(png), cv2.IMREAD_GRAYSCALE)
        assert image is not None and image.shape[0] > 200
        try:
            import zxingcpp
        except ImportError:
            zxingcpp = None
        if zxingcpp is not None:
            assert [r.text for r in zxingcpp.read_barcodes(image)] == [url]
    finally:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert "for tests only" in err and "Ctrl-C stops" in err and "\u2588" in out  # the terminal QR code
    assert started_s < 30.0  # (under 3 s on an idle machine; here the CPU is shared)


def test_the_self_signed_certificate_is_made_once_and_kept(tmp_path):
    from cryptography import x509

    cert, key, made = tls.self_signed(tmp_path / "tls")
    assert made and stat.S_IMODE(key.stat().st_mode) == 0o600
    assert tls.self_signed(tmp_path / "tls") == (cert, key, False)
    san = x509.load_pem_x509_certificate(cert.read_bytes()).extensions.get_extension_for_class(
        x509.SubjectAlternativeName).value
    assert "localhost" in san.get_values_for_type(x509.DNSName)
    assert "127.0.0.1" in {str(a) for a in san.get_values_for_type(x509.IPAddress)}
    tls.ssl_context(cert, key)  # loads
    with pytest.raises(Exception, match="cannot use this certificate"):
        tls.ssl_context(cert, cert)


def test_the_entrance_qr_carries_its_place_and_sigterm_stops_with_a_connection_open(tmp_path):
    """--qr-from puts the start place in the QR; SIGTERM does not wait aiohttp's 60 s for a kept-alive socket."""
    import socket

    png = tmp_path / "entrance.png"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "runtime.cli", "serve", "demo-museum", "--insecure-http", "--port", "0",
                             "--quiet", "--qr-png", str(png), "--qr-from", "entrance"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        url = proc.stdout.readline().strip()
        assert url.endswith("/v/demo-museum?from=entrance")
        host, port = url.split("//", 1)[1].split("/", 1)[0].rsplit(":", 1)
        idle = socket.create_connection((host, int(port)), timeout=10)  # a browser's kept-alive connection
        idle.sendall(b"GET /api/venues HTTP/1.1\r\nHost: x\r\nConnection: keep-alive\r\n\r\n")
        assert idle.recv(100).startswith(b"HTTP/1.1 200")
        image = cv2.imread(str(png), cv2.IMREAD_GRAYSCALE)
        zxingcpp = pytest.importorskip("zxingcpp")
        assert [r.text for r in zxingcpp.read_barcodes(image)] == [url]
    finally:
        proc.send_signal(signal.SIGTERM)
        t0 = time.monotonic()
        out, err = proc.communicate(timeout=60)
        stopped_s = time.monotonic() - t0
    assert proc.returncode == 0, err
    assert stopped_s < 30.0, f"took {stopped_s:.1f} s to stop"  # 5 s shutdown (+ process pool) on an idle machine
    idle.close()
