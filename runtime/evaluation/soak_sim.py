"""The soak's simulator in a process of its own, so the soak's memory figures are the runtime's.

The simulator keeps the whole walk's arrays (an hour at 100 Hz) and builds its floor canvas tile by
tile as the walker reaches new floor, so its memory grows during a walk; the runtime must not. Run
in the navigating process, the simulator's growth cannot be told from a leak of the runtime's.
:class:`SimFeed` starts the simulator in a ``spawn`` child process (a fresh interpreter: nothing of
the parent's heap is shared) that streams the items through a pipe in chunks of ``CHUNK_S`` of walk;
the pipe blocks when full, so the child runs at most about one chunk ahead and the parent's share
of the stream stays bounded. The parent receives first the walk's figures and its ground truth
(arrays on the 100 Hz grid, allocated once, before the first item), then the items, and at the end
the child's own CPU time and peak resident memory, which the soak reports apart.

Protocol (child -> parent), one message per ``send``::

    ("meta", camera, duration_s, distance_m, truth)   truth: dict of arrays t_s, x_m, y_m, yaw_rad
    ("items", [ImuSample | FrameSample, ...])         CHUNK_S of walk, time order
    ("end", cpu_s, peak_rss_mb)                       the simulator's CPU [s] and peak RSS [MiB]
    ("error", text)                                   the simulator raised (the parent raises it)
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

__all__ = ["CHUNK_S", "SimFeed", "SimTruth", "produce"]

CHUNK_S = 1.0  # [s of walk] items sent through the pipe at once (20 frames of 192 x 144: ~1.7 MB)
JOIN_TIMEOUT_S = 10.0  # [s] waited for the child to end before it is killed


@dataclass(frozen=True)
class SimTruth:
    """The walk's ground truth on the simulator's grid: times [s], floor point [m], yaw [rad]."""

    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    yaw_rad: np.ndarray

    def at(self, t_s: float) -> tuple[float, float]:
        """Floor point at ``t_s`` (linear interpolation, clamped at the ends)."""
        return float(np.interp(t_s, self.t_s, self.x_m)), float(np.interp(t_s, self.t_s, self.y_m))

    def index(self, t_s: float) -> int:
        """Number of grid samples at or before ``t_s``."""
        return int(np.searchsorted(self.t_s, t_s, side="right"))


def _simulation(duration_s: float, seed: int, waypoints: tuple[str, ...]):
    from runtime.sim import SimConfig, simulate
    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    venue = load_venue(find_venue("demo-museum"))
    cfg = SimConfig(stop_at_pois=True, duration_s=duration_s)
    return simulate(venue, list(waypoints), cfg, seed, graph=VenueGraph(venue))


def produce(duration_s: float, seed: int, waypoints: tuple[str, ...], conn) -> None:
    """Child process: simulate the soak walk and stream it (see the module docstring).

    Ctrl-C reaches the whole process group; the child ignores it, so the soak (which stops at the
    next frame and reports) decides, and the child ends when the soak closes the pipe.
    """
    import signal

    from runtime.evaluation.bench_feed import send_in_chunks, serve_simulation
    from runtime.evaluation.bench_machine import limit_threads_here, peak_rss_mb

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    limit_threads_here()  # the child must not take the cores the navigating process is measured on

    def body() -> None:
        sim = _simulation(duration_s, seed, waypoints)
        tr = sim.track
        truth = {"t_s": np.asarray(tr.t_s, float), "x_m": np.asarray(tr.x_m, float),
                 "y_m": np.asarray(tr.y_m, float), "yaw_rad": np.asarray(tr.yaw_rad, float)}
        conn.send(("meta", sim.camera, float(sim.duration_s), float(sim.distance_m), truth))
        send_in_chunks(conn, sim.stream(), CHUNK_S)
        conn.send(("end", time.process_time(), peak_rss_mb()))

    serve_simulation(conn, body)  # a soak stopped early closes its end: the child just ends


class SimFeed:
    """The soak walk simulated in a child process; use as a context manager, then :meth:`stream`.

    Attributes (after ``__enter__``): camera, duration_s, distance_m, truth (:class:`SimTruth`);
    after the stream ended: sim_cpu_s, sim_peak_rss_mb (NaN when it was stopped early).
    """

    def __init__(self, duration_s: float, seed: int, waypoints: tuple[str, ...]) -> None:
        self._args = (float(duration_s), int(seed), tuple(waypoints))
        self.sim_cpu_s = math.nan
        self.sim_peak_rss_mb = math.nan
        self._recv = self._proc = None

    def __enter__(self) -> SimFeed:
        import multiprocessing as mp

        ctx = mp.get_context("spawn")
        self._recv, send = ctx.Pipe(duplex=False)
        self._proc = ctx.Process(target=produce, args=(*self._args, send), daemon=True)
        self._proc.start()
        send.close()
        try:
            _, self.camera, self.duration_s, self.distance_m, truth = self._receive()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        self.truth = SimTruth(**truth)
        return self

    def _receive(self):
        try:
            msg = self._recv.recv()
        except EOFError:
            raise RuntimeError("simulator process ended without a word (killed?)") from None
        if msg[0] == "error":
            raise RuntimeError(f"simulator: {msg[1]}")
        return msg

    def stream(self) -> Iterator:
        """The walk's items in time order, as the child sends them."""
        while (msg := self._receive())[0] == "items":
            yield from msg[1]
        self.sim_cpu_s, self.sim_peak_rss_mb = float(msg[1]), float(msg[2])

    def __exit__(self, *exc) -> None:
        self._recv.close()  # a child still sending gets BrokenPipeError and ends
        self._proc.join(timeout=JOIN_TIMEOUT_S)
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join()
