"""What a benchmark runs on and how it is isolated: machine line, one thread, fresh processes.

* :func:`machine_info`: CPU model (``/proc/cpuinfo``), cores, Python, OpenCV and numpy versions.
* :func:`single_thread_env`: the environment variables that pin OpenBLAS / MKL / OpenMP / numexpr
  to one thread. They only act when set *before* numpy is imported, so every measurement runs in
  a fresh ``spawn`` process (:func:`run_isolated`) that inherits them; inside it
  :func:`limit_threads_here` also calls ``cv2.setNumThreads(1)`` and, when ``threadpoolctl`` is
  installed, limits every BLAS pool it finds.
* :func:`peak_rss_mb` (``getrusage`` ``ru_maxrss``, KiB on Linux) and :func:`rss_mb`
  (``/proc/self/statm``, now): a fresh process per walk makes the peak belong to that walk.

CPU time is ``time.process_time()`` (every thread of the process, which is one thread here), so the
figures do not depend on how many other programs share the machine, only on its speed.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import platform
import queue
import resource
import sys
from collections.abc import Callable
from typing import Any

__all__ = [
    "THREAD_ENV",
    "limit_threads_here",
    "machine_info",
    "machine_line",
    "peak_rss_mb",
    "rss_mb",
    "run_isolated",
    "run_isolated_all",
    "single_thread_env",
]

#: environment variables that pin the numeric libraries' thread pools
THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
              "VECLIB_MAXIMUM_THREADS", "OPENCV_FOR_THREADS_NUM")


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                if line.lower().startswith(("model name", "hardware", "processor\t: arm")):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown CPU"


def machine_info() -> dict[str, Any]:
    """CPU model, logical cores, OS, Python, OpenCV, numpy (and threadpoolctl when present)."""
    import cv2
    import numpy as np

    try:
        import threadpoolctl  # noqa: F401

        pools = "threadpoolctl"
    except ImportError:
        pools = "env vars"
    return {
        "cpu": _cpu_model(), "cores": os.cpu_count() or 1, "os": f"{platform.system()} {platform.release()}",
        "python": platform.python_version(), "opencv": cv2.__version__, "numpy": np.__version__,
        "thread_limit": pools,
    }


def machine_line(info: dict[str, Any]) -> str:
    """One line for the report header."""
    return (f"machine: {info['cpu']}, {info['cores']} cores, {info['os']}; Python {info['python']}, "
            f"OpenCV {info['opencv']}, numpy {info['numpy']}; one thread ({info['thread_limit']})")


def single_thread_env() -> dict[str, str]:
    """The thread-pinning variables, all set to 1."""
    return {k: "1" for k in THREAD_ENV}


def limit_threads_here() -> None:
    """Pin OpenCV (and BLAS pools, if threadpoolctl is installed) to one thread in this process."""
    import cv2

    cv2.setNumThreads(1)
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return
    threadpool_limits(limits=1)


def peak_rss_mb() -> float:
    """Peak resident set size of this process so far [MB] (``ru_maxrss``: KiB on Linux, bytes on macOS)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024.0 * 1024.0) if sys.platform == "darwin" else peak / 1024.0


def rss_mb() -> float:
    """Resident set size now [MB] (``/proc/self/statm``; the peak where that is missing)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / (1024.0 * 1024.0)
    except (OSError, ValueError, IndexError):
        return peak_rss_mb()


def rss_slope_mb_per_h(samples, warmup_s: float, min_points: int = 2) -> float:
    """Least-squares slope [MB/h] of ``(t_s, rss_mb)`` samples taken at or after ``warmup_s``;
    NaN with fewer than ``min_points`` of them or no spread in time."""
    pts = [(t, m) for t, m in samples if t >= warmup_s]
    n = len(pts)
    if n < max(min_points, 2):
        return float("nan")
    mt = sum(t for t, _ in pts) / n
    mm = sum(m for _, m in pts) / n
    var = sum((t - mt) ** 2 for t, _ in pts)
    return 3600.0 * sum((t - mt) * (m - mm) for t, m in pts) / var if var > 0 else float("nan")


def _child(index: int, fn: Callable[..., Any], args: tuple, results) -> None:
    limit_threads_here()
    try:
        value = fn(*args, progress=lambda message: results.put((index, "progress", message)))
        results.put((index, "ok", value))
    except BaseException as exc:  # the parent reports it; a child must never hang the bench
        results.put((index, "error", f"{type(exc).__name__}: {exc}"))


def _restore(saved: dict[str, str | None]) -> None:
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def run_isolated_all(jobs: list[tuple[Callable[..., Any], tuple]],
                     on_progress: Callable[[int, str], None] | None = None, max_parallel: int = 1,
                     on_result: Callable[[int, Any], None] | None = None) -> list[Any]:
    """Run every ``fn(*args, progress=callback)``, each in a fresh one-thread ``spawn`` process.

    At most ``max_parallel`` run at once, started in job order. ``fn`` must be importable (module
    level); it may call ``progress(message)``, which reaches ``on_progress(job_index, message)``
    while it runs; ``on_result(job_index, value)`` is called as each job finishes. Returns the
    results in job order. Parallel jobs share the machine, which is fine for CPU time and
    per-process peak memory (not for wall time).

    A job that raises gives None (its message goes to ``on_progress`` as ``FAILED: ...``); the
    others go on. Ctrl-C (SIGINT reaches the whole process group) stops the jobs: those that catch
    it and return what they have (the walks do) still deliver; the others, and jobs not started,
    give None.

    Raises:
        RuntimeError: a child died without a result (killed, out of memory), not after Ctrl-C.
    """
    ctx = mp.get_context("spawn")
    results = ctx.Queue()
    procs: dict[int, Any] = {}
    out: dict[int, Any] = {}
    failed: set[int] = set()

    def start(i: int) -> None:
        fn, args = jobs[i]
        saved = {k: os.environ.get(k) for k in THREAD_ENV}
        os.environ.update(single_thread_env())
        try:  # not daemonic: a job may start a simulator process of its own
            procs[i] = ctx.Process(target=_child, args=(i, fn, args, results))
            procs[i].start()
        finally:
            _restore(saved)
        if on_progress is not None:
            on_progress(i, "started")

    def done() -> bool:
        return all(i in out or i in failed for i in procs)

    pending = list(range(len(jobs)))
    stopping = False
    try:
        while pending or not done():
            try:
                while not stopping and pending and len(procs) - len(out) - len(failed) < max(max_parallel, 1):
                    start(pending.pop(0))
                index, kind, payload = results.get(timeout=5.0)
            except KeyboardInterrupt:
                stopping, pending = True, []
                continue
            except queue.Empty:  # check the children are still alive
                dead = [i for i, p in procs.items() if i not in out and i not in failed and not p.is_alive()]
                if dead and not stopping:
                    raise RuntimeError(f"benchmark process {dead[0]} died (exit code {procs[dead[0]].exitcode})") from None
                failed.update(dead)
                continue
            if kind == "progress":
                if on_progress is not None:
                    on_progress(index, payload)
            elif kind == "error":  # the other jobs go on; this one gives None
                failed.add(index)
                if on_progress is not None and not stopping:
                    on_progress(index, f"FAILED: {payload}")
            else:
                out[index] = payload
                if on_result is not None:
                    on_result(index, payload)
    finally:
        for p in procs.values():
            p.join(timeout=10.0)
            if p.is_alive():
                p.kill()
    return [out.get(i) for i in range(len(jobs))]


def run_isolated(fn: Callable[..., Any], args: tuple = (), on_progress: Callable[[str], None] | None = None) -> Any:
    """One job of :func:`run_isolated_all`."""
    relay = None if on_progress is None else (lambda _i, message: on_progress(message))
    return run_isolated_all([(fn, args)], relay)[0]
