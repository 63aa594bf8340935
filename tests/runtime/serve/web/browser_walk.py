"""One visitor's walk through the web client in a real headless Chromium, as a user does it.

The page is opened through a :class:`~tests.runtime.serve.web.walkfeed.Relay` (so that the test
can cut its connection like a Wi-Fi drop), the destination is chosen by tapping its button, and
every screen is photographed at phone size and audited with axe-core on the way.

Camera and IMU alignment. Chromium's fake camera plays the y4m file from the moment the page
opens the camera, at the file's frame rate, on its own clock; the test cannot start it. So the
IMU follows the camera: the page records when the camera stream's media time was zero
(``window.arianna.camera.streamZeroT``: the first frame's ``requestVideoFrameCallback``
``captureTime - mediaTime``, on the page's ``performance.now()`` clock); the test maps that onto
its own clock (from the round trip of ``performance.now()`` reads) and from then on sets the
sensor overrides, about 60 times a second, to the mean of the walk's IMU samples since the
previous tick (:class:`~tests.runtime.serve.web.walkfeed.ImuFeed`): a late tick neither drifts
nor holds one sample over the gap, so the integral of the rates (the heading) is kept. Until that moment (the page has not opened the camera
yet) it plays the first second of the walk, standing still, in a loop, so that the sensors are
live when the page checks them. The page sends nothing from before its first camera frame, so
the live walk's time is the simulated walk's time minus ``first frame - stream zero``
(:attr:`WalkRun.time_shift_s`).
"""

from __future__ import annotations

import asyncio
import contextlib
import inspect
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tests.runtime.serve.web.walkfeed import ImuFeed, free_port, start_server

__all__ = ["CHROMIUM", "WalkRun", "run_walk"]

CHROMIUM = Path("/usr/bin/chromium")
AXE_JS = Path(__file__).parent / "fixtures" / "axe-core" / "axe.min.js"
PHONE = {"width": 390, "height": 844}

#: spies installed before any page script: what was spoken, vibrated and received
INIT_SCRIPT = r"""
(() => {
  const spy = window.__spy = { speech: [], cancels: 0, vibrate: [], received: [], tones: [] };
  const AC = window.AudioContext;
  if (AC) {
    const createOscillator = AC.prototype.createOscillator;
    AC.prototype.createOscillator = function () {
      const osc = createOscillator.call(this);
      const start = osc.start.bind(osc);
      osc.start = (when) => { spy.tones.push(osc.frequency.value); start(when); };
      return osc;
    };
  }
  const ss = window.speechSynthesis;
  if (ss) {
    const speak = ss.speak.bind(ss);
    ss.speak = (u) => {
      spy.speech.push({ text: u.text, lang: u.lang, t: performance.now() });
      try { speak(u); } catch (e) { spy.speech.push({ error: String(e) }); }
    };
    const cancel = ss.cancel.bind(ss);
    ss.cancel = () => { spy.cancels += 1; cancel(); };
  }
  navigator.vibrate = (p) => {
    spy.vibrate.push({ pattern: Array.isArray(p) ? p.slice() : p, t: performance.now() });
    return true;
  };
  const WS = window.WebSocket;
  window.WebSocket = class extends WS {
    constructor(...args) {
      super(...args);
      this.addEventListener("message", (m) => {
        if (typeof m.data === "string") spy.received.push({ t: performance.now(), msg: JSON.parse(m.data) });
      });
    }
  };
})();
"""


#: what the page says about itself (window.arianna), kept with the run
PAGE_STATS = """() => { const a = window.arianna || {};
  return { imuSource: a.imu && a.imu.source, imuRateHz: a.imu && a.imu.rateHz(), imuCount: a.imu && a.imu.count,
           framesCaptured: a.camera && a.camera.framesCaptured, framesSent: a.conn && a.conn.framesSent,
           framesSkipped: a.conn && a.conn.framesSkipped, token: a.conn && a.conn.token,
           camera: a.camera && a.camera.settings }; }"""


def chromium_args(y4m: Path) -> list[str]:
    return ["--no-sandbox", "--headless", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            "--disable-background-timer-throttling", "--disable-renderer-backgrounding",
            "--disable-backgrounding-occluded-windows",
            "--use-fake-ui-for-media-stream", "--use-fake-device-for-media-stream",
            f"--use-file-for-fake-video-capture={y4m}"]


async def launch_no_camera(p):
    """Headless Chromium with the run's flags but no fake camera file (Chromium's own test pattern:
    no tape in view), for the short page checks that do not walk."""
    return await p.chromium.launch(executable_path=str(CHROMIUM),
                                   args=[a for a in chromium_args(Path("x")) if "fake-video-capture" not in a])


async def upright_phone_page(browser, locale: str | None = None, init_script: str = INIT_SCRIPT):
    """A phone-sized context (camera and motion allowed, the spies installed) and its page, its
    motion sensors overridden to a phone held upright and still; returns (context, page)."""
    extra = {"locale": locale} if locale else {}
    ctx = await browser.new_context(viewport=PHONE, is_mobile=True, has_touch=True,
                                    permissions=["accelerometer", "gyroscope", "camera"], **extra)
    await ctx.add_init_script(init_script)
    page = await ctx.new_page()
    cdp = await ctx.new_cdp_session(page)
    for kind, xyz in (("accelerometer", (0.0, 6.9, 6.9)), ("gyroscope", (0.0, 0.0, 0.0))):
        await cdp.send("Emulation.setSensorOverrideEnabled", {"enabled": True, "type": kind})
        await cdp.send("Emulation.setSensorOverrideReadings", {"type": kind, "reading": {"xyz": dict(zip("xyz", xyz))}})
    return ctx, page


def visit_served(serve_args: list[str], tmp_path: Path, visit) -> dict:
    """``arianna serve SERVE_ARGS --insecure-http`` on a free loopback port for the length of
    ``visit(base_url, shots)`` (a coroutine returning what it saw); its screenshots in
    ``tmp_path/screens``, the server's log in ``tmp_path/serve.log``."""
    shots = tmp_path / "screens"
    shots.mkdir()
    port = free_port()
    server = start_server([*serve_args, "--insecure-http"], port, tmp_path / "serve.log")
    try:
        out = asyncio.run(visit(f"http://127.0.0.1:{port}", shots))
    finally:
        server.terminate()
        server.wait(15)
    print(f"screens in {shots}")
    return out


@dataclass
class WalkRun:
    """What one run saw (the test module asserts on it)."""

    speech: list[dict] = field(default_factory=list)
    vibrate: list[dict] = field(default_factory=list)
    received: list[dict] = field(default_factory=list)
    tones: list[float] = field(default_factory=list)
    screens: dict[str, Path] = field(default_factory=dict)
    axe: dict[str, list[dict]] = field(default_factory=dict)
    page_stats: dict = field(default_factory=dict)
    time_shift_s: float = float("nan")
    cut_at_page_ms: float = float("nan")
    staff: dict = field(default_factory=dict)
    motion_check: dict = field(default_factory=dict)
    module_checks: dict = field(default_factory=dict)
    cuts: int = 0
    arrived: bool = False
    missing_features: dict = field(default_factory=dict)
    sensor_failure: dict = field(default_factory=dict)
    console: list[str] = field(default_factory=list)

    def events(self) -> list[dict]:
        return [r["msg"] for r in self.received if r["msg"].get("type") == "event"]


async def audit(page, name: str, run: WalkRun, shots: Path) -> None:
    """Screenshot at phone size and an axe-core audit of what is on screen now."""
    await page.screenshot(path=str(_shot_path(run, shots, name)), full_page=True)
    if not await page.evaluate("typeof window.axe !== 'undefined'"):
        await page.add_script_tag(path=str(AXE_JS))
    result = await page.evaluate("async () => (await axe.run(document, { resultTypes: ['violations'] })).violations"
                                 ".map(v => ({ id: v.id, impact: v.impact, help: v.help, nodes: v.nodes.map(n => n.target.join(' ')) }))")
    run.axe[name] = result


async def spy(page) -> dict:
    return await page.evaluate("window.__spy")


async def wait_for(pred, timeout_s: float, what: str, poll_s: float = 0.1):
    deadline = time.perf_counter() + timeout_s
    while time.perf_counter() < deadline:
        got = pred()
        if inspect.isawaitable(got):
            got = await got
        if got:
            return got
        await asyncio.sleep(poll_s)
    raise TimeoutError(f"timed out after {timeout_s:.0f} s waiting for {what}")


def spoken(page, text: str):
    return page.evaluate("(text) => window.__spy.speech.some((u) => (u.text || '').includes(text))", text)


def received_kind(page, kind: str):
    return page.evaluate("(kind) => window.__spy.received.some((r) => r.msg.type === 'event' && r.msg.kind === kind)", kind)


def _shot_path(run: WalkRun, shots: Path, name: str) -> Path:
    path = shots / f"{len(run.screens) + 1:02d}-{name}.png"
    run.screens[name] = path
    return path


async def _choose_and_start(page, run: WalkRun, shots: Path, feed: ImuFeed) -> None:
    """Start, the destination tapped, the recording agreed to, until the camera's first frame."""
    await page.get_by_role("heading", name="Guide me along the tape").wait_for()
    await audit(page, "start", run, shots)
    await page.get_by_role("button", name="Start", exact=True).click()
    await page.get_by_role("heading", name="Where do you want to go?").wait_for()
    await audit(page, "destination", run, shots)
    await page.get_by_role("button", name="Cafe").click()
    consent = page.get_by_role("button", name="I agree, start guiding")
    walk_heading = page.get_by_role("heading", name="Guiding you to Cafe")
    await consent.or_(walk_heading).wait_for()
    if await consent.is_visible():
        await audit(page, "consent", run, shots)
        await consent.click()
    await walk_heading.wait_for()
    await wait_for(lambda: feed.zero_py, 20, "the camera's first frame")
    first_ms = await page.evaluate("window.arianna.camera.firstFrameT")
    run.time_shift_s = (first_ms - feed.zero_page_ms) / 1000.0


async def _drop_and_arrive(page, run: WalkRun, shots: Path, feed: ImuFeed, relay, cut_at_s: float) -> None:
    """The Wi-Fi drop at ``cut_at_s`` of walk (2 s down), the rest of the walk, the arrival."""
    await wait_for(lambda: feed.walk_time() >= cut_at_s, 60, f"walk time {cut_at_s} s")
    run.cut_at_page_ms = await page.evaluate("performance.now()")
    relay.cut(down_s=2.0)
    await wait_for(lambda: spoken(page, "Connection lost"), 10, "'Connection lost' spoken")
    await page.screenshot(path=str(_shot_path(run, shots, "connection-lost")), full_page=True)
    await wait_for(lambda: spoken(page, "Connection back"), 15, "'Connection back' spoken")
    await wait_for(lambda: feed.walk_time() >= 20.0, 60, "walk time 20 s")
    await page.screenshot(path=str(_shot_path(run, shots, "walk")), full_page=True)
    try:
        await wait_for(lambda: received_kind(page, "arrival"), 40, "the arrival event")
    except TimeoutError:
        run.arrived = False  # the tests that need the arrival fail and say so; the rest go on
        return
    run.arrived = True
    await page.get_by_role("heading", name="You have arrived at Cafe").wait_for()
    await audit(page, "arrived", run, shots)


async def _buttons_after_arrival(page, run: WalkRun, shots: Path) -> None:
    """A new destination, then Repeat, Where am I, Pause, Resume and Stop, through the server."""
    again = "Choose another destination" if run.arrived else "Change destination"
    await page.get_by_role("button", name=again).click()
    await page.get_by_role("heading", name="Where do you want to go?").wait_for()
    await page.get_by_role("button", name="Toilets").click()
    await page.get_by_role("heading", name="Guiding you to Toilets").wait_for()
    await audit(page, "walk-controls", run, shots)
    await page.get_by_role("button", name="Repeat last instruction").click()
    await wait_for(lambda: received_kind(page, "repeat"), 10, "the server's repeat event")
    await page.get_by_role("button", name="Where am I?").click()
    await wait_for(lambda: page.evaluate("window.__spy.received.some((r) => r.msg.type === 'where')"), 10,
                   "the answer to 'where am I'")
    await page.get_by_role("button", name="Pause guidance").click()
    await page.get_by_role("button", name="Resume guidance").click()
    await wait_for(lambda: spoken(page, "Guidance resumed."), 10, "'Guidance resumed' spoken")
    await asyncio.sleep(0.5)
    await page.get_by_role("button", name="Stop guidance").click()
    await page.get_by_role("heading", name="Guidance stopped").wait_for()
    await audit(page, "stopped", run, shots)


async def visitor_walk(ctx, base: str, imu: np.ndarray, relay, cut_at_s: float, run: WalkRun, shots: Path) -> None:
    """Open the page at the entrance, tap Start, tap the destination, agree, walk, lose and regain
    the connection, arrive, then change destination, press the buttons and stop."""
    page = await ctx.new_page()
    page.on("console", lambda m: run.console.append(f"{m.type}: {m.text}"))
    page.on("pageerror", lambda e: run.console.append(f"pageerror: {e}"))
    feed = ImuFeed(page, await ctx.new_cdp_session(page), imu)
    await feed.start()
    try:
        await page.goto(f"{base}/v/demo-museum?from=entrance")
        await _choose_and_start(page, run, shots, feed)
        await _drop_and_arrive(page, run, shots, feed, relay, cut_at_s)
        await feed.stop()
        await _buttons_after_arrival(page, run, shots)
    finally:
        s = await spy(page)
        run.speech, run.vibrate, run.received, run.tones = s["speech"], s["vibrate"], s["received"], s["tones"]
        run.page_stats.update(await page.evaluate(PAGE_STATS))
        run.page_stats["feed_ticks"] = feed.ticks
        await feed.stop()
        await page.close()


async def staff_view(ctx, base: str, imu: np.ndarray, run: WalkRun, shots: Path) -> None:
    """Staff mode: the camera picture with the detected tape drawn over it, state and event log."""
    page = await ctx.new_page()
    cdp = await ctx.new_cdp_session(page)
    feed = ImuFeed(page, cdp, imu)
    await feed.start()
    await page.goto(f"{base}/v/demo-museum?from=entrance&to=cafe&staff=1")
    await page.get_by_role("button", name="Start", exact=True).click()
    consent = page.get_by_role("button", name="I agree, start guiding")
    walk_heading = page.get_by_role("heading", name="Guiding you to Cafe")
    await consent.or_(walk_heading).wait_for()
    if await consent.is_visible():
        await consent.click()
    try:
        await wait_for(lambda: page.evaluate("document.getElementById('staff-caption').textContent.startsWith('Tape detected')"),
                       20, "the staff view's tape overlay")
        await asyncio.sleep(1.0)
        await audit(page, "staff", run, shots)
    finally:
        run.staff = await page.evaluate("""() => ({ caption: document.getElementById('staff-caption').textContent,
            log: [...document.querySelectorAll('#staff-log li')].map(li => li.textContent),
            state: [...document.querySelectorAll('#staff-state dt')].map(dt => dt.textContent + ': ' + dt.nextElementSibling.textContent),
            received: window.__spy.received.slice(-5) })""")
    await feed.stop()
    await page.close()


async def motion_conversion(ctx, base: str, run: WalkRun) -> None:
    """DeviceMotionEvent (the path iOS and older browsers take) through the page's converter."""
    page = await ctx.new_page()
    cdp = await ctx.new_cdp_session(page)
    await page.goto(f"{base}/v/demo-museum")
    for kind, xyz in (("accelerometer", (0.5, 2.5, 9.3)), ("gyroscope", (0.1, -0.2, 0.3))):
        await cdp.send("Emulation.setSensorOverrideEnabled", {"enabled": True, "type": kind})
        await cdp.send("Emulation.setSensorOverrideReadings",
                       {"type": kind, "reading": {"xyz": dict(zip("xyz", xyz))}})
    run.motion_check = await page.evaluate("""async () => {
        const { motionSample } = await import('/static/js/protocol.js');
        const ev = await new Promise((resolve) => window.addEventListener('devicemotion', resolve, { once: true }));
        return { sample: motionSample(ev), timeStamp: ev.timeStamp, now: performance.now() };
    }""")
    await page.close()


#: the page's speech queue and vibration loop against fakes that the checks control
MODULE_CHECKS = """async () => {
  const out = {};
  const said = [], cancels = [];
  const fake = { speak: (u) => said.push(u), cancel: () => cancels.push(said.length), getVoices: () => [] };
  Object.defineProperty(window, "speechSynthesis", { value: fake, configurable: true });
  const { Speaker } = await import("/static/js/speech.js");
  const sp = new Speaker("en");
  sp.say("A long place description.", "low");
  sp.say("Another place.", "low");
  sp.say("Turn left now.", "high");
  out.interrupt = { spoken: said.map((u) => u.text), cancelsBeforeHigh: cancels.slice(), queue: sp.queue.map((q) => q.text) };
  said[said.length - 1].onend();
  out.afterHigh = said.map((u) => u.text);
  const { Haptics } = await import("/static/js/haptics.js");
  const calls = [];
  navigator.vibrate = (p) => { calls.push(p); return true; };
  const h = new Haptics();
  h.play({ name: "on_tape", pattern_ms: [40, 110], repeat: 0 });
  h.play({ name: "turn_now", pattern_ms: [600], repeat: -1 });
  await new Promise((r) => setTimeout(r, 1000));
  h.stopLoop();
  out.haptics = calls;
  return out;
}"""


async def module_checks(ctx, base: str, run: WalkRun) -> None:
    """The speech priorities and the on-tape loop, in the browser against fakes (deterministic)."""
    page = await ctx.new_page()
    await page.goto(f"{base}/v/demo-museum")
    run.module_checks = await page.evaluate(MODULE_CHECKS)
    await page.close()


async def missing_features(browser, base: str, run: WalkRun, shots: Path) -> None:
    """A browser without vibration and Wake Lock (an iPhone): said once, and the page carries on.
    This context prefers the dark colour scheme, so the audit covers the dark colours too."""
    ctx = await browser.new_context(viewport=PHONE, is_mobile=True, has_touch=True, color_scheme="dark",
                                    permissions=["accelerometer", "gyroscope", "camera"])
    await ctx.add_init_script(INIT_SCRIPT + "\ndelete navigator.vibrate; delete Navigator.prototype.vibrate; delete Navigator.prototype.wakeLock;")
    page = await ctx.new_page()
    await page.goto(f"{base}/v/demo-museum?from=entrance")
    await page.get_by_role("button", name="Start", exact=True).click()
    await page.get_by_role("heading", name="Where do you want to go?").wait_for()
    await audit(page, "no-vibration-no-wakelock", run, shots)
    run.missing_features = await page.evaluate("""() => ({
        notes: [...document.querySelectorAll('#notes-list li')].map((li) => li.textContent),
        speech: window.__spy.speech.map((u) => u.text), vibrate: 'vibrate' in navigator })""")
    await ctx.close()


async def sensor_failure(browser, base: str, run: WalkRun, shots: Path) -> None:
    """No motion-sensor readings (no override): the end screen says so and offers "Try again";
    once the sensors give readings, that button starts the walk (then it is stopped)."""
    ctx = await browser.new_context(viewport=PHONE, is_mobile=True, has_touch=True,
                                    permissions=["accelerometer", "gyroscope", "camera"])
    await ctx.add_init_script(INIT_SCRIPT)
    page = await ctx.new_page()
    cdp = await ctx.new_cdp_session(page)
    out = run.sensor_failure
    try:
        await page.goto(f"{base}/v/demo-museum?from=entrance")
        await page.get_by_role("button", name="Start", exact=True).click()
        await page.get_by_role("button", name="Cafe").click()
        with contextlib.suppress(Exception):  # the server records: consent first
            await page.get_by_role("button", name="I agree, start guiding").click(timeout=10_000)
        await page.get_by_role("heading", name="Cannot guide").wait_for(timeout=20_000)
        await audit(page, "cannot-guide", run, shots)
        out.update(await page.evaluate(SCREEN_STATE))
        for kind, xyz in (("accelerometer", (0.0, 6.9, 6.9)), ("gyroscope", (0.0, 0.0, 0.0))):
            await cdp.send("Emulation.setSensorOverrideEnabled", {"enabled": True, "type": kind})
            await cdp.send("Emulation.setSensorOverrideReadings", {"type": kind, "reading": {"xyz": dict(zip("xyz", xyz))}})
        await page.get_by_role("button", name="Try again").click()
        with contextlib.suppress(Exception):
            await page.get_by_role("button", name="I agree, start guiding").click(timeout=10_000)
        await page.get_by_role("button", name="Where am I?").wait_for(timeout=20_000)
        with contextlib.suppress(Exception):  # the walk's first pose plans the route
            await page.wait_for_function("window.__spy.speech.some((u) => u.text.startsWith('Route to'))", timeout=20_000)
        out["after_retry"] = await page.evaluate(SCREEN_STATE)
        await page.get_by_role("button", name="Stop guidance").click()
    finally:
        await ctx.close()


SCREEN_STATE = """() => ({
    screen: document.body.dataset.screen, heading: document.querySelector(`#screen-${document.body.dataset.screen} h1`).textContent,
    focus: document.activeElement ? document.activeElement.textContent.trim() : null,
    text: document.getElementById('end-text').textContent,
    buttons: [...document.querySelectorAll('button')].filter((b) => b.offsetParent !== null).map((b) => b.textContent.trim()),
    assertive: document.getElementById('live-assertive').textContent,
    spoken: window.__spy.speech.map((u) => u.text) })"""


async def run_walk(run: WalkRun, base: str, y4m: Path, imu: np.ndarray, relay, shots: Path,
                   cut_at_s: float = 7.0) -> None:
    """The whole browser session; fills ``run`` with what it saw (also when a step fails)."""
    from playwright.async_api import async_playwright

    shots.mkdir(parents=True, exist_ok=True)
    async with async_playwright() as p:
        browser = await p.chromium.launch(executable_path=str(CHROMIUM), args=chromium_args(y4m))
        try:
            ctx = await browser.new_context(viewport=PHONE, device_scale_factor=1, is_mobile=True, has_touch=True,
                                            permissions=["accelerometer", "gyroscope", "camera"])
            await ctx.add_init_script(INIT_SCRIPT)
            await visitor_walk(ctx, base, imu, relay, cut_at_s, run, shots)
            await staff_view(ctx, base, imu, run, shots)
            await motion_conversion(ctx, base, run)
            await module_checks(ctx, base, run)
            await missing_features(browser, base, run, shots)
            await sensor_failure(browser, base, run, shots)
        finally:
            await browser.close()


def dump(run: WalkRun, path: Path) -> None:
    """The run as JSON, next to the screenshots (for a person reading a failure)."""
    data = {k: v for k, v in run.__dict__.items() if k != "screens"}
    data["screens"] = {k: str(v) for k, v in run.screens.items()}
    path.write_text(json.dumps(data, indent=1, default=str))
