"""The visitor's controls over a live session: where am I, repeat, pause / resume, a destination
chosen later and changed, and the IMU sign check. A few seconds (12 s of walk, unpaced)."""

from __future__ import annotations

import asyncio
import contextlib
import json
import re

import aiohttp
from tests.runtime.serve.serve_helpers import REPLAY_LIMITS, assert_same_events, fed_barrier, receive_until, running

from runtime.cli import main as cli_main
from runtime.recording import RecordedControl, open_recording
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


@contextlib.asynccontextmanager
async def _visitor(plan, destination, got, record_dir=None):
    """A server on loopback and one visitor who said hello from START.

    Yields (server, http, url, ws, welcome): the client session and URL let a test add a visitor."""
    server = Server(load_served([VENUE]), limits=REPLAY_LIMITS, record_dir=record_dir)
    async with running(server) as url, aiohttp.ClientSession() as http:
        ws = await http.ws_connect(url)
        await ws.send_str(json.dumps(hello_message(plan, VENUE, destination, START)))
        yield server, http, url, ws, await receive_until(ws, "welcome", got)


def test_controls_of_a_live_walk(walk_rec):
    plan = plan_replay(str(walk_rec))

    async def go():
        got: list = []
        async with _visitor(plan, None, got) as (server, http, url, ws, welcome):  # destination: choose later
            token = welcome["session"]
            await _send(ws, plan, -1.0, 1.0)  # before a destination: not navigated
            await fed_barrier(ws, got, server, token)
            assert not server.sessions[token].walking
            await ws.send_str(json.dumps({"type": "destination", "id": "Toilets"}))  # by its spoken name
            await _send(ws, plan, 1.0, 6.0)
            await fed_barrier(ws, got, server, token)
            n_before = sum(m["type"] == "event" for m in got)
            await ws.send_str(json.dumps({"type": "control", "action": "where"}))
            where = await receive_until(ws, "where", got)
            await ws.send_str(json.dumps({"type": "control", "action": "repeat"}))
            repeat = await receive_until(ws, "event", got)
            await ws.send_str(json.dumps({"type": "control", "action": "pause"}))
            mark = len(got)
            await _send(ws, plan, 6.0, 9.0)
            await fed_barrier(ws, got, server, token)
            paused_events = [m for m in got[mark:] if m["type"] == "event"]
            heard = server.sessions[token].n.events
            await ws.send_str(json.dumps({"type": "control", "action": "resume"}))
            resumed = await receive_until(ws, "event", got)
            await ws.send_str(json.dumps({"type": "destination", "id": "cafe"}))
            await _send(ws, plan, 9.0, 12.0)
            await fed_barrier(ws, got, server, token)
            dest = server.sessions[token].snapshot["destination"]
            await ws.send_str(json.dumps({"type": "control", "action": "stop"}))
            bye = await receive_until(ws, "bye", got)
            flip_ws = await http.ws_connect(url)
            await flip_ws.send_str(json.dumps(hello_message(plan, VENUE, DEST, START)))
            await receive_until(flip_ws, "welcome", [])
            await _send(flip_ws, plan, -1.0, 3.0, flip=True)
            flip_err = await receive_until(flip_ws, "error", [])
            await flip_ws.close()
        return welcome, n_before, where, repeat, paused_events, heard, resumed, dest, bye, flip_err

    welcome, n_before, where, repeat, paused_events, heard, resumed, dest, bye, flip_err = asyncio.run(go())
    assert welcome["destination"] is None and {"id": "toilets", "name": "Toilets"}.items() <= next(
        d for d in welcome["venue"]["destinations"] if d["id"] == "toilets").items()
    assert n_before > 0
    assert where["position_known"] and "turn left at West corridor" in where["text"]
    assert where["text"].startswith(("The camera sees the tape. ", "The camera does not see the tape now. "))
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
            await fed_barrier(ws, got, server, got[-1]["session"])
            await ws.close()
        return got

    got = asyncio.run(go())
    assert got[0]["type"] == "welcome", [m["type"] for m in got[:5]]
    assert any(m["type"] == "event" for m in got[1:])


def test_a_destination_changed_mid_walk_is_recorded_and_navigate_replays_it(walk_rec, tmp_path, capsys):
    """The walker heads for the toilets, changes to the cafe 6 s in, and back to the toilets at 11 s:
    controls.csv holds both changes where they happened; navigate gives the live walk's events."""
    plan = plan_replay(str(walk_rec))

    async def go():
        got: list = []
        async with _visitor(plan, DEST, got, record_dir=tmp_path) as (server, _http, _url, ws, welcome):
            token = welcome["session"]
            for lo, hi, dest in ((-1.0, 6.0, "cafe"), (6.0, 11.0, DEST), (11.0, 16.0, None)):
                await _send(ws, plan, lo, hi)
                await fed_barrier(ws, got, server, token)
                if dest is not None:
                    await ws.send_str(json.dumps({"type": "destination", "id": dest}))
            await ws.send_str(json.dumps({"type": "control", "action": "stop"}))
            bye = await receive_until(ws, "bye", got)
        return got, bye

    got, bye = asyncio.run(go())
    live = [(m["t_s"], m["kind"], m["text"]) for m in got if m["type"] == "event"]
    assert any(t.startswith("Route to Cafe") for _, _, t in live)  # the change was heard ...
    assert sum(t.startswith("Route to Toilets") for _, _, t in live) == 2  # ... and the change back
    rec = open_recording(tmp_path / bye["recording"])
    controls = rec.controls()
    assert [(c.action, c.value) for c in controls] == [("destination", "cafe"), ("destination", DEST)]
    assert all(isinstance(c, RecordedControl) and c.after in ("imu", "frame") and 5.0 < c.t_s < 11.0 for c in controls)
    capsys.readouterr()
    assert cli_main(["navigate", VENUE, "--recording", str(rec.path), "--to", DEST, "--json"]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    replayed = [(d["t_s"], d["kind"], d["text"]) for d in lines if not d.get("summary")]
    assert_same_events(replayed, live, tol_s=1e-3)
    assert lines[-1]["destination_changes"] == 2 and lines[-1]["destination"] == DEST
    # without the controls the replay is another walk: the file is what makes it the same
    (rec.path / "controls.csv").unlink()
    capsys.readouterr()
    cli_main(["navigate", VENUE, "--recording", str(rec.path), "--to", DEST, "--json"])
    plain = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert [(d["kind"], d["text"]) for d in plain if not d.get("summary")] != [(k, t) for _, k, t in live]


def test_a_visitor_whose_phone_speaks_italian_is_guided_in_italian(walk_rec):
    """hello.lang "it-IT" in a venue spoken in English and Italian: the welcome, the destinations and
    every spoken event are Italian; a phone in a language the venue lacks hears the venue's own."""
    plan = plan_replay(str(walk_rec))

    async def go(lang):
        got: list = []
        # in a navigator process, as `arianna serve` runs on two cores or more (the language crosses to it)
        server = Server(load_served([VENUE]), limits=REPLAY_LIMITS, processes=1)
        async with running(server) as url, aiohttp.ClientSession() as http:
            ws = await http.ws_connect(url)
            hello = {**hello_message(plan, VENUE, DEST, START), "lang": lang}
            await ws.send_str(json.dumps(hello))
            welcome = await receive_until(ws, "welcome", got)
            await _send(ws, plan, -1.0, 6.0)
            await fed_barrier(ws, got, server, welcome["session"])
            await ws.send_str(json.dumps({"type": "control", "action": "where"}))
            await receive_until(ws, "where", got)
            await ws.close()
        return welcome, got

    welcome, got = asyncio.run(go("it-IT"))
    assert welcome["venue"]["language"] == "it" and welcome["venue"]["languages"] == ["en", "it"]
    assert {d["id"]: d["name"] for d in welcome["venue"]["destinations"]}["toilets"] == "Bagni"
    spoken = [m["text"] for m in got if m["type"] in ("event", "where") and m.get("text")]
    assert spoken[0].startswith("Destinazione Bagni: "), spoken
    assert any("gira a sinistra presso Corridoio ovest" in s for s in spoken), spoken  # where am I, in Italian
    assert not [s for s in spoken if re.search(r"\b(the|you|turn|left|metres|tape)\b", s, re.I)], spoken
    welcome, got = asyncio.run(go("fr-FR"))
    assert welcome["venue"]["language"] == "en"
    assert [m["text"] for m in got if m["type"] == "event" and m.get("text")][0].startswith("Route to Toilets, ")
