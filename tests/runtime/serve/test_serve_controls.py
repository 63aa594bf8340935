"""The visitor's controls over a live session: where am I, repeat, pause / resume, a destination
chosen later and changed, and the IMU sign check. A few seconds (12 s of walk, unpaced)."""

from __future__ import annotations

import asyncio
import contextlib
import json

import aiohttp
from tests.runtime.serve.serve_helpers import REPLAY_LIMITS, running

from runtime.serve.app import Server
from runtime.serve.client import hello_message, plan_replay
from runtime.serve.venues import load_served

VENUE, START, DEST = "demo-museum", "hall", "toilets"


async def _send(ws, plan, lo_s, hi_s, flip=False):
    for due_s, payload in plan.messages:
        if lo_s < due_s <= hi_s:
            if isinstance(payload, bytes):
                await ws.send_bytes(payload)
            elif flip:  # as an iPhone page that forgot to convert the signs
                msg = json.loads(payload)
                msg["samples"] = [[r[0], -r[1], -r[2], -r[3], r[4], r[5], r[6]] for r in msg["samples"]]
                await ws.send_str(json.dumps(msg))
            else:
                await ws.send_str(payload)


async def _upto(ws, kind, got):
    while True:
        data = json.loads((await asyncio.wait_for(ws.receive(), 60.0)).data)
        got.append(data)
        if data["type"] == kind:
            return data


async def _barrier(ws, got, server, token):
    """Wait until the server has read everything sent and fed what it could."""
    await ws.send_str(json.dumps({"type": "ping", "t_ms": 0.0}))
    await _upto(ws, "pong", got)
    session = server.sessions[token]
    while session.inbox or (session._pump_task is not None and not session._pump_task.done()):
        await asyncio.sleep(0.05)
    await ws.send_str(json.dumps({"type": "ping", "t_ms": 0.0}))  # and read what the walk said meanwhile
    await _upto(ws, "pong", got)


@contextlib.asynccontextmanager
async def _visitor(plan, destination, got):
    """A server on loopback and one visitor who said hello from START.

    Yields (server, http, url, ws, welcome): the client session and URL let a test add a visitor."""
    server = Server(load_served([VENUE]), limits=REPLAY_LIMITS)
    async with running(server) as url, aiohttp.ClientSession() as http:
        ws = await http.ws_connect(url)
        await ws.send_str(json.dumps(hello_message(plan, VENUE, destination, START)))
        yield server, http, url, ws, await _upto(ws, "welcome", got)


def test_controls_of_a_live_walk(walk_rec):
    plan = plan_replay(str(walk_rec))

    async def go():
        got: list = []
        async with _visitor(plan, None, got) as (server, http, url, ws, welcome):  # destination: choose later
            token = welcome["session"]
            await _send(ws, plan, -1.0, 1.0)  # before a destination: not navigated
            await _barrier(ws, got, server, token)
            assert not server.sessions[token].walking
            await ws.send_str(json.dumps({"type": "destination", "id": "Toilets"}))  # by its spoken name
            await _send(ws, plan, 1.0, 6.0)
            await _barrier(ws, got, server, token)
            n_before = sum(m["type"] == "event" for m in got)
            await ws.send_str(json.dumps({"type": "control", "action": "where"}))
            where = await _upto(ws, "where", got)
            await ws.send_str(json.dumps({"type": "control", "action": "repeat"}))
            repeat = await _upto(ws, "event", got)
            await ws.send_str(json.dumps({"type": "control", "action": "pause"}))
            mark = len(got)
            await _send(ws, plan, 6.0, 9.0)
            await _barrier(ws, got, server, token)
            paused_events = [m for m in got[mark:] if m["type"] == "event"]
            heard = server.sessions[token].n.events
            await ws.send_str(json.dumps({"type": "control", "action": "resume"}))
            resumed = await _upto(ws, "event", got)
            await ws.send_str(json.dumps({"type": "destination", "id": "cafe"}))
            await _send(ws, plan, 9.0, 12.0)
            await _barrier(ws, got, server, token)
            dest = server.sessions[token].snapshot["destination"]
            await ws.send_str(json.dumps({"type": "control", "action": "stop"}))
            bye = await _upto(ws, "bye", got)
            flip_ws = await http.ws_connect(url)
            await flip_ws.send_str(json.dumps(hello_message(plan, VENUE, DEST, START)))
            await _upto(flip_ws, "welcome", [])
            await _send(flip_ws, plan, -1.0, 3.0, flip=True)
            flip_err = await _upto(flip_ws, "error", [])
            await flip_ws.close()
        return welcome, n_before, where, repeat, paused_events, heard, resumed, dest, bye, flip_err

    welcome, n_before, where, repeat, paused_events, heard, resumed, dest, bye, flip_err = asyncio.run(go())
    assert welcome["destination"] is None and {"id": "toilets", "name": "Toilets"}.items() <= next(
        d for d in welcome["venue"]["destinations"] if d["id"] == "toilets").items()
    assert n_before > 0
    assert where["position_known"] and "turn left at West corridor" in where["text"]
    assert where["text"].endswith(" metres to Toilets.") and where["next_junction"] == "west_jn"
    assert not {"hall", "hall_east", "hall_west", "west_jn", "toilets"} & set(where["text"].replace(".", " ").split())
    assert repeat["kind"] == "repeat" and repeat["text"]
    assert paused_events == []  # held while paused ...
    assert resumed["kind"] == "repeat"  # ... and the last instruction again on resume
    assert heard > 0 and dest == "cafe" and bye["reason"] == "stop"
    assert flip_err["code"] == "imu_axes" and not flip_err["fatal"]


def test_the_welcome_is_the_first_message_even_when_the_walk_starts_at_hello(walk_rec):
    """A hello with a destination starts the walk at once; what it says then follows the welcome."""
    plan = plan_replay(str(walk_rec))

    async def go():
        got: list = []
        async with _visitor(plan, DEST, got) as (server, _http, _url, ws, _welcome):
            await _send(ws, plan, -1.0, 2.0)
            await _barrier(ws, got, server, got[-1]["session"])
            await ws.close()
        return got

    got = asyncio.run(go())
    assert got[0]["type"] == "welcome", [m["type"] for m in got[:5]]
    assert any(m["type"] == "event" for m in got[1:])
