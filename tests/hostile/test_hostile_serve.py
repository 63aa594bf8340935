"""The live server against hostile clients, from outside (issue 24, the server's cases).

The real ``arianna serve`` in a subprocess (under the harness's limits) on loopback while, at the
same time, 200 slow-loris clients trickle half an HTTP request, 1000 TCP connections sit idle,
50 WebSockets never say hello and one sends a megabyte of garbage: a healthy visitor must still
get the venue list and a ``welcome``, and the server must still be up afterwards, with no
traceback. (tests/runtime/serve/test_serve_bad_clients.py covers the protocol-level bad clients
in-process; this is the connection-level load.) About 10 s of wall time.
"""

from __future__ import annotations

import asyncio
import json
import signal
import socket
import subprocess
import sys
import time
import urllib.request

import pytest

from runtime.camera import CameraModel
from tests.hostile.hostile_helpers import REPO, _limits

aiohttp = pytest.importorskip("aiohttp")


def _serve() -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen([sys.executable, "-m", "runtime.cli", "serve", "demo-museum", "--insecure-http",
                             "--port", "0", "--processes", "0", "--max-sessions", "60"], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_limits(1536, 120))
    url = proc.stdout.readline().strip()
    assert url.startswith("http://127.0.0.1:"), proc.stderr.read() if proc.poll() is not None else url
    return proc, url.rsplit("/v/", 1)[0]


async def _healthy(base: str) -> dict:
    from runtime.serve.client import camera_dict

    async with aiohttp.ClientSession() as http:
        async with http.get(base + "/api/venues", timeout=aiohttp.ClientTimeout(total=15)) as r:
            venues = await r.json()
        async with http.ws_connect(base.replace("http", "ws") + "/ws") as ws:
            await ws.send_str(json.dumps({"type": "hello", "protocol": 1, "venue": "demo-museum",
                                          "destination": "cafe", "start": "entrance",
                                          "camera": camera_dict(CameraModel()), "t_ms": 0.0}))
            kinds = []
            while "welcome" not in kinds and "error" not in kinds and len(kinds) < 20:
                msg = await asyncio.wait_for(ws.receive(), 15)
                kinds.append(json.loads(msg.data)["type"])
            return {"venues": venues, "kinds": kinds}


async def _attack(base: str) -> dict:
    host, port = base.split("//")[1].split(":")
    port = int(port)
    loris = [socket.create_connection((host, port)) for _ in range(200)]
    for s in loris:
        s.sendall(b"GET /api/venues HTTP/1.1\r\nHost: x\r\nX-a: ")  # and never the end of the headers
    idle = [socket.create_connection((host, port)) for _ in range(1000)]
    async with aiohttp.ClientSession() as http:
        mute = [await http.ws_connect(base.replace("http", "ws") + "/ws") for _ in range(50)]
        garbage = await http.ws_connect(base.replace("http", "ws") + "/ws")
        await garbage.send_bytes(b"\xff" * 1_000_000)
        t0 = time.monotonic()
        result = await _healthy(base)
        result["healthy_s"] = time.monotonic() - t0
        for s in loris:
            s.sendall(b"b\r\n")  # a trickle
        for ws in (*mute, garbage):
            await ws.close()
    for s in (*loris, *idle):
        s.close()
    return result


def test_the_server_serves_a_visitor_through_slow_loris_idle_sockets_and_mute_websockets():
    proc, base = _serve()
    try:
        result = asyncio.run(_attack(base))
        assert result["venues"]["venues"][0]["id"] == "demo-museum"
        assert "welcome" in result["kinds"] and "error" not in result["kinds"], result["kinds"]
        assert result["healthy_s"] < 15.0
        assert proc.poll() is None  # still up
        with urllib.request.urlopen(base + "/api/venues/demo-museum", timeout=15) as r:
            assert json.loads(r.read())["id"] == "demo-museum"
    finally:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    assert "Traceback" not in err, err[-3000:]
