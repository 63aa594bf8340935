"""bench --sessions (a heavier module: a 6 s simulated walk, ~15 s, 38 s on the loaded 2-core box):
N navigators in one process on one recorded walk give identical events and a
CPU per session-second (issue 23). The N-process half spawns fresh interpreters (seconds of
imports each) and is left to the command itself."""

from __future__ import annotations

from runtime.evaluation.bench_sessions import _one_process, _record


def test_two_sessions_in_one_process(tmp_path):
    path = str(tmp_path / "walk.pickle")
    _record(6.0, 3, path)
    cpu_per_s, identical, rss_mb = _one_process(2, path)
    assert identical and 0.0 < cpu_per_s < 1.0 and rss_mb > 0.0
