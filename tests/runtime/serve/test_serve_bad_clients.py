"""Bad clients each get their error while a healthy visitor, walking at real time meanwhile, keeps
being guided (the same events as navigate) and the server keeps taking new sessions.

Covered: malformed JSON, data before hello, no hello at all, oversized frames (dropped; over 1 MiB
the socket closes), a message flood (dropped, then disconnected), NaN / infinite IMU, wrong
protocol version, unknown venue / destination / place, a frame of the wrong size, a disconnect in
the middle of a WebSocket frame, a client that never reads, a foreign Origin, a full server.
About 8 s of wall time (the healthy walk's first 8 s at real time).
"""

from __future__ import annotations

import asyncio
import json
import socket
import struct

import aiohttp
import pytest
from tests.runtime.serve.serve_helpers import FRAME_S, live_events, running

from runtime.serve.app import Server
from runtime.serve.client import camera_dict, frame_message, plan_replay, replay
from runtime.serve.protocol import Limits
from runtime.serve.venues import load_served

VENUE, START, DEST = "demo-museum", "hall", "toilets"
HEALTHY_S = 8.0  # [s] of the walk replayed at real time while the bad clients run


def _hello(camera, **changes):
    msg = {"type": "hello", "protocol": 1, "venue": VENUE, "destination": DEST, "start": START,
           "camera": camera, "t_ms": 0.0}
    msg.update(changes)
    return json.dumps(msg)


async def _until(ws, kind, timeout=10.0):
    """Messages up to and including the first of ``kind`` (a close ends the list)."""
    got = []
    while True:
        msg = await asyncio.wait_for(ws.receive(), timeout)
        if msg.type != aiohttp.WSMsgType.TEXT:
            return got
        data = json.loads(msg.data)
        got.append(data)
        if data["type"] == kind:
            return got


async def _error_after(ws, payload, code):
    if isinstance(payload, bytes):
        await ws.send_bytes(payload)
    else:
        await ws.send_str(payload)
    errors = [m for m in await _until(ws, "error") if m["type"] == "error"]
    assert errors and errors[-1]["code"] == code, errors
    return errors[-1]


async def _alive(ws):
    await ws.send_str(json.dumps({"type": "ping", "t_ms": 1.0}))
    assert (await _until(ws, "pong"))[-1]["type"] == "pong"


def _raw_frame(payload: bytes, opcode: int = 1, claimed: int | None = None) -> bytes:
    """A masked client WebSocket frame (mask key 0: the payload is sent as is)."""
    n = len(payload) if claimed is None else claimed
    head = bytes([0x80 | opcode])
    head += bytes([0x80 | n]) if n < 126 else (bytes([0x80 | 126]) + struct.pack(">H", n) if n < 65536
                                               else bytes([0x80 | 127]) + struct.pack(">Q", n))
    return head + b"\0\0\0\0" + payload


async def _raw_client(port: int, rcvbuf: int | None = None):
    sock = socket.socket()
    if rcvbuf:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    sock.setblocking(False)
    await asyncio.get_running_loop().sock_connect(sock, ("127.0.0.1", port))
    reader, writer = await asyncio.open_connection(sock=sock)
    writer.write(f"GET /ws HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                 "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n".encode())
    assert (await reader.readuntil(b"\r\n\r\n")).startswith(b"HTTP/1.1 101")
    return reader, writer


async def _bad_clients(url: str, port: int, camera: dict, jpeg: bytes) -> None:
    async with aiohttp.ClientSession() as http:
        async with http.ws_connect(url) as ws:  # data before hello, then malformed messages in a session
            await _error_after(ws, json.dumps({"type": "imu", "samples": []}), "not_ready")
            await ws.send_str(_hello(camera))
            assert (await _until(ws, "welcome"))[-1]["type"] == "welcome"
            await _error_after(ws, "{not json", "bad_json")
            await _error_after(ws, "[1, 2]", "bad_json")
            await _error_after(ws, json.dumps({"type": "teleport"}), "bad_message")
            nan = '{"type": "imu", "samples": [[10.0, NaN, 0, 9.8, 0, 0, 0]]}'
            assert "NaN" in (await _error_after(ws, nan, "bad_value"))["message"]
            await _error_after(ws, '{"type": "imu", "samples": [[10.0, 1e999, 0, 9.8, 0, 0, 0]]}', "bad_value")
            await _error_after(ws, json.dumps({"type": "imu", "samples": [[1, 2, 3]]}), "bad_value")
            await _error_after(ws, json.dumps({"type": "imu", "samples": [[0, 0, 0, 0, 0, 0, 0]] * 401}), "too_big")
            await _error_after(ws, frame_message(1.0, 192, 144, b"\xff\xd8" + b"\0" * 300_000), "too_big")
            await _error_after(ws, frame_message(1.0, 96, 72, jpeg), "bad_frame")  # header lies about the size
            await _error_after(ws, b"ARF0" + b"\0" * 40, "bad_frame")
            await _error_after(ws, json.dumps({"type": "control", "action": "fly"}), "bad_message")
            await _error_after(ws, json.dumps({"type": "destination", "id": "moon"}), "unknown_destination")
            await _alive(ws)
            for _ in range(400):  # a burst over the 60/s text rate (3 s of it at once): dropped, said once, still connected
                await ws.send_str(json.dumps({"type": "ping", "t_ms": 1.0}))
            got = await _until(ws, "error")
            assert got[-1]["code"] == "rate" and not got[-1]["fatal"]
            await asyncio.sleep(3.0)  # let the bucket refill
            await _alive(ws)
            await ws.send_bytes(b"\0" * (1 << 20) + b"\0")  # over the hard cap: the socket closes (1009)
            while (msg := await asyncio.wait_for(ws.receive(), 10.0)).type == aiohttp.WSMsgType.TEXT:
                pass  # what was queued before (states)
            assert msg.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED)
            assert (msg.data if msg.type == aiohttp.WSMsgType.CLOSE else ws.close_code) == 1009
        async with http.ws_connect(url) as ws:  # a flood: disconnected
            await ws.send_str(_hello(camera))
            await _until(ws, "welcome")
            for _ in range(2000):
                await ws.send_str(json.dumps({"type": "orientation", "value": "portrait"}))
            errors = [m for m in await _until(ws, "close-never") if m["type"] == "error"]
            assert errors[-1]["code"] == "rate" and errors[-1]["fatal"] and ws.close_code == 1008
        for hello, code in ((_hello(camera, protocol=2), "bad_version"), (_hello(camera, venue="../../etc"), "unknown_venue"),
                            (_hello(camera, resume="forged-token"), "bad_resume")):
            async with http.ws_connect(url) as ws:
                await ws.send_str(hello)
                got = await _until(ws, "error")
                assert got[-1]["code"] == code and got[-1]["fatal"]
                await ws.receive()
                assert ws.close_code == 1008
        async with http.ws_connect(url) as ws:  # unknown destination and place: a session that waits for one
            await ws.send_str(_hello(camera, destination="moon", start="mars"))
            got = await _until(ws, "welcome")
            got += [await _until(ws, "error"), await _until(ws, "error")]
            codes = sorted(m[-1]["code"] for m in got[1:])
            assert got[0]["destination"] is None and got[0]["start"] is None
            assert codes == ["unknown_destination", "unknown_place"]
            await _error_after(ws, json.dumps({"type": "control", "action": "where"}), "not_ready")
        async with http.ws_connect(url) as ws:  # no hello at all (the test server waits 1 s)
            got = await _until(ws, "error", timeout=5.0)
            assert got[-1]["code"] == "timeout"
        with pytest.raises(aiohttp.WSServerHandshakeError) as exc:  # another site's page
            await http.ws_connect(url, origin="https://evil.example")
        assert exc.value.status == 403
    reader, writer = await _raw_client(port)  # gone in the middle of a frame
    writer.write(_raw_frame(_hello(camera).encode()) + _raw_frame(b"ARF1" + b"\0" * 100, opcode=2, claimed=5000))
    await writer.drain()
    writer.transport.abort()
    reader, writer = await _raw_client(port, rcvbuf=2048)  # never reads, asks for thousands of answers
    writer.write(_raw_frame(_hello(camera).encode()))
    for _ in range(5000):
        writer.write(_raw_frame(json.dumps({"type": "ping", "t_ms": 1.0}).encode()))
    await writer.drain()
    await asyncio.sleep(1.0)
    data = b""
    try:
        while chunk := await asyncio.wait_for(reader.read(1 << 16), 15.0):
            data += chunk
    except ConnectionResetError:
        pass
    assert len(data) < 2_000_000  # disconnected after a bounded backlog, not 5000 answers
    writer.close()


def test_bad_clients_get_errors_and_the_others_are_served(walk_rec, reference_events, monkeypatch):
    import runtime.serve.app as app

    monkeypatch.setattr(app, "SEND_TIMEOUT_S", 2.0)  # the never-reading client is let go after 2 s, not 10
    plan = plan_replay(str(walk_rec))
    camera = camera_dict(plan.camera)
    jpeg = next(p for _, p in plan.messages if isinstance(p, bytes))[16:]

    async def go():
        limits = Limits(max_text_hz=60.0, admit_lag_s=1e9)  # (the bad clients' sessions are taken even if busy)
        server = Server(load_served([VENUE]), limits=limits, hello_timeout_s=1.0, max_sessions=50)
        async with running(server) as url:
            port = int(url.rsplit(":", 1)[1].split("/")[0])
            healthy = asyncio.create_task(replay(url, plan, VENUE, DEST, START, speed=1.0, upto_s=HEALTHY_S))
            await _bad_clients(url, port, camera, jpeg)
            result = await healthy
            after = await replay(url, plan, VENUE, DEST, START, speed=None, upto_s=0.0)  # still takes sessions
        return result, after, server

    result, after, server = asyncio.run(go())
    late = {"overloaded"}  # said when this shared machine makes the healthy walk lag: not an error of its messages
    assert {e["code"] for e in result.errors} <= late and {e["code"] for e in after.errors} <= late
    assert after.welcome is not None
    ref = [e for e in reference_events if e[0] <= HEALTHY_S - 2 * FRAME_S]
    live = [e for e in live_events(result) if e[0] <= HEALTHY_S - 2 * FRAME_S]
    assert [(k, t) for _, k, t in live] == [(k, t) for _, k, t in ref]
    # frames may be dropped for being behind on 2 cores shared with the flood and other work (that is
    # the design: guidance stays live); the events above are the same all the same
    assert result.bye["frames"]["processed"] > 0 and result.bye["imu"]["dropped_late"] == 0


def test_a_full_server_says_so(walk_rec):
    plan = plan_replay(str(walk_rec))

    async def go():
        server = Server(load_served([VENUE]), max_sessions=1)
        async with running(server) as url, aiohttp.ClientSession() as http:
            async with http.ws_connect(url) as first:
                await first.send_str(_hello(camera_dict(plan.camera)))
                await _until(first, "welcome")
                async with http.ws_connect(url) as second:
                    await second.send_str(_hello(camera_dict(plan.camera)))
                    got = await _until(second, "error")
                    await second.receive()
                    return got[-1], second.close_code
    err, code = asyncio.run(go())
    assert err["code"] == "server_full" and err["fatal"] and code == 1013


def test_connections_beyond_the_cap_are_refused_before_the_upgrade():
    async def go():
        server = Server(load_served([VENUE]), max_sessions=1, max_connections=2)
        async with running(server) as url, aiohttp.ClientSession() as http:
            idle = [await http.ws_connect(url) for _ in range(2)]  # pages that never say hello
            with pytest.raises(aiohttp.WSServerHandshakeError) as exc:
                await http.ws_connect(url)
            for ws in idle:
                await ws.close()
            await asyncio.sleep(0.2)
            again = await http.ws_connect(url)  # room again once they are gone
            await again.close()
        return exc.value.status
    assert asyncio.run(go()) == 503
