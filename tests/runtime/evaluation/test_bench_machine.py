"""The bench's isolation: one-thread fresh processes, results and progress back, errors surfaced."""

from __future__ import annotations

import os

from runtime.evaluation.bench_machine import (
    THREAD_ENV,
    machine_info,
    machine_line,
    peak_rss_mb,
    rss_mb,
    run_isolated,
    run_isolated_all,
)


def _report_threads(tag: str, progress=None) -> dict:
    """Runs in the child: what it was started with."""
    import cv2

    progress(f"hello from {tag}")
    return {"tag": tag, "env": {k: os.environ.get(k) for k in THREAD_ENV}, "cv2_threads": cv2.getNumThreads(),
            "pid": os.getpid()}


def _fail(progress=None) -> None:
    raise ValueError("boom in the child")


def test_children_run_on_one_thread_report_progress_and_return_in_job_order():
    seen, finished = [], []
    outs = run_isolated_all([(_report_threads, ("x",)), (_report_threads, ("y",))],
                            lambda i, m: seen.append((i, m)), max_parallel=2,
                            on_result=lambda i, v: finished.append((i, v["tag"])))
    assert [o["tag"] for o in outs] == ["x", "y"]
    assert sorted(finished) == [(0, "x"), (1, "y")]
    assert len({o["pid"] for o in outs} | {os.getpid()}) == 3
    for out in outs:
        assert all(v == "1" for v in out["env"].values())
        assert out["cv2_threads"] == 1
    assert sorted(seen) == [(0, "hello from x"), (0, "started"), (1, "hello from y"), (1, "started")]


def test_a_failing_child_gives_none_and_says_why():
    messages = []
    assert run_isolated(_fail, (), messages.append) is None
    assert messages == ["started", "FAILED: ValueError: boom in the child"]


def test_machine_info_names_cpu_cores_and_versions():
    info = machine_info()
    assert info["cores"] >= 1 and info["cpu"]
    line = machine_line(info)
    for key in ("python", "opencv", "numpy"):
        assert info[key] in line


def test_memory_readings_are_positive_and_peak_is_at_least_now():
    assert rss_mb() > 0
    assert peak_rss_mb() >= rss_mb() * 0.9  # statm and getrusage round differently
