"""A simulated walk replayed over a real WebSocket on loopback gives ``arianna navigate``'s events.

Unpaced (as fast as the socket takes it, lossless PNG frames: the very same events, times
included), and a ``--record``ed live walk replays with ``arianna navigate`` to the same events.
One replay of a ~27 s walk (recording on: it does not change the events) and one navigate of
the recorded walk: a few seconds of CPU.
"""

from __future__ import annotations

import asyncio
import json

import pytest
import yaml
from tests.runtime.serve.serve_helpers import REPLAY_LIMITS, assert_same_events, live_events, running

from runtime.cli import main as cli_main
from runtime.recording import open_recording
from runtime.serve.app import Server
from runtime.serve.client import plan_replay, replay
from runtime.serve.venues import load_served

VENUE, START, DEST = "demo-museum", "hall", "toilets"
PREFIX_S = 12.0  # [s] of the walk replayed through a worker process


@pytest.fixture(scope="module")
def recorded(walk_rec, tmp_path_factory):
    """(server, result, record dir) of one unpaced replay with --record."""
    walks = tmp_path_factory.mktemp("walks")

    async def go():
        server = Server(load_served([VENUE]), limits=REPLAY_LIMITS, record_dir=walks)
        async with running(server) as url:
            result = await replay(url, plan_replay(str(walk_rec)), VENUE, DEST, START, speed=None)
        return server, result
    return (*asyncio.run(go()), walks)


def test_unpaced_replay_gives_the_events_of_navigate(recorded, reference_events):
    server, result, _ = recorded
    assert result.errors == []
    assert result.welcome["recording"] is True and result.welcome["destination"] == DEST
    assert result.bye["type"] == "bye" and result.bye["reason"] == "stop"
    assert_same_events(live_events(result), reference_events, tol_s=1e-3)  # lossless frames: identical
    assert result.events[-1]["kind"] == "arrival"
    turn = next(e for e in result.events if e["kind"] == "turn")
    assert turn["priority"] == "high" and turn["haptic"]["pattern_ms"] and turn["earcon"] == "turn"
    assert server.sessions == {}  # the stopped session is gone


def test_a_recorded_live_walk_replays_with_navigate_to_the_same_events(recorded, walk_rec, capsys):
    server, result, walks = recorded
    folder = walks / result.bye["recording"]
    assert sorted(p.name for p in folder.iterdir()) == ["frames", "frames.csv", "imu.csv", "meta.yaml"]  # no truth
    meta = yaml.safe_load((folder / "meta.yaml").read_text())
    assert meta["source"] == "arianna-serve" and meta["device"] == "replay" and meta["route"] == [START, DEST]
    assert meta["camera"]["width"] == 192 and meta["extra"]["live"]["end"] == "stop"
    rec = open_recording(folder)
    src = open_recording(walk_rec)
    assert rec.meta.camera == src.meta.camera
    assert len(rec.frame_times()) == len(src.frame_times()) and rec.problems == []
    assert not [p for p in walks.iterdir() if p.name.startswith(".")]  # no staging left
    capsys.readouterr()
    assert cli_main(["navigate", VENUE, "--recording", str(folder), "--to", DEST, "--json"]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    replayed = [(d["t_s"], d["kind"], d["text"]) for d in lines if not d.get("summary")]
    assert_same_events(replayed, live_events(result), tol_s=1e-3)


def test_navigators_in_worker_processes_give_the_same_events(walk_rec, reference_events):
    """``--processes 1``: the walk runs in a spawned worker process (items and answers pickled)."""
    async def go():
        server = Server(load_served([VENUE]), limits=REPLAY_LIMITS, processes=1)
        async with running(server) as url:
            return await replay(url, plan_replay(str(walk_rec)), VENUE, DEST, START, speed=None, upto_s=PREFIX_S)
    result = asyncio.run(go())
    assert result.errors == [] and result.bye["frames"]["dropped_behind"] == 0
    ref = [e for e in reference_events if e[0] <= PREFIX_S - 0.3]  # (what waits at the cut is flushed at stop)
    assert_same_events(live_events(result)[:len(ref)], ref, tol_s=1e-3)


def test_a_killed_navigator_process_ends_its_walks_and_the_next_visitor_gets_a_new_one(walk_rec):
    """Out of memory or killed: its sessions end with 'internal' (no hang), the server goes on."""
    import os
    import signal

    import aiohttp

    from runtime.serve.client import hello_message

    plan = plan_replay(str(walk_rec))

    async def go():
        server = Server(load_served([VENUE]), limits=REPLAY_LIMITS, processes=1)
        async with running(server) as url, aiohttp.ClientSession() as http:
            ws = await http.ws_connect(url)
            await ws.send_str(json.dumps(hello_message(plan, VENUE, DEST, START)))
            seen = []
            for due_s, payload in plan.messages:
                if due_s > 1.0:
                    break
                await (ws.send_bytes(payload) if isinstance(payload, bytes) else ws.send_str(payload))
            while not any(m.get("type") == "event" for m in seen):  # the walk runs in the process
                seen.append(json.loads((await asyncio.wait_for(ws.receive(), 60.0)).data))
            pid = server.walks.workers[0].proc.pid
            os.kill(pid, signal.SIGKILL)
            await asyncio.to_thread(server.walks.workers[0].proc.join, 10.0)
            for due_s, payload in plan.messages:
                if 1.0 < due_s <= 2.0:
                    await (ws.send_bytes(payload) if isinstance(payload, bytes) else ws.send_str(payload))
            while True:
                msg = await asyncio.wait_for(ws.receive(), 60.0)
                if msg.type != aiohttp.WSMsgType.TEXT:
                    break
                seen.append(json.loads(msg.data))
            await ws.close()
            after = await replay(url, plan, VENUE, DEST, START, speed=None, upto_s=2.0, timeout_s=60.0)
            return seen, after, pid, server.walks.workers[0].proc.pid
    seen, after, old_pid, new_pid = asyncio.run(go())
    assert [m["code"] for m in seen if m.get("type") == "error"] == ["internal"]
    assert new_pid != old_pid and after.errors == [] and after.bye["reason"] == "stop" and after.events
