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
sensor overrides, about 60 times a second, to the walk's IMU sample at the same walk time. A late
tick skips samples instead of drifting. Until that moment (the page has not opened the camera
yet) it plays the first second of the walk, standing still, in a loop, so that the sensors are
live when the page checks them. The page sends nothing from before its first camera frame, so
the live walk's time is the simulated walk's time minus ``first frame - stream zero``
(:attr:`WalkRun.time_shift_s`).
"""

from __future__ import annotations

import asyncio
import inspect
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["CHROMIUM", "WalkRun", "run_walk"]

CHROMIUM = Path("/usr/bin/chromium")
AXE_JS = Path(__file__).parent / "fixtures" / "axe-core" / "axe.min.js"
PHONE = {"width": 390, "height": 844}
FEED_HZ = 60.0  # [Hz] sensor override updates (Chromium delivers motion sensors at up to 60 Hz)

#: spies installed before any page script: what was spoken, vibrated and received
INIT_SCRIPT = r"""
(() => {
  const spy = window.__spy = { speech: [], cancels: 0, vibrate: [], received: [] };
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


@dataclass
class WalkRun:
    """What one run saw (the test module asserts on it)."""

    speech: list[dict] = field(default_factory=list)
    vibrate: list[dict] = field(default_factory=list)
    received: list[dict] = field(default_factory=list)
    screens: dict[str, Path] = field(default_factory=dict)
    axe: dict[str, list[dict]] = field(default_factory=dict)
    page_stats: dict = field(default_factory=dict)
    time_shift_s: float = float("nan")
    cut_at_page_ms: float = float("nan")
    staff: dict = field(default_factory=dict)
    motion_check: dict = field(default_factory=dict)
    module_checks: dict = field(default_factory=dict)
    cuts: int = 0
    missing_features: dict = field(default_factory=dict)
    console: list[str] = field(default_factory=list)

    def events(self) -> list[dict]:
        return [r["msg"] for r in self.received if r["msg"].get("type") == "event"]


class ImuFeed:
    """Sets the accelerometer and gyroscope overrides from the walk's IMU, following the camera."""

    def __init__(self, page, cdp, imu: np.ndarray):
        self.page, self.cdp, self.imu = page, cdp, imu
        self.standing = imu[imu[:, 0] < 1.0]
        self.zero_py: float | None = None  # perf_counter() at walk time 0 (the camera's media time 0)
        self.zero_page_ms: float | None = None
        self._stop = asyncio.Event()
        self.ticks = 0

    async def start(self) -> None:
        for kind in ("accelerometer", "gyroscope"):
            await self.cdp.send("Emulation.setSensorOverrideEnabled", {"enabled": True, "type": kind})
        await self._set(self.standing[0])
        self._tasks = [asyncio.create_task(self._feed()), asyncio.create_task(self._watch_camera())]

    async def stop(self) -> None:
        self._stop.set()
        await asyncio.gather(*self._tasks)

    def walk_time(self) -> float | None:
        return None if self.zero_py is None else time.perf_counter() - self.zero_py

    def _send(self, row) -> list[asyncio.Task]:
        """Both overrides as tasks: the CDP pipe keeps their order, the feed does not wait for it."""
        _, ax, ay, az, gx, gy, gz = (float(v) for v in row)
        return [asyncio.create_task(self.cdp.send("Emulation.setSensorOverrideReadings", {"type": kind, "reading": {"xyz": xyz}}))
                for kind, xyz in (("accelerometer", {"x": ax, "y": ay, "z": az}), ("gyroscope", {"x": gx, "y": gy, "z": gz}))]

    async def _set(self, row) -> None:
        await asyncio.gather(*self._send(row))

    def _row_at(self, since_t: float, walk_t: float) -> np.ndarray:
        """The mean of the walk's samples in (since_t, walk_t]: a late tick keeps the integral of
        the rates (heading) instead of holding one sample for the whole gap."""
        t = self.imu[:, 0]
        a, b = np.searchsorted(t, since_t, side="right"), np.searchsorted(t, walk_t, side="right")
        if b > a:
            return self.imu[a:b].mean(axis=0)
        return self.imu[min(b, len(t) - 1)]

    async def _feed(self) -> None:
        from playwright.async_api import Error as PlaywrightError

        i = 0
        period = 1.0 / FEED_HZ
        inflight: list[asyncio.Task] = []
        next_t = time.perf_counter()
        last_walk_t = None
        while not self._stop.is_set():
            walk_t = self.walk_time()
            inflight = [t for t in inflight if not t.done()]
            if len(inflight) < 8:  # else the browser is behind: the next tick covers this one
                if walk_t is None:
                    row = self.standing[i % len(self.standing)]
                    i += 1
                else:
                    row = self._row_at(walk_t - period if last_walk_t is None else last_walk_t, walk_t)
                    last_walk_t = walk_t
                inflight += self._send(row)
                self.ticks += 1
            next_t = max(next_t + period, time.perf_counter() - period)
            await asyncio.sleep(max(0.0, next_t - time.perf_counter()))
        for t in inflight:
            try:
                await t
            except PlaywrightError:  # the page closed under it
                pass

    async def _watch_camera(self) -> None:
        from playwright.async_api import Error as PlaywrightError

        while not self._stop.is_set() and self.zero_py is None:
            try:
                zero = await self.page.evaluate("window.arianna && window.arianna.camera ? window.arianna.camera.streamZeroT : null")
            except PlaywrightError:  # the page is navigating: ask again
                zero = None
            if zero is not None:
                self.zero_page_ms = zero
                self.zero_py = await page_to_py(self.page, zero)
                return
            await asyncio.sleep(0.02)


async def page_to_py(page, page_ms: float) -> float:
    """perf_counter() time of a page performance.now() value (best of five round trips)."""
    best = None
    for _ in range(5):
        a = time.perf_counter()
        now_ms = await page.evaluate("performance.now()")
        b = time.perf_counter()
        if best is None or b - a < best[0]:
            best = (b - a, (a + b) / 2 - now_ms / 1000.0)
    return page_ms / 1000.0 + best[1]


async def audit(page, name: str, run: WalkRun, shots: Path) -> None:
    """Screenshot at phone size and an axe-core audit of what is on screen now."""
    path = shots / f"{len(run.screens) + 1:02d}-{name}.png"
    await page.screenshot(path=str(path), full_page=True)
    run.screens[name] = path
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


async def visitor_walk(ctx, base: str, imu: np.ndarray, relay, cut_at_s: float, run: WalkRun, shots: Path) -> None:
    """Open the page at the entrance, tap Start, tap the destination, agree, walk, lose and regain
    the connection, arrive, then change destination and stop."""
    page = await ctx.new_page()
    page.on("console", lambda m: run.console.append(f"{m.type}: {m.text}"))
    page.on("pageerror", lambda e: run.console.append(f"pageerror: {e}"))
    cdp = await ctx.new_cdp_session(page)
    feed = ImuFeed(page, cdp, imu)
    await feed.start()
    try:
        await page.goto(f"{base}/v/demo-museum?from=entrance")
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

        await wait_for(lambda: feed.walk_time() >= cut_at_s, 60, f"walk time {cut_at_s} s")
        run.cut_at_page_ms = await page.evaluate("performance.now()")
        relay.cut(down_s=2.0)
        await wait_for(lambda: spoken(page, "Connection lost"), 10, "'Connection lost' spoken")
        await page.screenshot(path=str(shots / f"{len(run.screens) + 1:02d}-connection-lost.png"), full_page=True)
        run.screens["connection-lost"] = shots / f"{len(run.screens) + 1:02d}-connection-lost.png"
        await wait_for(lambda: spoken(page, "Connection back"), 15, "'Connection back' spoken")
        await wait_for(lambda: feed.walk_time() >= 20.0, 60, "walk time 20 s")
        path = shots / f"{len(run.screens) + 1:02d}-walk.png"
        await page.screenshot(path=str(path), full_page=True)
        run.screens["walk"] = path

        await wait_for(lambda: received_kind(page, "arrival"), 40, "the arrival event")
        await page.get_by_role("heading", name="You have arrived at Cafe").wait_for()
        await audit(page, "arrived", run, shots)
        await feed.stop()

        await page.get_by_role("button", name="Choose another destination").click()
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
    finally:
        s = await spy(page)
        run.speech, run.vibrate, run.received = s["speech"], s["vibrate"], s["received"]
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
        finally:
            await browser.close()


def dump(run: WalkRun, path: Path) -> None:
    """The run as JSON, next to the screenshots (for a person reading a failure)."""
    data = {k: v for k, v in run.__dict__.items() if k != "screens"}
    data["screens"] = {k: str(v) for k, v in run.screens.items()}
    path.write_text(json.dumps(data, indent=1, default=str))
