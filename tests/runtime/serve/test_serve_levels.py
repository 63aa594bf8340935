"""A venue with two levels served live (issue 22): civic-library, the visitor's route needs
(profile) in the hello and with a destination, the walk by lift across levels through the real
server (the level changed only on evidence, "Position uncertain" in between, where am I on the
lift), the barometer's ``pressure`` messages, and a route the needs cannot make said plainly."""

from __future__ import annotations

import asyncio
import contextlib
import json
from pathlib import Path

import aiohttp
import pytest
import yaml
from tests.runtime.serve.serve_helpers import REPLAY_LIMITS, fed_barrier, receive_until, running

from runtime.cli import main as cli_main
from runtime.nav.floors import LOCATING_TEXT, UNCERTAIN_TEXT
from runtime.recording import open_recording
from runtime.serve.app import Server
from runtime.serve.client import hello_message, plan_replay
from runtime.serve.protocol import PROFILE_IDS, Limits, ProtocolError, parse_text
from runtime.serve.venues import load_served
from runtime.venue.levelroute import PROFILES
from runtime.venue.loader import find_venue

VENUE, START, DEST = "civic-library", "lobby", "reading_room"


@pytest.fixture(scope="module")
def lift_rec(tmp_path_factory) -> Path:
    """lobby (level 0) -> Reading room desks (level 1) by lift, with the barometer (~48 s of walk)."""
    out = tmp_path_factory.mktemp("levels") / "lift"
    assert cli_main(["simulate", VENUE, "--from", START, "--to", DEST, "--needs", "lift-only", "--out", str(out),
                     "--seed", "0"]) == 0
    return out


@pytest.fixture(scope="module")
def lift_plan(lift_rec):
    return plan_replay(str(lift_rec))


async def _send(ws, plan, lo_s, hi_s):
    for due_s, payload in plan.messages:
        if lo_s < due_s <= hi_s:
            await (ws.send_bytes(payload) if isinstance(payload, bytes) else ws.send_str(payload))


@contextlib.asynccontextmanager
async def _visitor(venues, plan, destination, start, profile, got, record_dir=None):
    server = Server(venues, limits=REPLAY_LIMITS, record_dir=record_dir)
    async with running(server) as url, aiohttp.ClientSession() as http:
        ws = await http.ws_connect(url)
        await ws.send_str(json.dumps(hello_message(plan, VENUE, destination, start, profile=profile)))
        yield server, ws, await receive_until(ws, "welcome", got)


def _events(got):
    return [m for m in got if m["type"] == "event"]


def test_the_protocol_knows_the_profiles_and_checks_pressure():
    assert set(PROFILE_IDS) == set(PROFILES)
    lim = Limits()
    assert parse_text(json.dumps({"type": "pressure", "samples": [[1.0, 1013.2], [41.0, 1013.1]]}), lim).rows[1] == (41.0, 1013.1)
    for bad in ([[1.0, float("nan")]], [[1.0, 5.0]], [[1.0]], "x"):
        with pytest.raises(ProtocolError) as exc:
            parse_text(json.dumps({"type": "pressure", "samples": bad}).replace("NaN", "1e999"), lim)
        assert exc.value.code in ("bad_value", "bad_message") and not exc.value.fatal
    with pytest.raises(ProtocolError) as exc:
        parse_text(json.dumps({"type": "destination", "id": "map_room", "profile": "jump"}), lim)
    assert exc.value.code == "bad_value" and "lift-only" in exc.value.message


def test_a_live_walk_by_lift_from_level_0_to_level_1(lift_plan, tmp_path, capsys):
    """The whole walk through the server, unpaced, recorded, with "lift only": the lift's texts in
    order, "Position uncertain" until the marker upstairs, where am I before and on the lift, the
    level said, then the first floor's guidance to the arrival; on the lift the visitor changes
    the needs to "no stairs" (made when the floor is confirmed: the same way on upstairs); the
    destinations are labelled by level; the recording (its barometer and the change of needs)
    replays with navigate to the same events."""
    plan = lift_plan
    venues = load_served([VENUE])

    async def go():
        got: list = []
        async with _visitor(venues, plan, DEST, START, "lift-only", got, record_dir=tmp_path) as (server, ws, welcome):
            token = welcome["session"]
            await _send(ws, plan, -1.0, 5.0)
            await fed_barrier(ws, got, server, token)
            await ws.send_str(json.dumps({"type": "control", "action": "where"}))
            where_before = await receive_until(ws, "where", got)
            await _send(ws, plan, 5.0, 20.0)  # the door at 13 s: waiting for the lift
            await fed_barrier(ws, got, server, token)
            await ws.send_str(json.dumps({"type": "control", "action": "where"}))
            where = await receive_until(ws, "where", got)
            state_lift = server.sessions[token].state()
            await ws.send_str(json.dumps({"type": "destination", "id": DEST, "profile": "avoid-stairs"}))
            await _send(ws, plan, 20.0, 1e9)
            await fed_barrier(ws, got, server, token)
            state_up = server.sessions[token].state()
            await ws.send_str(json.dumps({"type": "control", "action": "stop"}))
            bye = await receive_until(ws, "bye", got)
        return welcome, where_before, where, state_lift, state_up, got, bye

    welcome, where_before, where, state_lift, state_up, got, bye = asyncio.run(go())
    assert welcome["profile"] == "lift-only" and [lv["name"] for lv in welcome["venue"]["levels"]] == [
        "Ground floor", "First floor"]
    by_id = {d["id"]: d for d in welcome["venue"]["destinations"]}
    assert by_id["map_room"]["level_name"] == "First floor" and by_id["toilets"]["level_name"] == "Ground floor"
    assert [p["id"] for p in welcome["venue"]["profiles"]] == list(PROFILES)
    ev = _events(got)
    live = [(e["t_s"], e["kind"], e["text"]) for e in ev]
    kinds = [e["kind"] for e in ev]
    texts = [e["text"] for e in ev]
    assert texts[0].startswith("Route to Reading room desks, on level 1, First floor: first the lift, 5 metres.")
    assert where_before["text"].endswith(" metres to the lift. There, the lift to level 1, First floor, then on to "
                                         "Reading room desks."), where_before["text"]
    door = kinds.index("connector")
    level = kinds.index("level")
    assert texts[door].startswith("At the lift. The call button") and "Press the up button" in texts[door]
    assert texts[door + 1] == UNCERTAIN_TEXT
    lift = [t for e, t in zip(ev, texts) if e["kind"] == "connector"]
    assert len(lift) == 3 and "Press the button for level 1, First floor." in lift[1] and lift[2].startswith(
        "When the doors open at level 1, First floor")
    assert set(kinds[door:level]) <= {"connector", "uncertain"}  # nothing guided while the floor is unknown
    assert texts[level] == "You are on level 1, First floor." and ev[level]["t_s"] > 31.0  # the car arrives at ~31.8 s
    after = kinds[level:]
    assert "turn" in after and after[-1] == "arrival" and texts[-1].startswith("You have arrived at Reading room desks")
    assert "turn" not in kinds[:level]
    assert ev[0]["distance_left_m"] == pytest.approx(16.5, abs=1.5)  # to the destination, the upper floor's tape too
    assert where["text"] == (f"{UNCERTAIN_TEXT} The route takes the lift to level 1, First floor, then on to "
                             "Reading room desks.") and not where["position_known"]
    assert state_lift["level"] is None and state_lift["position_known"] is False
    assert state_up["level"] == "1" and state_up["level_name"] == "First floor" and state_up["profile"] == "avoid-stairs"
    assert texts[level + 1] == "Route to Reading room desks, 12 metres. Walk straight on along the tape."
    assert state_up["pressure"]["received"] > 100 and state_up["pressure"]["dropped_late"] == 0
    rec = tmp_path / bye["recording"]
    assert (rec / "pressure.csv").is_file() and [(c.action, c.value) for c in open_recording(rec).controls()] == [
        ("profile", "avoid-stairs"), ("destination", DEST)]
    capsys.readouterr()
    assert cli_main(["navigate", VENUE, "--recording", str(rec), "--to", DEST, "--json"]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    replayed = [(d["t_s"], d["kind"], d["text"]) for d in lines if not d.get("summary")]
    assert [(k, t) for _, k, t in replayed] == [(k, t) for _, k, t in live]
    assert max(abs(a[0] - b[0]) for a, b in zip(replayed, live)) < 2e-3
    assert lines[-1]["needs"] == "lift-only" and lines[-1]["destination_changes"] == 1 and lines[-1]["arrived"]


def test_the_route_needs_choose_the_connector_and_can_change(lift_plan):
    """lobby -> Map room: lift-only takes the lift, avoid-escalators the stairs, shortest the
    escalator; a change of needs mid-walk re-plans from where the visitor is."""
    plan = lift_plan
    venues = load_served([VENUE])

    async def first_words(profile, change=None):
        got: list = []
        async with _visitor(venues, plan, "map_room", START, profile, got) as (server, ws, welcome):
            await _send(ws, plan, -1.0, 1.0)
            await fed_barrier(ws, got, server, welcome["session"])
            if change:
                await ws.send_str(json.dumps({"type": "destination", "id": "map_room", "profile": change}))
                await _send(ws, plan, 1.0, 2.5)
                await fed_barrier(ws, got, server, welcome["session"])
            await ws.close()
        return [e["text"] for e in _events(got) if e["kind"] == "start"]

    async def go():
        return (await first_words("lift-only"), await first_words("avoid-escalators"),
                await first_words(None, change="lift-only"))

    lift, stairs, changed = asyncio.run(go())
    assert lift == ["Route to Map room, on level 1, First floor: first the lift, 5 metres. Walk straight on along the tape."]
    assert len(stairs) == 1 and stairs[0].startswith("Route to Map room, on level 1, First floor: first the stairs, 5 metres.")
    assert len(changed) == 2 and "first the escalator" in changed[0] and "first the lift" in changed[1]


def test_a_route_the_needs_cannot_make_is_said_and_another_choice_starts_the_walk(lift_plan, tmp_path):
    """The library without its lift: lift-only cannot reach the first floor. The welcome comes, no
    walk starts, the error says why and what to do; the same destination with other needs starts it."""
    src = yaml.safe_load(find_venue(VENUE).read_text(encoding="utf-8"))
    src["connectors"] = [k for k in src["connectors"] if k["kind"] != "lift"]
    (tmp_path / "v").mkdir()
    (tmp_path / "v" / "venue.yaml").write_text(yaml.safe_dump(src, sort_keys=False), encoding="utf-8")
    venues = load_served([str(tmp_path / "v")])
    plan = lift_plan

    async def go():
        got: list = []
        async with _visitor(venues, plan, "map_room", "entrance", "lift-only", got) as (server, ws, welcome):
            err = await receive_until(ws, "error", got)
            token = welcome["session"]
            walking = server.sessions[token].walking
            await ws.send_str(json.dumps({"type": "destination", "id": "map_room", "profile": "avoid-escalators"}))
            await _send(ws, plan, -1.0, 1.0)
            await fed_barrier(ws, got, server, token)
            mark = len(got)
            await ws.send_str(json.dumps({"type": "destination", "id": "reading_room", "profile": "lift-only"}))
            err2 = await receive_until(ws, "error", got)  # during the walk: said, and the walk goes on as it was
            await _send(ws, plan, 1.0, 2.0)
            await fed_barrier(ws, got, server, token)
            kept = (server.sessions[token].destination, server.sessions[token].profile,
                    server.sessions[token].snapshot["destination"])
            await ws.close()
        return welcome, err, walking, got, err2, kept, got[mark:]

    welcome, err, walking, got, err2, kept, after = asyncio.run(go())
    assert err2["code"] == "no_route" and err2["message"].startswith("There is no route to Reading room desks that "
                                                                     "meets your route needs, Lift only: ")
    assert err2["message"].endswith(" Guidance to Map room goes on.")
    assert kept == ("map_room", "avoid-escalators", "map_room")
    assert not [e for e in after if e["type"] == "event" and e["kind"] in ("start", "reroute")]
    assert welcome["destination"] is None and not walking
    assert [p["id"] for p in welcome["venue"]["profiles"]] == ["shortest", "avoid-stairs", "avoid-escalators"]
    assert err["code"] == "no_route" and not err["fatal"] and err["destination"] == "map_room"
    assert err["message"] == ("There is no route to Map room that meets your route needs, Lift only: Map room is on "
                              "level 1, First floor, and from level 0, Ground floor, the only way up is by the stairs "
                              "or the escalator. Choose other route needs or another destination, or ask the staff "
                              "for help.")
    starts = [e["text"] for e in _events(got) if e["kind"] == "start"]
    assert len(starts) == 1 and "first the stairs" in starts[0]


def test_a_visitor_who_did_not_say_where_they_are_is_found_by_a_marker(lift_plan):
    """No start in the hello: nothing is guided ("Your position is not known yet", repeated) until a
    marker is read, here the one by the lift upstairs; then its floor is said and the route planned
    from there to the arrival."""
    plan = lift_plan

    async def go():
        got: list = []
        async with _visitor(load_served([VENUE]), plan, DEST, None, "lift-only", got) as (server, ws, welcome):
            token = welcome["session"]
            await _send(ws, plan, -1.0, 10.0)
            await fed_barrier(ws, got, server, token)
            await ws.send_str(json.dumps({"type": "control", "action": "where"}))
            where = await receive_until(ws, "where", got)
            await _send(ws, plan, 10.0, 1e9)
            await fed_barrier(ws, got, server, token)
            await ws.close()
        return where, got

    where, got = asyncio.run(go())
    ev = [(e["kind"], e["text"]) for e in _events(got) if e["text"]]
    assert where["text"] == LOCATING_TEXT and not where["position_known"]
    level = ev.index(("level", "You are on level 1, First floor."))
    assert ev[:level] == [("uncertain", LOCATING_TEXT)] * 2  # at 0 s and 20 s
    assert ev[level + 1] == ("start", "Route to Reading room desks, 12 metres. Walk straight on along the tape.")
    assert ev[-1][0] == "arrival"
