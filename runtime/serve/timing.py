"""Live time: the client clock mapped to walk seconds, its offset and jitter, and the in-order merge.

* :class:`WalkClock`: ``t_s = (t_ms - origin_ms) / 1000`` rounded to 1 us (what a recording
  stores); the origin is ``hello.t0_ms`` or the first data item; :meth:`WalkClock.rebase` keeps
  the walk time going when a resumed client's clock restarted (a reloaded page).
* :class:`ClockEstimator`: ``d = arrival_ms - t_ms`` per message; over the last 10 s the minimum
  is the clock offset (the least delayed message), the 95th percentile above it the jitter.
* :class:`Merger`: IMU samples and frames in time order, IMU first at equal times, as
  ``Recording.stream`` gives them. An item not after the previous one of its stream, or before an
  item already fed, is dropped and counted (the recording reader drops such rows too); an item
  waits until the other stream has passed its time, or until its own stream is ``hold_s`` ahead of
  it (client time), and does not wait for a stream that stayed silent for ``stale_s`` while its
  own kept arriving (no camera: IMU goes on at once). The decision depends on the order of the
  messages and on their client times, not on how busy the server is when it reads them (a
  starved event loop must not turn waiting items into late ones).
  Barometer readings (a venue with levels) ride along: one goes out just before the first IMU
  sample or frame later than it, as ``arianna navigate`` merges a recording's ``pressure.csv``
  (``heapq.merge``: at equal times the sensor item first); one older than an item already fed
  is late.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass


from runtime.values import ImuSample, PressureSample

__all__ = ["WalkClock", "ClockEstimator", "Merger", "PendingFrame", "HOLD_S", "STALE_S"]

HOLD_S = 0.25  # [s] an item waits at most this long for the other stream
STALE_S = 1.0  # [s] a stream silent this long is not waited for
CLOCK_WINDOW_S = 10.0  # [s] offset and jitter from the messages of this window
CLOCK_MAX_SAMPLES = 2000  # [messages] kept for the estimate at most


@dataclass(frozen=True, slots=True)
class PendingFrame:
    """A frame not decoded yet: walk time, the encoded image, its arrival (server monotonic s)."""

    t_s: float
    data: bytes
    arrived_s: float


class WalkClock:
    """Client milliseconds to walk seconds."""

    def __init__(self, origin_ms: float | None = None) -> None:
        self.origin_ms = origin_ms

    def t_s(self, t_ms: float) -> float:
        """Walk time [s] of a client time [ms]; the first call fixes the origin when none is set."""
        if self.origin_ms is None:
            self.origin_ms = t_ms
        return round((t_ms - self.origin_ms) / 1000.0, 6)

    def rebase(self, client_now_ms: float, walk_now_s: float) -> None:
        """Make ``client_now_ms`` map to ``walk_now_s`` (a resumed client whose clock restarted)."""
        self.origin_ms = client_now_ms - walk_now_s * 1000.0


class ClockEstimator:
    """Offset and jitter of a client clock from message arrival times."""

    def __init__(self) -> None:
        self._samples: deque[tuple[float, float]] = deque(maxlen=CLOCK_MAX_SAMPLES)

    def add(self, arrival_ms: float, t_ms: float) -> None:
        """One message sent at client time ``t_ms`` arrived at server time ``arrival_ms``."""
        self._samples.append((arrival_ms, arrival_ms - t_ms))
        while self._samples and self._samples[0][0] < arrival_ms - CLOCK_WINDOW_S * 1000.0:
            self._samples.popleft()

    def estimate(self) -> tuple[float, float]:
        """(offset_ms, jitter_ms); NaN before the first message."""
        if not self._samples:
            return math.nan, math.nan
        d = sorted(s[1] for s in self._samples)  # (a few hundred values: cheaper than numpy for each state)
        pos = 0.95 * (len(d) - 1)  # the 95th percentile, linear between neighbours as numpy's default
        lo = int(pos)
        p95 = d[lo] + (d[min(lo + 1, len(d) - 1)] - d[lo]) * (pos - lo)
        return d[0], p95 - d[0]


class Merger:
    """Merges the IMU and frame streams of one walk into time order.

    Attributes:
        imu_late, frames_late: items dropped because they were not after their predecessors.
    """

    def __init__(self, hold_s: float = HOLD_S, stale_s: float = STALE_S) -> None:
        self.hold_s = hold_s
        self.stale_s = stale_s
        self._imu: deque[tuple[ImuSample, float]] = deque()
        self._frames: deque[PendingFrame] = deque()
        self._last_in = [-math.inf, -math.inf]  # last accepted t_s of IMU, frames
        self._last_arrival = [-math.inf, -math.inf]  # server time of the last item of each stream
        self._fed_key: tuple[float, int] = (-math.inf, 0)
        self._pressure: deque[PressureSample] = deque()
        self._last_pressure = -math.inf
        self.imu_late = 0
        self.frames_late = 0
        self.pressure_late = 0

    def add_pressure(self, sample: PressureSample) -> bool:
        """Queue one barometer reading; False (and counted) when it is late."""
        if sample.t_s < 0.0 or sample.t_s <= self._last_pressure or sample.t_s < self._fed_key[0]:
            self.pressure_late += 1
            return False
        self._last_pressure = sample.t_s
        self._pressure.append(sample)
        return True

    def _accept(self, stream: int, t_s: float, now_s: float) -> bool:
        if t_s < 0.0 or t_s <= self._last_in[stream] or (t_s, stream) <= self._fed_key:
            return False
        self._last_in[stream] = t_s
        if self._last_arrival[1 - stream] == -math.inf:  # a stream not seen yet is silent from the first item on
            self._last_arrival[1 - stream] = now_s
        self._last_arrival[stream] = now_s
        return True

    def add_imu(self, sample: ImuSample, now_s: float) -> bool:
        """Queue one IMU sample; False (and counted) when it is late."""
        if not self._accept(0, sample.t_s, now_s):
            self.imu_late += 1
            return False
        self._imu.append((sample, now_s))
        return True

    def add_frame(self, frame: PendingFrame, now_s: float) -> bool:
        """Queue one frame; False (and counted) when it is late."""
        if not self._accept(1, frame.t_s, now_s):
            self.frames_late += 1
            return False
        self._frames.append(frame)
        return True

    def _may_go(self, t_s: float, stream: int) -> bool:
        other = 1 - stream
        return (t_s <= self._last_in[other] or self._last_in[stream] - t_s >= self.hold_s
                or self._last_arrival[stream] - self._last_arrival[other] >= self.stale_s)

    def ready(self, flush: bool = False) -> list[ImuSample | PendingFrame | PressureSample]:
        """The items that can be fed now, in time order (``flush``: everything, the walk ends)."""
        out: list[ImuSample | PendingFrame | PressureSample] = []
        imu, frames, pressure = self._imu, self._frames, self._pressure
        while imu or frames:
            if flush and not (imu and frames):
                take_imu = bool(imu)
            elif imu and frames:
                take_imu = imu[0][0].t_s <= frames[0].t_s
            elif imu:
                if not self._may_go(imu[0][0].t_s, 0):
                    break
                take_imu = True
            else:
                if not self._may_go(frames[0].t_s, 1):
                    break
                take_imu = False
            if take_imu:
                item = imu.popleft()[0]
                self._fed_key = (item.t_s, 0)
            else:
                item = frames.popleft()
                self._fed_key = (item.t_s, 1)
            while pressure and pressure[0].t_s < item.t_s:
                out.append(pressure.popleft())
            out.append(item)
        if flush:
            out.extend(pressure)
            pressure.clear()
        return out

    @property
    def latest_t_s(self) -> float:
        """The newest walk time received on either stream (-inf before any)."""
        return max(self._last_in)

    @property
    def waiting(self) -> int:
        """Items queued, not yet ready."""
        return len(self._imu) + len(self._frames)
