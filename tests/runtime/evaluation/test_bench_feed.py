"""The bench's walk feed: chunks with their frames in one buffer, a walk recorded to a scratch file and replayed."""

from __future__ import annotations

import functools
import itertools
import os
import pickle
from types import SimpleNamespace

import numpy as np
import pytest

from runtime.camera import CameraModel
from runtime.evaluation.bench_feed import (
    RecordedWalk,
    pack,
    remove_stale_scratch,
    scratch_bytes,
    send_in_chunks,
    unpack,
)
from runtime.values import FrameSample, ImuSample


class _Pipe:
    def __init__(self) -> None:
        self.sent: list = []

    def send(self, msg) -> None:
        self.sent.append(msg)


def _imu(t_s: float) -> ImuSample:
    return ImuSample(t_s, 0.0, 0.0, 9.81, 0.0, 0.0, 0.0)


def test_a_stream_is_sent_in_chunks_of_whole_seconds():
    pipe = _Pipe()
    send_in_chunks(pipe, iter([_imu(k / 100) for k in range(250)]), 1.0)  # 2.5 s: 3 chunks
    assert [len(msg[1]) for msg in pipe.sent] == [100, 100, 50]
    assert all(msg[0] == "items" for msg in pipe.sent)


def test_a_chunk_carries_its_frames_in_one_buffer_and_unpacks_to_the_same_items():
    rng = np.random.default_rng(5)
    frames = [FrameSample(k * 0.05, k, rng.integers(0, 256, (144, 192, 3), dtype=np.uint8)) for k in range(3)]
    items = [_imu(0.01), frames[0], frames[1], _imu(0.07), frames[2]]
    kind, packed, blob = pickle.loads(pickle.dumps(pack(items)))  # as it is stored
    assert kind == "items" and len(blob) == 3 * 144 * 192 * 3
    got = unpack((kind, packed, blob))
    assert [type(i) for i in got] == [type(i) for i in items]
    for a, b in zip(got, items, strict=True):
        if isinstance(b, FrameSample):
            assert (a.t_s, a.index) == (b.t_s, b.index) and np.array_equal(a.image, b.image)
            assert a.image.flags.writeable and a.image.shape == (144, 192, 3)
        else:
            assert repr(a) == repr(b)  # (its magnetometer fields are NaN: no == between them)
    assert unpack(("items", items)) is items  # an unpacked message (the soak's) passes as it is


def _tiny_simulation(duration_s: float, fail: bool = False):
    """A stand-in simulation: 50 IMU samples and 10 grey frames per second (importable, for the child process)."""
    if fail:
        raise ValueError("no such venue: nowhere")
    items = []
    for k in range(int(duration_s * 100)):
        items.append(_imu(k / 100))
        if k % 10 == 0:
            items.append(FrameSample(k / 100, k // 10, np.full((4, 6, 3), k % 256, np.uint8)))
    return SimpleNamespace(camera=CameraModel(), duration_s=duration_s, distance_m=1.5,
                           config=SimpleNamespace(frame_rate_hz=10.0), stream=lambda: iter(items))


def test_a_walk_is_recorded_in_a_child_process_then_replayed_and_the_scratch_folder_removed(tmp_path, monkeypatch):
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    progress: list[str] = []
    with RecordedWalk(functools.partial(_tiny_simulation, 125.0), progress.append) as walk:
        assert walk.duration_s == 125.0 and walk.distance_m == 1.5 and isinstance(walk.camera, CameraModel)
        assert os.path.exists(walk.path) and walk.record_wall_s > 0
        msgs = list(walk.messages())
    assert os.listdir(tmp_path) == []
    assert progress == ["recorded 1 min of walk", "recorded 2 min of walk"]
    assert msgs[-1][0] == "end" and msgs[-1][1] > 0  # the simulator's own CPU
    items = [item for msg in msgs[:-1] for item in unpack(msg)]
    assert len(items) == 12500 + 1250 and len(msgs) == 126
    frames = [i for i in items if isinstance(i, FrameSample)]
    assert [f.index for f in frames[:3]] == [0, 1, 2] and int(frames[3].image[0, 0, 0]) == 30
    assert all(a.t_s <= b.t_s for a, b in itertools.pairwise(items))


def test_a_simulator_error_is_reported_and_nothing_is_left_behind(tmp_path, monkeypatch):
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    with (pytest.raises(RuntimeError, match="simulator: ValueError: no such venue: nowhere"),
          RecordedWalk(functools.partial(_tiny_simulation, 2.0, True))):
        pass
    assert os.listdir(tmp_path) == []


def test_a_walk_too_big_for_the_scratch_disk_says_so_before_it_is_simulated(tmp_path, monkeypatch):
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    need = scratch_bytes(3600.0, 192, 144, 20.0) * 10 ** 9  # six exabytes: no disk is that big
    with (pytest.raises(RuntimeError, match=r"scratch file of ~.* GB in .* GB free: point TMPDIR at a disk with more room"),
          RecordedWalk(functools.partial(_tiny_simulation, 2.0, True), need_bytes=need)):  # fail: never simulated
        pass
    assert os.listdir(tmp_path) == []


def test_a_truncated_recording_is_an_error_not_a_short_walk(tmp_path, monkeypatch):
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    with RecordedWalk(functools.partial(_tiny_simulation, 3.0)) as walk:
        size = os.path.getsize(walk.path)
        with open(walk.path, "r+b") as f:
            f.truncate(size // 2)
        with pytest.raises((RuntimeError, pickle.UnpicklingError, EOFError)):
            list(walk.messages())


def test_the_estimated_size_counts_colour_frames_and_imu():
    assert scratch_bytes(3600.0, 192, 144, 20.0) == pytest.approx(3600 * (20 * 192 * 144 * 3 + 20000))
    assert 5.9e9 < scratch_bytes(3600.0, 192, 144, 20.0) < 6.2e9


def test_the_scratch_folders_of_dead_benches_are_removed_and_live_ones_kept(tmp_path):
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True, check=True)
    dead = tmp_path / f"arianna-bench-{int(done.stdout)}-abc"  # that process has ended
    live = tmp_path / f"arianna-bench-{os.getpid()}-def"
    other = tmp_path / "arianna-bench-notapid"
    for folder in (dead, live, other):
        folder.mkdir()
        (folder / "walk.pickle").write_bytes(b"x")
    assert remove_stale_scratch(str(tmp_path)) == [str(dead)]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live.name, other.name])
