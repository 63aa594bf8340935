"""A dropped socket: the session waits, the client resumes with its token and the walk goes on;
and a short stretch paced at real time gives navigate's events. About 10 s (8 s of it paced)."""

from __future__ import annotations

import asyncio
import json

import aiohttp
from tests.runtime.serve.serve_helpers import FRAME_S, REPLAY_LIMITS, running

from runtime.serve.app import Server
from runtime.serve.client import hello_message, plan_replay, replay
from runtime.serve.protocol import Limits
from runtime.serve.venues import load_served

VENUE, START, DEST = "demo-museum", "hall", "toilets"
CUT_S = 12.0  # [s] of the walk sent before the socket drops
SAID_WITH_DISTANCE = ("turn", "progress", "near_goal")
PACED_S = 8.0  # [s] of the walk replayed at real time


async def _collect(ws, until: str, into: list) -> dict:
    while True:
        msg = await asyncio.wait_for(ws.receive(), 60.0)
        assert msg.type == aiohttp.WSMsgType.TEXT, msg
        data = json.loads(msg.data)
        if data["type"] == "event":
            into.append((data["t_s"], data["kind"], data["text"]))
        if data["type"] == until:
            return data


def test_a_dropped_socket_resumes_the_session(walk_rec, reference_events):
    plan = plan_replay(str(walk_rec))

    async def go():
        server = Server(load_served([VENUE]), limits=REPLAY_LIMITS)
        seen: list = []
        async with running(server) as url, aiohttp.ClientSession() as http:
            ws = await http.ws_connect(url)
            await ws.send_str(json.dumps(hello_message(plan, VENUE, DEST, START)))
            token = (await _collect(ws, "welcome", seen))["session"]
            for due_s, payload in plan.messages:
                if due_s <= CUT_S:
                    await (ws.send_bytes(payload) if isinstance(payload, bytes) else ws.send_str(payload))
            await ws.send_str(json.dumps({"type": "ping", "t_ms": 1.0}))
            await _collect(ws, "pong", seen)  # everything before it has been read by the server
            ws._writer.transport.abort()  # Wi-Fi gone: no close frame
            await asyncio.sleep(0.5)
            detached = server.sessions[token].detached_at is not None
            ws2 = await http.ws_connect(url)
            await ws2.send_str(json.dumps(hello_message(plan, VENUE, DEST, START, resume=token)))
            welcome = await _collect(ws2, "welcome", seen)
            state = await _collect(ws2, "state", seen)
            for due_s, payload in plan.messages:
                if due_s > CUT_S:
                    await (ws2.send_bytes(payload) if isinstance(payload, bytes) else ws2.send_str(payload))
            await ws2.send_str(json.dumps({"type": "control", "action": "stop"}))
            bye = await _collect(ws2, "bye", seen)
            await ws2.close()
        return detached, welcome, state, bye, seen

    detached, welcome, state, bye, seen = asyncio.run(go())
    assert detached and welcome["resumed"] is True and welcome["session"]
    sent = [p for due, p in plan.messages if due <= CUT_S]
    assert state["frames"]["received"] == sum(isinstance(p, bytes) for p in sent)  # the session kept its counts
    assert state["imu"]["received"] == sum(len(json.loads(p)["samples"]) for p in sent if isinstance(p, str))
    assert bye["events"] == len(reference_events)  # the navigator saw the whole walk
    assert bye["frames"]["processed"] == plan.n_frames and bye["imu"]["dropped_late"] == 0
    # what the phone heard is the walk's, in order; the resumed walk's clock goes on from the phone's
    # (the seconds the socket was down are a gap in the walk), so the tracker coasts through it and a
    # distance said after it (a turn prompt, progress) may be said earlier or "about", with its
    # calibrated sigma (issue 20); every other sentence is the reference's own
    ref = [(k, t if k not in SAID_WITH_DISTANCE else "") for _, k, t in reference_events]
    it = iter(ref)
    assert all(e in it for e in [(k, t if k not in SAID_WITH_DISTANCE else "") for _, k, t in seen]), seen
    assert seen[-1][1] == "arrival"


def test_paced_at_real_time_gives_the_events_of_navigate(walk_rec, reference_events):
    plan = plan_replay(str(walk_rec))

    async def go():
        server = Server(load_served([VENUE]))  # the real limits: rate caps and dropping when behind
        async with running(server) as url:
            return await replay(url, plan, VENUE, DEST, START, speed=1.0, upto_s=PACED_S, stats=True)

    result = asyncio.run(go())
    assert {e["code"] for e in result.errors} <= {"overloaded"}  # (said if this shared machine makes it lag)
    live = [(e["t_s"], e["kind"], e["text"]) for e in result.events]
    ref = [e for e in reference_events if e[0] <= PACED_S]
    assert [(k, t) for _, k, t in live] == [(k, t) for _, k, t in ref]
    assert max(abs(a[0] - b[0]) for a, b in zip(live, ref)) <= FRAME_S + 1e-3
    assert result.bye["frames"]["received"] == result.sent_frames and result.latencies_ms


def test_after_the_grace_period_the_session_is_over(walk_rec, tmp_path):
    plan = plan_replay(str(walk_rec))

    async def go():
        server = Server(load_served([VENUE]), limits=Limits(resume_grace_s=0.5), record_dir=tmp_path)
        async with running(server) as url, aiohttp.ClientSession() as http:
            ws = await http.ws_connect(url)
            await ws.send_str(json.dumps(hello_message(plan, VENUE, DEST, START)))
            token = (await _collect(ws, "welcome", []))["session"]
            for due_s, payload in plan.messages[:40]:
                await (ws.send_bytes(payload) if isinstance(payload, bytes) else ws.send_str(payload))
            await ws.send_str(json.dumps({"type": "ping", "t_ms": 1.0}))
            await _collect(ws, "pong", [])
            ws._writer.transport.abort()
            for _ in range(100):
                await asyncio.sleep(0.1)
                if token not in server.sessions:
                    break
            ws2 = await http.ws_connect(url)
            await ws2.send_str(json.dumps(hello_message(plan, VENUE, DEST, START, resume=token)))
            err = await _collect(ws2, "error", [])
            await ws2.close()
        return token in server.sessions, err, server.recordings
    still, err, recordings = asyncio.run(go())
    assert not still and err["code"] == "bad_resume" and err["fatal"]
    assert len(recordings) == 1 and (recordings[0] / "imu.csv").is_file()  # the walk so far was kept
