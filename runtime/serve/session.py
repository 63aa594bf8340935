"""One visitor session: validated messages in, guidance out; survives a dropped socket for a grace period.

Threads. Everything here runs on the event loop except :meth:`Walk.feed` (and the walk's start and
end), which run on the server's worker pool, one call at a time per session (:meth:`_pump`). Items
go: message -> walk clock -> :class:`Merger` (time order) -> ``inbox`` -> pump -> navigator. When
the pump falls behind, the oldest waiting frames are dropped (never the newest one, never IMU) so
that guidance stays live; a frame's latency is from its arrival to the end of its feed.

Rates are token buckets per session; an excess message is dropped and said (``rate``, at most
once in 5 s); a client that keeps flooding for 10 s is disconnected.
"""

from __future__ import annotations

import asyncio
import logging
import math
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from runtime.guidance.i18n import N_, tr
from runtime.serve.messages import event_message
from runtime.serve.protocol import (Control, Destination, FrameMsg, Hello, ImuBatch, Limits, Orientation,
                                    PressureBatch, ProtocolError)
from runtime.serve.timing import ClockEstimator, Merger, PendingFrame, WalkClock
from runtime.serve.venues import ServedVenue, camera_from_spec
from runtime.serve.workers import Walks
from runtime.values import ImuSample, PressureSample

__all__ = ["Session", "TokenBucket"]

log = logging.getLogger("arianna.serve")

_SEVEN = ",".join(["%.7g"] * 6)  # six values as round7 writes them
SLICE_ITEMS = 200  # [items] fed in one worker call at most (one call per arriving IMU batch, typically)
SLICE_FRAMES = 2  # [frames] fed in one worker call at most (the drop check runs between calls)
RATE_SAY_S = 5.0  # [s] between two 'rate' errors
RATE_BURST_S = 3.0  # [s] of a rate taken at once
FLOOD_S = 10.0  # [s] of sustained excess that ends the connection
LAG_WARN_REPEAT_S = 30.0  # [s] between two such warnings
AXES_CHECK_S = 2.0  # [s] of walk IMU looked at for the sign check
AXES_BAD_AZ = -6.0  # [m/s^2] mean az below this: gravity along -z, the signs were not converted


class TokenBucket:
    """``rate`` per second with a burst of ``burst``; counts the excess of the last ``FLOOD_S``."""

    def __init__(self, rate: float, burst: float) -> None:
        self.rate, self.burst = rate, burst
        self.tokens = burst
        self.t = time.monotonic()
        self.excess: deque[float] = deque()

    def take(self, now: float, n: float = 1.0) -> bool:
        self.tokens = min(self.burst, self.tokens + (now - self.t) * self.rate)
        self.t = now
        if self.tokens >= n:
            self.tokens -= n
            return True
        self.excess.append(now)
        while self.excess and self.excess[0] < now - FLOOD_S:
            self.excess.popleft()
        return False

    def flooding(self) -> bool:
        """More excess in the last FLOOD_S than the rate allows in that time."""
        return len(self.excess) > self.rate * FLOOD_S


@dataclass
class Counters:
    frames_received: int = 0
    frames_dropped_late: int = 0
    frames_dropped_behind: int = 0
    frames_dropped_rate: int = 0
    frames_dropped_bad: int = 0
    imu_received: int = 0
    imu_dropped_late: int = 0
    pressure_received: int = 0
    pressure_dropped_late: int = 0
    events: int = 0
    latencies_ms: list = field(default_factory=list)


class Session:
    """A visitor's session; the server makes one per new ``hello`` (see ``runtime.serve.app``)."""

    def __init__(self, token: str, served: ServedVenue, hello: Hello, limits: Limits, walks: Walks,
                 record_dir: Path | None, send: Callable[[dict], None], camera_file=None) -> None:
        self.token = token
        self.served = served
        self.hello = hello
        self.limits = limits
        self.walks = walks
        self.record_dir = record_dir
        self.send = send  # the attached connection's outbox (a no-op while detached)
        # the hello's intrinsics, else the server's --camera or the phone model's calibration, else its field of view
        self.camera = camera_from_spec(hello.camera, camera_file, str((hello.device or {}).get("model", "")))
        self.start = hello.start
        self.profile = hello.profile or "shortest"  # the visitor's route needs (a venue with levels)
        self.language = served.language  # what the visitor hears (the server sets it: Server._start)
        self.destination: str | None = None
        self.walking = False  # the walk exists (in a worker): items are fed
        self.snapshot: dict[str, Any] | None = None  # its latest state (from the worker)
        self.clock: WalkClock | None = None
        self.estimator = ClockEstimator()
        self.merger = Merger()
        self.inbox: deque = deque()
        self.n = Counters()
        self.paused = False
        self.ended = False  # no more items are taken
        self.finished = False  # the walk and its recording are closed
        self._ending = False
        self.detached_at: float | None = None
        self.stats = hello.stats
        self.created = time.monotonic()
        self.recording_path: Path | None = None
        self._pump_task: asyncio.Task | None = None
        self._lock = asyncio.Lock()
        self._starting = False
        self._said: dict[str, float] = {}
        self._axes: list[float] = []
        self._axes_done = False
        self._live: dict[str, Any] = {"protocol": 1, "orientation": [[0.0, hello.orientation or "unknown"]],
                                      "destinations": [], "user_agent": (hello.device or {}).get("user_agent", "")}
        # bursts of RATE_BURST_S of the rate: messages that waited in the socket while the server was busy
        # (a starved event loop reads them at once) are not a flood; a flood is still stopped within seconds
        self.text_rate = TokenBucket(limits.max_text_hz, RATE_BURST_S * limits.max_text_hz)
        self.frame_rate = TokenBucket(limits.max_frame_hz, RATE_BURST_S * limits.max_frame_hz)
        self.imu_rate = TokenBucket(limits.max_imu_hz, RATE_BURST_S * limits.max_imu_hz)
        self.pressure_rate = TokenBucket(limits.max_pressure_hz, RATE_BURST_S * limits.max_pressure_hz)

    @property
    def ending(self) -> bool:
        """The walk is being (or has been) ended."""
        return self._ending

    # ------------------------------------------------------------------ messages

    def error(self, err: ProtocolError) -> None:
        """Send an error; a ``rate`` error at most once in RATE_SAY_S."""
        now = time.monotonic()
        if err.code == "rate" and not err.fatal and now - self._said.get("rate", -math.inf) < RATE_SAY_S:
            return
        self._said[err.code] = now
        self.send(err.to_message(self.language))

    def check_text_rate(self, now: float) -> None:
        if not self.text_rate.take(now):
            self._rate_excess(self.text_rate, N_("text messages"), self.limits.max_text_hz)

    def _rate_excess(self, bucket: TokenBucket, what: str, limit: float) -> None:
        if bucket.flooding():
            raise ProtocolError("rate", N_("{what} kept coming faster than {limit} a second for {seconds} s: "
                                           "disconnected"), fatal=True,
                                fields={"what": tr(self.language).gettext(what), "limit": f"{limit:g}",
                                        "seconds": f"{FLOOD_S:g}"})
        raise ProtocolError("rate", f"{what} are coming faster than {limit:g} a second; the excess is dropped")

    def on_imu(self, batch: ImuBatch, now: float) -> None:
        if not batch.rows:
            return
        self.estimator.add(now * 1000.0, batch.rows[-1][0])
        if not self.imu_rate.take(now, len(batch.rows)):
            self._rate_excess(self.imu_rate, N_("IMU samples"), self.limits.max_imu_hz)
        self.n.imu_received += len(batch.rows)
        if self.clock is None:
            return  # no walk yet (choosing a destination): nothing is navigated or stored
        walk_t_s, add = self.clock.t_s, self.merger.add_imu
        for row in batch.rows:
            # the values at the 7 significant digits a recording stores (round7), six in one formatting
            sample = ImuSample(walk_t_s(row[0]), *map(float, (_SEVEN % row[1:]).split(",")))
            if not add(sample, now):
                self.n.imu_dropped_late += 1
            elif not self._axes_done:
                self._check_axes(sample)
        self._release(now)

    def on_pressure(self, batch: PressureBatch, now: float) -> None:
        """Barometer readings (the page sends them when the phone's browser has a pressure sensor)."""
        if not batch.rows:
            return
        self.estimator.add(now * 1000.0, batch.rows[-1][0])
        if not self.pressure_rate.take(now, len(batch.rows)):
            self._rate_excess(self.pressure_rate, N_("pressure readings"), self.limits.max_pressure_hz)
        self.n.pressure_received += len(batch.rows)
        if self.clock is None:
            return
        for t_ms, hpa in batch.rows:  # (hPa at the 5 decimals pressure.csv keeps: a recording replays the same)
            if not self.merger.add_pressure(PressureSample(self.clock.t_s(t_ms), round(hpa, 5))):
                self.n.pressure_dropped_late += 1
        self._release(now)

    def on_frame(self, frame: FrameMsg, now: float) -> None:
        self.estimator.add(now * 1000.0, frame.t_ms)
        self.n.frames_received += 1
        if not self.frame_rate.take(now):
            self.n.frames_dropped_rate += 1
            self._rate_excess(self.frame_rate, N_("camera frames"), self.limits.max_frame_hz)
        if (frame.width, frame.height) != (self.camera.width, self.camera.height):
            self.n.frames_dropped_bad += 1
            raise ProtocolError("bad_frame", f"a frame is {frame.width}x{frame.height}, but hello.camera said "
                                f"{self.camera.width}x{self.camera.height}; it is dropped")
        if self.clock is None:
            return
        if not self.merger.add_frame(PendingFrame(self.clock.t_s(frame.t_ms), frame.data, now), now):
            self.n.frames_dropped_late += 1
        self._release(now)

    def _check_axes(self, sample: ImuSample) -> None:
        if sample.t_s > AXES_CHECK_S + (self._axes[0] if self._axes else sample.t_s):
            self._axes_done = True
            if len(self._axes) > 10 and sum(self._axes[1:]) / (len(self._axes) - 1) < AXES_BAD_AZ:
                self.error(ProtocolError("imu_axes", "the accelerometer reads gravity along -z, as if the screen "
                                         "faced the floor: the page may not convert the iPhone's signs (PROTOCOL.md)"))
            return
        if not self._axes:
            self._axes.append(sample.t_s)
        self._axes.append(sample.az)

    async def on_control(self, msg: Control) -> None:
        if msg.action == "stop":
            await self.end("stop")
            return
        if not self.walking:
            raise ProtocolError("not_ready", f"'{msg.action}' needs a walk: choose a destination first")
        t_s = self.snapshot["t_s"] or 0.0
        if msg.action == "where":
            text, snap = await self._call("where_text")
            self.send({"type": "where", "text": text, "edge": snap["edge"], "next_junction": snap["next_junction"],
                       "distance_left_m": snap["distance_left_m"], "position_known": snap["position_known"]})
        elif msg.action == "pause":
            self.paused = True
        elif msg.action in ("repeat", "resume"):
            self.paused = False if msg.action == "resume" else self.paused
            ev, _ = await self._call("repeat", t_s)
            if ev is not None:
                self.send(event_message(ev))

    async def _call(self, name: str, *args: Any) -> tuple[Any, dict]:
        async with self._lock:  # one call at a time per walk, feeds included
            out, self.snapshot = await self.walks.call(self.token, name, *args)
        return out, self.snapshot

    async def on_destination(self, msg: Destination) -> None:
        poi = self.served.poi(msg.id)
        if poi is None:
            names = ", ".join(f"{p.id} ({p.name})" for p in self.served.destinations())
            raise ProtocolError("unknown_destination", f"{self.served.venue.name} has no destination {msg.id!r}; "
                                f"it has: {names}")
        profile = msg.profile or self.profile
        if not self.walking:
            self.profile = profile
            await self.begin(poi.id)
            return
        problem, _ = await self._call("change_destination", poi.id, profile if self.served.venue.levels else None)
        if problem:  # no route meets the needs from here: the walk goes on as it was
            now = self.served.poi(self.destination)
            name = self.served.poi_name(now.id, self.language) if now else self.destination
            raise ProtocolError("no_route", N_("{problem} Guidance to {destination} goes on."),
                                fields={"problem": problem, "destination": name}, destination=poi.id, profile=profile)
        self.destination = poi.id
        self.profile = profile
        self._live["destinations"].append([self.snapshot["t_s"] or 0.0, poi.id])

    def on_orientation(self, msg: Orientation) -> None:
        if len(self._live["orientation"]) < 1000:
            t_s = self.snapshot["t_s"] if self.snapshot is not None else None
            self._live["orientation"].append([t_s or 0.0, msg.value])

    # ------------------------------------------------------------------ walk

    async def begin(self, destination: str, at_hello: bool = False) -> None:
        """Start the walk towards ``destination`` (navigator and, with --record, the recording)."""
        if self.walking or self._starting:
            return
        problem = self.served.route_problem(self.start, destination, self.profile, self.language)
        if problem:  # said plainly; no walk yet: the visitor chooses other needs or another destination
            raise ProtocolError("no_route", problem, destination=destination, profile=self.profile)
        self._starting = True
        self.destination = destination
        path = self._recording_path() if self.record_dir is not None else None
        device = (self.hello.device or {}).get("model", "")
        try:
            self.snapshot = await self.walks.create(self.token, self.served.id, destination, self.start, self.camera,
                                                    path, device, self._live, self.language, self.profile)
        finally:
            self._starting = False
        self.walking = True
        self.recording_path = path
        self.clock = WalkClock(self.hello.t0_ms if at_hello else None)
        self._live["destinations"].append([0.0, destination])

    def _recording_path(self) -> Path:
        stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
        return self.record_dir / f"{self.served.id}-{stamp}-{self.token[:4].lower()}"

    def _release(self, now: float) -> None:
        ready = self.merger.ready()
        if ready:
            self.inbox.extend(ready)
        if (self.inbox and (self._pump_task is None or self._pump_task.done()) and self.walking
                and not self._ending):
            self._pump_task = asyncio.get_running_loop().create_task(self._pump())

    def _take_slice(self, now: float) -> list:
        inbox = self.inbox
        frames = [i for i, it in enumerate(inbox) if isinstance(it, PendingFrame)]
        drop = set()
        backlog, wait_s = self.limits.max_frame_backlog, self.limits.max_frame_wait_ms / 1000.0
        for i in frames[:-1]:  # never the newest frame
            if len(frames) - len(drop) > backlog or now - inbox[i].arrived_s > wait_s:
                drop.add(i)
        if drop:
            self.n.frames_dropped_behind += len(drop)
            kept = [it for i, it in enumerate(inbox) if i not in drop]
            inbox.clear()
            inbox.extend(kept)
        out = []
        frames_out = 0
        while inbox and len(out) < SLICE_ITEMS and frames_out < SLICE_FRAMES:
            item = inbox.popleft()
            out.append(item)
            frames_out += isinstance(item, PendingFrame)
        return out

    async def _pump(self) -> None:
        while self.inbox and not self.ended and self.walking:
            items = self._take_slice(time.monotonic())
            try:
                async with self._lock:
                    fed = await self.walks.feed(self.token, items)
                    self.snapshot = fed.snapshot
            except Exception:  # a bug in the runtime: this session ends, the server goes on
                log.exception("session %s: the navigator failed", self.token[:6])
                self.send(ProtocolError("internal", N_("the server failed on this walk; start again"),
                                        fatal=True).to_message(self.language))
                await self.end("internal")
                return
            self.n.frames_dropped_bad += fed.frames_bad
            self.n.events += len(fed.events)
            if not self.paused:
                for ev in fed.events:
                    self.send(event_message(ev))
            if self.stats:  # from a frame's arrival to its events handed to the connection
                done = time.monotonic()
                self.n.latencies_ms.extend((done - a) * 1000.0 for a in fed.frame_arrivals_s)

    def tick(self, now: float) -> None:
        """Called about every 50 ms: releases items whose wait is over; says so when guidance lags."""
        if self.clock is not None and not self.ended:
            self._release(now)
            lag = self.lag_s()
            if lag > self.limits.lag_warn_s and now - self._said.get("overloaded", -math.inf) > LAG_WARN_REPEAT_S:
                self.error(ProtocolError("overloaded", f"the server is too busy: guidance is {lag:.0f} s behind; "
                                         "stand still until it catches up, or ask the staff"))

    def lag_s(self) -> float:
        """How far the navigator is behind what the phone has sent [s of walk time] (0 when it is not)."""
        if self.snapshot is None or not self.inbox:
            return 0.0
        done = self.snapshot["t_s"] if self.snapshot["t_s"] is not None else 0.0
        return max(0.0, self.merger.latest_t_s - done)

    def state(self) -> dict[str, Any]:
        """The ``state`` message."""
        snap = dict(self.snapshot) if self.snapshot is not None else {
            "t_s": None, "destination": None, "arrived": False, "position_known": False, "tape_visible": None,
            "sigma_m": None, "edge": None, "offset_m": None, "distance_left_m": None, "tape": None}
        for key in ("next_junction", "frames_fed", "cpu_s"):
            snap.pop(key, None)
        offset, jitter = self.estimator.estimate()
        n = self.n
        msg = {"type": "state", **snap, "paused": self.paused, "recording": self.record_dir is not None,
               "frames": {"received": n.frames_received,
                          "processed": self.snapshot["frames_fed"] if self.snapshot else 0,
                          "dropped_late": n.frames_dropped_late, "dropped_behind": n.frames_dropped_behind,
                          "dropped_rate": n.frames_dropped_rate, "dropped_bad": n.frames_dropped_bad},
               "imu": {"received": n.imu_received, "dropped_late": n.imu_dropped_late},
               **({"pressure": {"received": n.pressure_received, "dropped_late": n.pressure_dropped_late}}
                  if n.pressure_received else {}),
               "clock": {"offset_ms": _r(offset), "jitter_ms": _r(jitter)}, "lag_s": round(self.lag_s(), 2)}
        if self.stats:
            msg["frame_latency_ms"] = [round(v, 2) for v in n.latencies_ms]
            n.latencies_ms = []
        return msg

    # ------------------------------------------------------------------ resume and end

    def resume(self, hello: Hello, send: Callable[[dict], None], now: float) -> None:
        """Attach a new connection; a restarted client clock is re-based so the walk time goes on."""
        if (hello.camera.width, hello.camera.height) != (self.camera.width, self.camera.height):
            raise ProtocolError("bad_resume", N_("the camera size changed; start a new session"), fatal=True,
                                lang=self.language)
        self.send = send
        gap_s = now - self.detached_at if self.detached_at is not None else 0.0
        self.detached_at = None
        self.stats = hello.stats or self.stats
        if self.clock is not None and self.clock.origin_ms is not None:
            walk_now = (self.snapshot["t_s"] or 0.0) if self.snapshot else 0.0
            if self.clock.t_s(hello.t_ms) < walk_now - 1.0:
                self.clock.rebase(hello.t_ms, walk_now + gap_s)

    def detach(self, now: float) -> None:
        """The socket went away: wait for a resume."""
        self.send = _drop
        self.detached_at = now

    async def end(self, reason: str) -> None:
        """End the walk: finish the recording (atomically), say bye; idempotent."""
        if self._ending:
            return
        self._ending = True
        if self._pump_task is not None and not self._pump_task.done() and self._pump_task is not asyncio.current_task():
            try:
                await self._pump_task
            except Exception:
                log.exception("session %s: pump failed at the end", self.token[:6])
        if self.walking and reason in ("stop", "grace", "shutdown"):  # what waits is fed first
            self.inbox.extend(self.merger.ready(flush=True))
            await self._pump()
        self.ended = True
        path = None
        if self.walking:
            n = self.n
            extra = {**self._live, "end": reason, "frames_received": n.frames_received,
                     "frames_dropped_behind": n.frames_dropped_behind, "frames_dropped_late": n.frames_dropped_late,
                     "frames_dropped_rate": n.frames_dropped_rate, "frames_dropped_bad": n.frames_dropped_bad,
                     "imu_dropped_late": n.imu_dropped_late}
            try:
                path, _ = await self._call("close", extra)
            except Exception:
                log.exception("session %s: the recording could not be finished", self.token[:6])
                try:
                    await self._call("abort")
                except Exception:
                    log.exception("session %s: the walk could not be dropped", self.token[:6])
        self.finished = True
        state = self.state()
        bye = {"type": "bye", "reason": reason, "recording": path.name if path is not None else None,
               "frames": state["frames"], "imu": state["imu"], "events": self.n.events}
        if self.snapshot is not None and "cpu_s" in self.snapshot:
            bye["cpu_s"] = {k: round(v, 4) for k, v in self.snapshot["cpu_s"].items()}
        if self.stats:
            bye["frame_latency_ms"] = state.get("frame_latency_ms", [])
        self.send(bye)


def _drop(msg: dict) -> None:
    """The outbox of a detached session: messages of the gap are stale."""


def _r(value: float) -> float | None:
    return round(value, 2) if math.isfinite(value) else None
