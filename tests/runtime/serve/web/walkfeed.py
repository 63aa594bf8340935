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

__all__ = ["Relay", "free_port", "read_imu", "start_server", "write_y4m"]


def write_y4m(recording: Path, out: Path, fps: int = 20) -> int:
    """Write the recording's frames as a y4m file at ``fps``; returns the number of frames written."""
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
    slots = int(round(times[-1] * fps)) + 1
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
