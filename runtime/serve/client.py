"""A protocol-1 client that replays a recording over a WebSocket (tests and the load generator).

:func:`plan_replay` turns a recording into the messages a phone would send: IMU batches every
``batch_ms`` (each sent when its last sample is due) and one ``ARF1`` frame message per frame
(PNG, lossless, so the server sees the recording's pixels; or JPEG, as a phone sends), in the
order they become due, and the barometer's readings (a recording's ``pressure.csv``) as
``pressure`` messages, each sent with the IMU batch it falls in. :func:`replay` sends them paced (``speed`` x real time) or as fast as the
socket takes them (``speed=None``), collects everything the server says, and ends with
``control: stop`` (the server feeds what waits, closes the walk and says ``bye``).
"""

from __future__ import annotations

import asyncio
import json
import math
import time
from dataclasses import dataclass, field
from typing import Any

import aiohttp

from runtime.camera import CameraModel
from runtime.serve.protocol import FRAME_HEADER, FRAME_MAGIC

__all__ = ["ReplayPlan", "ReplayResult", "plan_replay", "replay", "camera_dict", "frame_message"]


@dataclass
class ReplayPlan:
    """The messages of one walk: ``(due_s, payload)`` with payload a JSON string or frame bytes."""

    camera: CameraModel
    messages: list[tuple[float, str | bytes]]
    duration_s: float
    n_frames: int
    n_imu: int


@dataclass
class ReplayResult:
    """What the server said during one replay."""

    welcome: dict | None = None
    events: list[dict] = field(default_factory=list)
    states: list[dict] = field(default_factory=list)
    errors: list[dict] = field(default_factory=list)
    others: list[dict] = field(default_factory=list)
    bye: dict | None = None
    close_code: int | None = None
    latencies_ms: list[float] = field(default_factory=list)
    sent_frames: int = 0


def camera_dict(camera: CameraModel) -> dict[str, Any]:
    """``hello.camera`` with the full intrinsics of a recording (the server then uses exactly them)."""
    return {"width": camera.width, "height": camera.height, "fx": camera.fx, "fy": camera.fy, "cx": camera.cx,
            "cy": camera.cy, "height_m": camera.height_m, "pitch_deg": camera.pitch_deg}


def frame_message(t_ms: float, width: int, height: int, image: bytes) -> bytes:
    """One binary frame message."""
    return FRAME_HEADER.pack(FRAME_MAGIC, t_ms, width, height) + image


def plan_replay(path: str, *, batch_ms: float = 50.0, image_format: str = "png", jpeg_quality: int = 90) -> ReplayPlan:
    """The messages that replay the recording at ``path`` (times: t_ms = 1000 t_s, so t0_ms = 0)."""
    import cv2

    from runtime.recording import open_recording

    from runtime.recording.pressure import read_pressure

    rec = open_recording(path)
    messages: list[tuple[float, str | bytes]] = []
    baro = read_pressure(rec)
    if baro is not None:  # one message per IMU batch interval, sent just before that interval's IMU batch
        rows: list[list[float]] = []
        end = batch_ms / 1000.0
        for p in baro.samples:
            if p.t_s >= end and rows:
                messages.append((rows[-1][0] / 1000.0, json.dumps({"type": "pressure", "samples": rows})))
                rows = []
            while p.t_s >= end:
                end += batch_ms / 1000.0
            rows.append([p.t_s * 1000.0, p.hpa])
        if rows:
            messages.append((rows[-1][0] / 1000.0, json.dumps({"type": "pressure", "samples": rows})))
    batch: list[list[float]] = []
    batch_end = batch_ms / 1000.0
    n_imu = 0
    for s in rec.imu():
        if s.t_s >= batch_end and batch:
            messages.append((batch[-1][0] / 1000.0, json.dumps({"type": "imu", "samples": batch})))
            batch = []
        while s.t_s >= batch_end:
            batch_end += batch_ms / 1000.0
        batch.append([s.t_s * 1000.0, s.ax, s.ay, s.az, s.gx, s.gy, s.gz])
        n_imu += 1
    if batch:
        messages.append((batch[-1][0] / 1000.0, json.dumps({"type": "imu", "samples": batch})))
    n_frames = 0
    if image_format not in ("png", "jpg"):
        raise ValueError(f"image_format is 'png' or 'jpg', not {image_format!r}")
    params = [cv2.IMWRITE_PNG_COMPRESSION, 1] if image_format == "png" else [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality]
    for f in rec.frames():
        ok, buf = cv2.imencode("." + image_format, f.image, params)
        if not ok:
            continue
        h, w = f.image.shape[:2]
        messages.append((f.t_s, frame_message(f.t_s * 1000.0, w, h, buf.tobytes())))
        n_frames += 1
    messages.sort(key=lambda m: m[0])  # stable: at equal times IMU (added first) goes first
    return ReplayPlan(rec.meta.camera, messages, rec.duration_s, n_frames, n_imu)


def hello_message(plan: ReplayPlan, venue: str, destination: str | None, start: str | None, *,
                  stats: bool = False, resume: str | None = None, model: str = "replay",
                  profile: str | None = None) -> dict[str, Any]:
    """The hello of a replay (t0_ms = 0: the walk time is the recording's); ``profile``: the route needs."""
    out = {"type": "hello", "protocol": 1, "venue": venue, "destination": destination, "start": start,
           "device": {"model": model, "platform": "replay"}, "orientation": "portrait",
           "camera": camera_dict(plan.camera), "t_ms": 0.0, "t0_ms": 0.0, "resume": resume, "stats": stats}
    if profile is not None:
        out["profile"] = profile
    return out


async def _receive(ws: aiohttp.ClientWebSocketResponse, out: ReplayResult) -> None:
    async for msg in ws:
        if msg.type != aiohttp.WSMsgType.TEXT:
            continue
        data = json.loads(msg.data)
        kind = data.get("type")
        if kind == "event":
            out.events.append(data)
        elif kind == "state":
            out.states.append(data)
            out.latencies_ms.extend(data.get("frame_latency_ms", ()))
        elif kind == "error":
            out.errors.append(data)
        elif kind == "welcome":
            out.welcome = data
        elif kind == "bye":
            out.bye = data
            out.latencies_ms.extend(data.get("frame_latency_ms", ()))
        else:
            out.others.append(data)


async def replay(url: str, plan: ReplayPlan, venue: str, destination: str | None, start: str | None, *,
                 speed: float | None = 1.0, stats: bool = False, stop: bool = True,
                 session: aiohttp.ClientSession | None = None, ssl: Any = True, timeout_s: float = 120.0,
                 upto_s: float = math.inf, profile: str | None = None) -> ReplayResult:
    """Replay ``plan`` against the server at ``url`` (``ws://host:port/ws``); what the server said."""
    own = session is None
    session = session or aiohttp.ClientSession()
    out = ReplayResult()
    try:
        async with session.ws_connect(url, ssl=ssl, max_msg_size=0) as ws:
            receiver = asyncio.get_running_loop().create_task(_receive(ws, out))
            await ws.send_str(json.dumps(hello_message(plan, venue, destination, start, stats=stats, profile=profile)))
            t0 = time.monotonic()
            for due_s, payload in plan.messages:
                if due_s > upto_s or ws.closed:  # (the server may refuse the session: its error is kept)
                    break
                if speed is not None:
                    wait = t0 + due_s / speed - time.monotonic()
                    if wait > 0:
                        await asyncio.sleep(wait)
                try:
                    if isinstance(payload, bytes):
                        await ws.send_bytes(payload)
                        out.sent_frames += 1
                    else:
                        await ws.send_str(payload)
                except ConnectionResetError:  # (aiohttp.ClientConnectionResetError is one)
                    break  # the server closed the session (a fatal error, e.g. server_full): kept in errors
            if stop:
                try:
                    await ws.send_str(json.dumps({"type": "control", "action": "stop"}))
                except ConnectionResetError:  # (aiohttp.ClientConnectionResetError is one)
                    pass
                await asyncio.wait_for(receiver, timeout_s)
            else:
                receiver.cancel()
            out.close_code = ws.close_code
    finally:
        if own:
            await session.close()
    return out
