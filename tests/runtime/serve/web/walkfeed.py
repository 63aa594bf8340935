"""What the browser test feeds the page: a simulated walk as a y4m camera file and IMU overrides,
the server under test, and a TCP relay that can cut the page's connections (a Wi-Fi drop).

y4m (YUV4MPEG2) is a header line, then per frame ``FRAME\\n`` and the planar I420 bytes (Y at
full size, U and V at half size): Chromium's ``--use-file-for-fake-video-capture`` plays it at the
header's frame rate and loops. Frames the simulator dropped are filled by repeating the previous
one, so that frame k of the file is walk time k / fps; a lower ``fps`` than the recording's takes
the frame nearest to each slot.
"""

from __future__ import annotations

import asyncio
import csv
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import cv2
import numpy as np

__all__ = ["ImuFeed", "Relay", "free_port", "page_to_py", "read_imu", "start_server", "write_y4m"]

FEED_HZ = 60.0  # [Hz] sensor override updates (Chromium delivers motion sensors at up to 60 Hz)


def write_y4m(recording: Path, out: Path, fps: int = 20, pad_s: float = 0.0) -> int:
    """Write the recording's frames as a y4m file at ``fps``, then its last frame for ``pad_s``
    more seconds (the walker stands at the destination: the camera does not loop back to the
    start while the test still looks); returns the number of frames written."""
    times = []
    with open(recording / "frames.csv", newline="") as f:
        for row in csv.DictReader(f):
            times.append(float(row["t_s"]))
    cap = cv2.VideoCapture(str(recording / "frames.avi"))
    frames = []
    while True:
        ok, bgr = cap.read()
        if not ok:
            break
        frames.append(bgr)
    cap.release()
    if len(frames) != len(times):
        raise ValueError(f"{recording}: {len(frames)} frames in the video, {len(times)} rows in frames.csv")
    h, w = frames[0].shape[:2]
    slots = int(round((times[-1] + pad_s) * fps)) + 1
    with open(out, "wb") as f:
        f.write(f"YUV4MPEG2 W{w} H{h} F{fps}:1 Ip A1:1 C420jpeg\n".encode())
        t = np.asarray(times)
        for k in range(slots):
            j = int(np.argmin(np.abs(t - k / fps)))  # the frame nearest to the slot's time
            f.write(b"FRAME\n")
            f.write(cv2.cvtColor(frames[j], cv2.COLOR_BGR2YUV_I420).tobytes())
    return slots


def read_imu(recording: Path) -> np.ndarray:
    """imu.csv as an (n, 7) array: t_s, ax, ay, az, gx, gy, gz."""
    return np.loadtxt(recording / "imu.csv", delimiter=",", skiprows=1, usecols=range(7))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(args: list[str], port: int, log: Path, timeout_s: float = 20.0) -> subprocess.Popen:
    """``python -m runtime.cli serve ARGS`` on 127.0.0.1:port; returns once it answers HTTP."""
    logf = open(log, "wb")
    proc = subprocess.Popen([sys.executable, "-m", "runtime.cli", "serve", *args, "--host", "127.0.0.1",
                             "--port", str(port)], stdout=logf, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"arianna serve exited with {proc.returncode}: {log.read_text()}")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return proc
        except OSError:
            time.sleep(0.1)
    proc.kill()
    raise RuntimeError(f"arianna serve did not listen on port {port} within {timeout_s} s: {log.read_text()}")


class Relay:
    """A TCP relay 127.0.0.1:listen -> 127.0.0.1:target in its own thread; cut() drops every
    connection it carries (both sides see a reset, as when Wi-Fi goes) and refuses new ones for
    ``down_s`` seconds (the Wi-Fi is still gone), then relays again."""

    def __init__(self, target_port: int):
        self.target_port = target_port
        self.port = free_port()
        self.cuts = 0
        self.refused = 0
        self._down_until = 0.0
        self._writers: set[asyncio.StreamWriter] = set()
        self._loop = asyncio.new_event_loop()
        self._ready = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        self._ready.wait(5)

    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)
        self._server = self._loop.run_until_complete(asyncio.start_server(self._client, "127.0.0.1", self.port))
        self._ready.set()
        self._loop.run_forever()

    async def _client(self, reader, writer) -> None:
        if time.monotonic() < self._down_until:
            self.refused += 1
            writer.transport.abort()
            return
        try:
            up_r, up_w = await asyncio.open_connection("127.0.0.1", self.target_port)
        except OSError:
            writer.close()
            return
        self._writers |= {writer, up_w}

        async def pipe(r, w):
            try:
                while data := await r.read(65536):
                    w.write(data)
                    await w.drain()
            except (ConnectionError, OSError):
                pass
            finally:
                w.close()
                self._writers.discard(w)

        await asyncio.gather(pipe(reader, up_w), pipe(up_r, writer))

    def cut(self, down_s: float = 0.0) -> None:
        """Abort every open connection (RST) and refuse new ones for ``down_s``; from any thread."""
        self._down_until = time.monotonic() + down_s

        def _abort():
            for w in list(self._writers):
                w.transport.abort()
            self._writers.clear()
        self.cuts += 1
        self._loop.call_soon_threadsafe(_abort)

    def close(self) -> None:
        self.cut()
        self._loop.call_soon_threadsafe(self._server.close)
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(5)


class ImuFeed:
    """Sets the accelerometer and gyroscope overrides of a page from the walk's IMU, following the
    page's camera (see browser_walk.py for why and how)."""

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
        """The gyroscope's mean over the walk's samples in (since_t, walk_t] (a late tick keeps the
        integral of the rates: the heading) and the accelerometer's sample nearest ``walk_t``
        (a mean would flatten the step peaks that the step detector counts). After the walk's
        end: its first second, standing still, in a loop (the walker has arrived and waits)."""
        t = self.imu[:, 0]
        if walk_t > t[-1]:
            return self.standing[int((walk_t - t[-1]) * FEED_HZ) % len(self.standing)]
        a, b = np.searchsorted(t, since_t, side="right"), np.searchsorted(t, walk_t, side="right")
        row = self.imu[min(max(b - 1, 0), len(t) - 1)].copy()
        if b > a:
            row[4:7] = self.imu[a:b, 4:7].mean(axis=0)
        return row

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
