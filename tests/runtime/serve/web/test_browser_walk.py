"""End to end: the phone web client in a real headless Chromium, guided live by ``arianna serve``.

One simulated walk (demo museum, entrance -> cafe, ~35 s, the phone at the server's default
height and pitch) is played to the page as its camera (a y4m file, 10 frames a second: the
runtime's optical flow runs at 10 Hz while walking, so the navigator sees what it would use of a
20 Hz camera) and as its motion sensors (DevTools sensor overrides, following the camera's clock:
see browser_walk.py). The visitor taps Start, taps Cafe, agrees to the recording and walks; at
7 s of walk the test cuts the page's connection for 2 s. Then the asserts below. The module
takes about 1-2 minutes, more on a loaded machine (the walk is real time; the simulation ~10 s
of CPU): the one browser test of the suite. It needs Debian's chromium at /usr/bin/chromium and
Python playwright (never a downloaded browser); without them it skips and says why.

Tolerance against ``arianna navigate`` on the same walk. The live path is not the replay: the
IMU arrives at the rate the renderer reads the overrides (20-40 Hz on this shared machine,
Chromium's most is 60; the walk has 100), the server drops frames that came late or when it fell
behind, the 2 s cut loses the frames of the gap. So the comparison is of what the visitor is
told, not of times: the first and the last event (start, arrival) with navigate's words; no turn prompt that navigate
did not give, and navigate's in its order, where one may be missing only if the live tracker said
"Position uncertain" instead (when unsure the runtime says so rather than guess); of all of
navigate's events at least 60 % pair up in order (difflib) with the live ones, a POI by its name
(its side, "on your left" / "behind you", depends on the heading at that moment; a frame the live
path dropped can cost a marker read-out). Numbers of metres may differ; the times of the paired
turn prompts and the arrival are checked within 3 s. This needs the walk played in real time:
when the machine could not (the server got under 4.5 frames a second, or the page under 25 IMU
samples a second, which happens at a load average of ~20 on 2 cores), the comparison skips and
prints the figures; every other assert still runs.
"""

from __future__ import annotations

import asyncio
import contextlib
import difflib
import io
import json
import os
import re
import struct
from pathlib import Path

import pytest

from runtime.guidance.earcons import EARCONS
from runtime.guidance.haptics import PATTERNS
from tests.conftest import REPO_ROOT
from tests.runtime.serve.web.browser_walk import CHROMIUM, WalkRun, dump, run_walk
from tests.runtime.serve.web.walkfeed import Relay, free_port, read_imu, start_server, write_y4m

pytestmark = pytest.mark.skipif(not CHROMIUM.exists(), reason=f"no Chromium at {CHROMIUM} (apt-get install chromium)")
pytest.importorskip("playwright", reason="Python playwright is not installed (pip install -e '.[test]')")

KEY_KINDS = ("start", "turn", "arrival")
REAL_TIME_FRAMES_HZ = 4.5  # [Hz] frames the server got, of the camera's 10, for a real-time run
REAL_TIME_IMU_HZ = 25.0  # [Hz] IMU samples the page got from the overrides, for a real-time run
PAIR_RATIO_MIN = 0.6  # [-] of navigate's events paired up in order with the live ones
KEY_TIME_TOL_S = 3.0  # [s] a paired turn prompt or the arrival, live vs navigate (walk time)
CUT_AT_S = 7.0  # [s] walk time of the Wi-Fi drop


def _cli_json(argv: list[str]) -> list[dict]:
    from runtime.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(argv)
    assert code == 0, f"arianna {' '.join(argv)} exited {code}"
    return [json.loads(line) for line in buf.getvalue().splitlines() if line.startswith("{")]


@pytest.fixture(scope="module")
def walk(tmp_path_factory) -> Path:
    rec = tmp_path_factory.mktemp("walk") / "rec"
    _cli_json(["simulate", str(REPO_ROOT / "venues" / "demo-museum"), "--from", "entrance", "--to", "cafe",
               "--walker", "brisk", "--phone-height-m", "1.1", "--pitch-deg", "20", "--seed", "0",
               "--out", str(rec), "--json"])
    return rec


@pytest.fixture(scope="module")
def expected(walk) -> list[dict]:
    """``arianna navigate`` on the same walk: the events the live path should reproduce."""
    rows = _cli_json(["navigate", str(REPO_ROOT / "venues" / "demo-museum"), "--recording", str(walk),
                      "--to", "cafe", "--json"])
    return [r for r in rows if "kind" in r]


@pytest.fixture(scope="module")
def live(walk, tmp_path_factory) -> tuple[WalkRun, Path]:
    out = tmp_path_factory.mktemp("web-client")
    y4m = out / "walk.y4m"
    write_y4m(walk, y4m, fps=10, pad_s=20.0)
    port = free_port()
    server = start_server([str(REPO_ROOT / "venues" / "demo-museum"), "--insecure-http", "--record", str(out / "recorded")],
                          port, out / "serve.log")
    relay = Relay(port)
    run = WalkRun()
    try:
        asyncio.run(run_walk(run, f"http://127.0.0.1:{relay.port}", y4m, read_imu(walk), relay, out / "screens",
                             cut_at_s=CUT_AT_S))
    finally:
        run.cuts = relay.cuts
        relay.close()
        server.terminate()
        server.wait(15)
        dump(run, out / "run.json")
    return run, out


def _first_destination_events(run: WalkRun) -> list[dict]:
    """The live events of the walk to Cafe (up to its arrival, or the next walk's start)."""
    out = []
    for e in run.events():
        if e["kind"] == "start" and out:
            break
        out.append(e)
        if e["kind"] == "arrival":
            break
    return out


_POI_LEAD = re.compile(r"^(You are passing|You have just passed|You are at|You are near|You have passed) ")


def _stage(e: dict) -> str:
    """The vibration of an event, by name, from a live message ({name, ...}) or navigate's timings."""
    from runtime.serve.messages import _BY_TIMINGS

    h = e.get("haptic")
    if isinstance(h, dict):
        return str(h.get("name", ""))
    known = _BY_TIMINGS.get(tuple(h or ()))
    return known.name if known is not None else ""


def _key(e: dict) -> tuple[str, ...]:
    """What an event tells: its kind and words, numbers of metres and "about" left out; a POI by its name only
    (whether it is "on your left" or "behind you" depends on the heading at that moment)."""
    text = re.sub(r"\d+(\.\d+)?", "#", e["text"])
    # "about" is the position's uncertainty at that moment (issue 20's calibrated sigma): the live tracker,
    # whose frames may drop under load, can be less sure than navigate on the whole recording
    text = text.replace("In about #", "In #").replace("about #", "#")
    if e["kind"] == "turn":  # which turn and which prompt (its vibration), not how sure the distance is:
        # an unsure near prompt is "In about 3 metres, turn right" where navigate said "Turn right now"
        text = re.sub(r"^In # metres?, ", "", text).replace(" now", "")
        return e["kind"], _stage(e), text[:1].lower() + text[1:]
    if e["kind"] in ("poi", "progress"):
        text = _POI_LEAD.sub("", text).split(",")[0].split(".")[0]
    return e["kind"], text


# ---- speech ---------------------------------------------------------------------------------------


def _require_real_time(run: WalkRun) -> None:
    """Skip a comparison with navigate when this machine could not play the walk in real time.

    The page's IMU comes at the rate the renderer gets CPU to read the overrides, its frames at
    the rate it gets to encode them; on a machine loaded many times over its cores (other test
    runs beside this one) that falls to a third, and the live tracker then lags the walk
    (missed steps, stale frames): what navigate says of the same walk is no longer what the live
    path was given. The rates are measured, printed, and the other asserts of this module run.
    """
    states = [r["msg"] for r in run.received if r["msg"]["type"] == "state" and r["msg"].get("destination") == "cafe"]
    arrival = next((e for e in run.events() if e["kind"] == "arrival"), None)
    if not states:
        return  # nothing to judge the rates by: let the comparison fail and say why
    walked_s = arrival["t_s"] if arrival is not None else (states[-1]["t_s"] or 0.0)
    frames_hz = states[-1]["frames"]["received"] / max(walked_s, 1.0)
    imu_hz = run.page_stats.get("imuRateHz") or 0.0
    if frames_hz < REAL_TIME_FRAMES_HZ or imu_hz < REAL_TIME_IMU_HZ:
        pytest.skip(f"not a real-time run: the server got {frames_hz:.1f} frames/s (of 10) and the page "
                    f"{imu_hz:.0f} IMU samples/s (need {REAL_TIME_FRAMES_HZ} and {REAL_TIME_IMU_HZ:.0f}): "
                    f"this machine is loaded (load average {os.getloadavg()[0]:.0f})")


def test_turn_prompts_and_arrival_are_spoken(live, expected):
    run, _ = live
    spoken = [u.get("text", "") for u in run.speech]
    turns = [e["text"] for e in _first_destination_events(run) if e["kind"] == "turn"]
    assert turns, "no turn prompt came"
    for text in turns:
        assert text in spoken, f"turn prompt {text!r} was sent but not spoken"
    arrival = [e["text"] for e in run.events() if e["kind"] == "arrival"]
    table = "\n".join(f"  {e['t_s']:6.1f} {e['kind']:10s} {e['text'][:60]}" for e in _first_destination_events(run))
    assert run.arrived and arrival, f"no arrival within 40 s of the walk's 20th second; live events:\n{table}"
    assert arrival[0] in spoken
    assert {u.get("lang") for u in run.speech} == {"en"}, "speech in the venue's language"


def test_a_turn_interrupts_a_place_description(live):
    run, _ = live
    checks = run.module_checks["interrupt"]
    assert checks["spoken"] == ["A long place description.", "Turn left now."]
    assert checks["cancelsBeforeHigh"] == [1], "the POI text was cut when the turn came"
    assert checks["queue"] == ["Another place."], "the waiting POI text comes after the turn"
    assert run.module_checks["afterHigh"][-1] == "Another place."


def test_the_buttons_repeat_answer_pause_and_resume(live):
    run, _ = live
    spoken = [u.get("text", "") for u in run.speech]
    repeat = [r["msg"] for r in run.received if r["msg"]["type"] == "event" and r["msg"]["kind"] == "repeat"]
    assert repeat and repeat[0]["text"] in spoken, "Repeat last instruction: the server's repeat was spoken"
    where = [r["msg"] for r in run.received if r["msg"]["type"] == "where"]
    assert where and where[0]["text"] in spoken, "Where am I?: the answer was spoken"
    assert where[0]["text"].startswith(("The camera sees the tape. ", "The camera does not see the tape now. ")), \
        "Where am I?: it says whether the camera sees the tape"
    assert "Guidance paused. Tap Resume guidance to go on." in spoken and "Guidance resumed." in spoken


# ---- vibration --------------------------------------------------------------------------------------


def _web(name: str) -> list[int]:
    t = list(PATTERNS[name].timings_ms)
    return t[1:] if t[0] == 0 else [0, *t]


def test_vibrate_patterns_are_the_runtimes(live):
    run, _ = live
    calls = [c["pattern"] for c in run.vibrate]
    for name in ("turn_ahead", "turn_now") + (("arrival",) if run.arrived else ()):
        assert _web(name) in calls, f"{name} {_web(name)} not vibrated; calls: {calls[:40]}"
    loop = _web("on_tape")
    assert any(isinstance(c, list) and len(c) > 2 and c[:2] == loop and len(c) % 2 == 0 for c in calls), \
        "the on-tape pulse train was not looped"
    assert 0 in calls, "the loop was never stopped (tape lost, connection lost or stop)"
    sent = [e["haptic"]["pattern_ms"] for e in run.events() if e.get("haptic") and e["haptic"].get("repeat", -1) < 0]
    for p in sent:
        assert p in calls, f"an event's pattern {p} was not vibrated"
    h = run.module_checks["haptics"]
    assert h[0][:2] == loop and h[1] == [600] and h[2][:2] == loop and h[3] == 0, \
        f"loop, then the one-shot, then the loop again, then off: {h}"


def test_earcons_are_the_runtimes_tones(live):
    run, _ = live
    tones = [round(f) for f in run.tones]
    for name in {e["earcon"] for e in run.events() if e.get("earcon")}:
        want = [round(f) for f in EARCONS[name]]
        assert any(tones[i:i + len(want)] == want for i in range(len(tones))), f"earcon {name} {want} not played"


# ---- the events against arianna navigate ---------------------------------------------------------------


def test_events_match_navigate_on_the_same_walk(live, expected):
    run, _ = live
    _require_real_time(run)
    got = _first_destination_events(run)
    want_keys = [_key(e) for e in expected]
    got_keys = [_key(e) for e in got]
    table = "\n".join(f"  {e['t_s']:6.1f} {e['kind']:10s} {e['text'][:60]}" for e in got)
    assert got_keys[0] == want_keys[0] and got_keys[0][0] == "start", table
    assert got_keys[-1] == want_keys[-1] and got_keys[-1][0] == "arrival", table
    # turns: never one that navigate did not give, in navigate's order; one may be missing only
    # where the live tracker said it was unsure instead (the runtime's rule: no turn when unsure)
    want_turns = [k for k in want_keys if k[0] == "turn"]
    got_turns = [k for k in got_keys if k[0] == "turn"]
    assert set(got_turns) <= set(want_turns), f"a turn prompt navigate never gave:\n{table}"
    it = iter(want_turns)
    assert all(k in it for k in got_turns), f"turn prompts out of order:\n{table}"
    missing = len(want_turns) - len(got_turns)
    assert missing <= sum(k[0] == "uncertain" for k in got_keys), f"turn prompts missing:\n{table}"
    sm = difflib.SequenceMatcher(a=want_keys, b=got_keys, autojunk=False)
    paired = sum(b.size for b in sm.get_matching_blocks())
    assert paired >= PAIR_RATIO_MIN * len(want_keys), f"{paired} of {len(want_keys)} events paired; live:\n{table}"
    shift = run.time_shift_s  # the live walk's time starts at the first frame the page sent
    want_t = {k: e["t_s"] for k, e in zip(want_keys, expected) if k[0] in ("turn", "arrival")}
    for k, e in zip(got_keys, got):
        if k in want_t:
            assert abs(e["t_s"] + shift - want_t[k]) <= KEY_TIME_TOL_S, \
                f"{k}: live at {e['t_s'] + shift:.1f} s, navigate at {want_t[k]:.1f} s"


# ---- connection ----------------------------------------------------------------------------------------


def test_a_dropped_connection_resumes_the_session(live):
    run, _ = live
    assert run.cuts == 1
    welcomes = [r["msg"] for r in run.received if r["msg"]["type"] == "welcome"]
    assert len(welcomes) >= 2 and not welcomes[0]["resumed"] and welcomes[1]["resumed"]
    assert welcomes[1]["session"] == welcomes[0]["session"]
    texts = [u.get("text", "") for u in run.speech]
    lost = texts.index("Connection lost, stand still.")
    back = texts.index("Connection back.")
    assert lost < back
    t_lost = run.speech[lost]["t"]
    t_back = run.speech[back]["t"]
    assert t_lost >= run.cut_at_page_ms
    between = [u["text"] for u in run.speech if t_lost < u["t"] < t_back]
    assert between == [], f"guided while disconnected: {between}"
    after = [r["msg"] for r in run.received if r["t"] > t_back and r["msg"]["type"] == "event"]
    assert any(e["kind"] == "turn" for e in after), "guidance went on after the reconnection"


def test_the_recorded_live_walk_replays_to_the_same_events(live):
    run, out = live
    assert "consent" in run.screens, "the page asked for consent before a recorded walk"
    recs = sorted(p for p in (out / "recorded").iterdir() if (p / "meta.yaml").exists())
    assert len(recs) >= 2, "arianna serve --record wrote the visitor's walk and the staff check"
    rows = _cli_json(["navigate", str(REPO_ROOT / "venues" / "demo-museum"), "--recording", str(recs[0]),
                      "--to", "cafe", "--json"])
    replay = [(_key(r)) for r in rows if "kind" in r]
    live_keys = [_key(e) for e in _first_destination_events(run)]
    assert replay[: len(live_keys)] == live_keys


# ---- screens ---------------------------------------------------------------------------------------------


def _png_size(path: Path) -> tuple[int, int]:
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", head[16:24])


def test_every_screen_passes_axe_and_is_photographed_at_phone_size(live):
    run, out = live
    audited = set(run.axe)
    assert {"start", "destination", "consent", "walk-controls", "stopped", "staff",
            "no-vibration-no-wakelock", "cannot-guide"} <= audited
    assert "arrived" in audited or not run.arrived
    bad = {name: [v for v in found if v["impact"] in ("serious", "critical")] for name, found in run.axe.items()}
    assert not any(bad.values()), json.dumps(bad, indent=1)
    for name, path in run.screens.items():
        w, h = _png_size(path)
        assert w == 390 and h >= 844, f"{name}: {w}x{h}"
    assert {"walk", "connection-lost"} <= set(run.screens)


def test_staff_view_draws_the_detection(live):
    run, _ = live
    assert run.staff["caption"].startswith("Tape detected"), run.staff
    assert any("start: Route to Cafe" in line for line in run.staff["log"]), run.staff["log"]
    state = dict(line.split(": ", 1) for line in run.staff["state"])
    assert state["tape seen"] == "yes" and state["recording"] == "yes"


def test_missing_vibration_and_wake_lock_are_said_once(live):
    run, _ = live
    mf = run.missing_features
    assert mf["vibrate"] is False
    assert len(mf["notes"]) == 2, mf["notes"]
    for needle in ("cannot vibrate", "cannot keep the screen on"):
        assert sum(needle in t for t in mf["speech"]) == 1, (needle, mf["speech"])


def test_devicemotion_is_converted_to_android_axes(live):
    run, _ = live
    sample = run.motion_check["sample"]
    assert sample is not None
    assert sample[1:] == pytest.approx([0.5, 2.5, 9.3, 0.1, -0.2, 0.3], abs=2e-3)
    assert run.page_stats["imuSource"] in ("generic-sensor", "devicemotion")


def test_a_sensor_failure_offers_try_again_and_it_starts_the_walk(live):
    """What the end screen says and what it offers agree: "Tap Try again", and a Try again button
    (focus on the heading, the text in the assertive live region) that starts the walk once the
    sensors give readings."""
    run, _ = live
    sf = run.sensor_failure
    assert sf.get("heading") == "Cannot guide", sf
    assert "Tap Try again" in sf["text"] and "Reload" not in sf["text"], sf["text"]
    assert sf["buttons"][0] == "Try again", sf["buttons"]
    assert sf["focus"] == "Cannot guide" and sf["assertive"] == sf["text"] and sf["text"] in sf["spoken"]
    assert sf.get("after_retry", {}).get("screen") == "walk", sf
    assert any(t.startswith("Route to Cafe") for t in sf["after_retry"]["spoken"]), sf["after_retry"]["spoken"]
