"""Running a :class:`runtime.serve.app.Server` on loopback inside a test, and comparing events."""

from __future__ import annotations

import asyncio
import contextlib
import json
from collections.abc import AsyncIterator

from aiohttp import web

from runtime.serve.app import Server
from runtime.serve.protocol import Limits

FRAME_S = 0.05  # [s] one frame of the simulated 20 Hz camera

#: what an unpaced replay needs: no rate caps, no frame dropped for being behind
REPLAY_LIMITS = Limits(max_frame_hz=1e6, max_imu_hz=1e8, max_text_hz=1e6, max_pressure_hz=1e6, max_frame_wait_ms=1e12,
                       max_frame_backlog=10**9, lag_warn_s=1e9, admit_lag_s=1e9)


@contextlib.asynccontextmanager
async def running(server: Server) -> AsyncIterator[str]:
    """Serve on 127.0.0.1 (a free port); yields the ws:// URL."""
    runner = web.AppRunner(server.app(), access_log=None)
    await runner.setup()
    site = web.TCPSite(runner, "127.0.0.1", 0)
    await site.start()
    port = site._server.sockets[0].getsockname()[1]
    try:
        yield f"ws://127.0.0.1:{port}/ws"
    finally:
        await runner.cleanup()


def live_events(result) -> list[tuple[float, str, str]]:
    return [(e["t_s"], e["kind"], e["text"]) for e in result.events]


def assert_same_events(live, ref, tol_s: float = FRAME_S) -> None:
    """Same kinds and texts in the same order; times within ``tol_s``."""
    assert [(k, t) for _, k, t in live] == [(k, t) for _, k, t in ref]
    worst = max((abs(a[0] - b[0]) for a, b in zip(live, ref)), default=0.0)
    assert worst <= tol_s + 1e-3, f"an event is {worst:.3f} s off"


async def receive_until(ws, kind: str, got: list, timeout_s: float = 60.0) -> dict:
    """Read server messages (each appended to ``got``) until one of type ``kind``; that one."""
    while True:
        data = json.loads((await asyncio.wait_for(ws.receive(), timeout_s)).data)
        got.append(data)
        if data["type"] == kind:
            return data


async def fed_barrier(ws, got: list, server: Server, token: str) -> None:
    """Everything sent has been read by the server and fed to the walk; what the walk said
    meanwhile is in ``got`` (a ping answered, the session's inbox and pump drained, a second ping)."""
    await ws.send_str(json.dumps({"type": "ping", "t_ms": 0.0}))
    await receive_until(ws, "pong", got)
    session = server.sessions[token]
    while session.inbox or (session._pump_task is not None and not session._pump_task.done()):
        await asyncio.sleep(0.05)
    await ws.send_str(json.dumps({"type": "ping", "t_ms": 0.0}))
    await receive_until(ws, "pong", got)
