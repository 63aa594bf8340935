"""Navigator wiring with a stand-in tracker: vision visibility, marker fixes, pdr mode, reports."""

from __future__ import annotations

import json
import math
import wave
from types import SimpleNamespace

import numpy as np
import pytest
from nav_helpers import noisy_poses, route_walk

from runtime.errors import UsageError
from runtime.guidance import speech
from runtime.guidance.engine import GuidanceEngine
from runtime.mapmatch import MapMatcher
from runtime.nav import navigator
from runtime.nav.accuracy import nav_accuracy, truth_xy
from runtime.nav.navigator import Navigator
from runtime.nav.report import AudioOut, event_dict, event_line
from runtime.nav.session import start_from_place, start_from_truth
from runtime.values import FrameSample, ImuSample, MarkerFix


class StandInTracker:
    """Returns a prepared pose per frame; its vision says the tape is visible except in a window."""

    def __init__(self, poses, lost=(math.inf, math.inf), fix_at=None):
        self.poses = {round(p.t_s, 3): p for p in poses}
        self.lost = lost
        self.fix_at = fix_at
        self.last_vision = None

    def process(self, item):
        if isinstance(item, ImuSample):
            return None
        visible = not self.lost[0] <= item.t_s < self.lost[1]
        fixes = []
        if self.fix_at is not None and abs(item.t_s - self.fix_at) < 1e-6:
            fixes = [MarkerFix(item.t_s, "m_hall", 0.0, 9.3, math.pi / 2, (0.01,) * 9, 0.6)]
        self.last_vision = SimpleNamespace(t_s=item.t_s, tape=SimpleNamespace(visible=visible), fixes=fixes)
        return self.poses.get(round(item.t_s, 3))


def _items(truth):
    img = np.zeros((2, 2, 3), np.uint8)
    for k, s in enumerate(truth):
        yield ImuSample(s.t_s, 0, 0, 9.81, 0, 0, 0)
        yield FrameSample(s.t_s, k, img)


@pytest.fixture(scope="module")
def walk(museum):
    truth = route_walk(museum, ["entrance", "cafe"])
    return truth, noisy_poses(truth, seed=21)


def _nav(museum, poses, uses_camera=True, keep_track=navigator.TRACK_KEEP_RECORDS, **kw):
    return Navigator(StandInTracker(poses, **kw), MapMatcher(museum), GuidanceEngine(museum, "cafe"), uses_camera,
                     keep_track=keep_track)


def test_navigator_feeds_vision_visibility_and_fixes(museum, walk):
    truth, poses = walk
    nav = _nav(museum, poses, lost=(3.0, 6.0), fix_at=truth[60].t_s)
    events = list(nav.run(_items(truth)))
    kinds = [e.kind for e in events]
    assert kinds[0] == "start" and kinds[-1] == "arrival"
    assert "off_tape" in kinds and "back_on_tape" in kinds
    assert [e.text for e in events if e.kind == "marker"] == ["Entrance hall junction."]
    assert nav.frames == len(truth) and len(nav.track) == len(truth)
    assert not nav.track[35].tape_visible and nav.track[70].tape_visible


def test_the_track_is_a_bounded_history(museum, walk, monkeypatch):
    """Past keep_track + a trim batch the oldest records go; the newest stay, and the count adds up."""
    truth, poses = walk
    monkeypatch.setattr(navigator, "TRACK_TRIM_RECORDS", 20)
    nav = _nav(museum, poses, keep_track=50)
    lengths = []
    for item in _items(truth):
        nav.feed(item)
        lengths.append(len(nav.track))
    assert len(truth) > 200 and max(lengths) == 69 and min(lengths[100:]) == 50
    assert len(nav.track) + nav.track_dropped == len(truth)
    assert [r.pose.t_s for r in nav.track] == [p.t_s for p in poses[-len(nav.track):]]
    whole = _nav(museum, poses, keep_track=None)
    list(whole.run(_items(truth)))
    assert len(whole.track) == len(truth) and whole.track_dropped == 0
    with pytest.raises(UsageError, match="keep_track"):
        _nav(museum, poses, keep_track=0)


def test_pdr_mode_ignores_the_camera(museum, walk):
    truth, poses = walk
    nav = _nav(museum, poses, uses_camera=False, lost=(3.0, 6.0), fix_at=truth[60].t_s)
    kinds = [e.kind for e in nav.run(_items(truth))]
    assert "off_tape" not in kinds and "marker" not in kinds and kinds[-1] == "arrival"


def test_accuracy_of_a_perfect_track_is_zero(museum, walk):
    truth, _ = walk
    exact = noisy_poses(truth, seed=0, white_m=0.0, drift_m=0.0, heading_rad=0.0)
    nav = _nav(museum, exact)
    list(nav.run(_items(truth)))
    arrival = nav.engine.events[-1]
    acc = nav_accuracy(museum, truth, nav.track, nav.engine.turn_passes, arrival, nav.engine.goal)
    assert acc.along_rms_m < 1e-6 and acc.cross_rms_m < 1e-6 and acc.end_m < 1e-6
    # within 2 m with 80 % probability at the stated sigma (0.2 m): a little under 2 m
    assert 1.7 <= acc.arrival_to_goal_m <= 2.0
    assert acc.all_turns_in_time and acc.turns == 2
    assert acc.distance_m == pytest.approx(36.0, abs=0.2)
    d = acc.to_dict()
    assert json.dumps(d) and d["all_turns_in_time"] is True


def test_truth_interpolation(walk):
    truth, _ = walk
    mid = truth_xy(truth, (truth[10].t_s + truth[11].t_s) / 2)
    assert mid[1] == pytest.approx((truth[10].y_m + truth[11].y_m) / 2)


def test_start_poses(museum, walk):
    s = start_from_place(museum, "entrance", "cafe")
    assert (s.x_m, s.y_m) == (0.0, 0.0) and s.heading_rad == pytest.approx(math.pi / 2)
    s = start_from_place(museum, "cafe", "exit")
    assert s.heading_rad == pytest.approx(math.pi)  # at the cafe, facing back west
    assert start_from_truth(walk[0]).heading_rad == pytest.approx(math.pi / 2, abs=0.01)


def test_event_lines_and_json(museum, walk):
    truth, poses = walk
    nav = _nav(museum, poses)
    ev = next(iter(nav.run(_items(truth))))
    d = event_dict(ev)
    assert set(d) >= {"t_s", "kind", "text", "haptic", "residual_m", "edge", "offset_m", "pose"}
    assert json.loads(json.dumps(d)) == d
    assert "Route to Cafe" in event_line(ev)


@pytest.mark.skipif(not speech.available(), reason="espeak-ng not installed")
def test_audio_out_writes_one_wav_per_spoken_event(tmp_path, museum, walk):
    truth, poses = walk
    nav = _nav(museum, poses)
    audio = AudioOut(tmp_path / "audio")
    events = list(nav.run(_items(truth)))
    paths = [audio.say(e) for e in events[:6]]
    spoken = [e for e in events[:6] if e.text]
    assert len(audio.written) == len(spoken) and all(p is None for p, e in zip(paths, events[:6]) if not e.text)
    with wave.open(str(audio.written[0]), "rb") as w:
        assert w.getnframes() > 0


def test_audio_out_without_espeak_says_speech_is_off(tmp_path, monkeypatch):
    monkeypatch.setattr(speech, "ESPEAK", "espeak-ng-missing-here")
    audio = AudioOut(tmp_path / "audio", play=True)
    assert not audio.enabled and "speech is off" in audio.note


class TurningTracker(StandInTracker):
    """A stand-in whose phone is held between two screen orientations from t = 2 s on."""

    @property
    def orientation_estimate(self):
        from runtime.pdr.orientation import OrientationEstimate

        t = self.last_vision.t_s if self.last_vision is not None else 0.0
        if t < 2.0:
            return OrientationEstimate(t, "portrait", 0)
        return OrientationEstimate(t, "unknown", 0, "turning", 2.0)


def test_the_navigator_asks_to_hold_the_phone_upright_when_its_orientation_stays_unknown(museum, walk):
    truth, poses = walk
    nav = Navigator(TurningTracker(poses), MapMatcher(museum), GuidanceEngine(museum, "cafe"))
    events = [e for item in _items(truth) for e in nav.feed(item)]
    hints = [e for e in events if e.kind == "hold_upright"]
    assert hints, "no hint while the orientation was unknown for the whole walk"
    assert hints[0].t_s >= 2.0 + 5.0 - 0.2  # after HOLD_HINT_AFTER_S of unknown orientation, not at once
    assert "upright" in hints[0].text
    assert all(b.t_s - a.t_s >= 19.9 for a, b in zip(hints, hints[1:]))  # repeated, not every pose


def test_where_right_after_a_destination_change_says_the_route_is_being_planned(museum, walk):
    truth, poses = walk
    nav = _nav(museum, poses)
    items = list(_items(truth))
    list(nav.run(items[:60]))
    assert nav.where_text().endswith("to Cafe.")
    assert nav.change_destination("toilets") == "toilets"
    # the position is known: not "not known yet"; what the camera sees first, as in every answer
    seen = "The camera sees the tape." if nav.tape_visible_now() else "The camera does not see the tape now."
    assert nav.tape_visible_now() is not None
    assert nav.where_text() == f"{seen} Planning the route to Toilets."
    # Repeat pressed now: not silence (the new route has said nothing yet), not the old route's words
    again = nav.repeat_last(3.0)
    assert again.kind == "repeat" and again.text == "Planning the route to Toilets."
    events = list(nav.run(items[60:64]))
    start = [e for e in events if e.kind == "start"][0]
    assert start.text.startswith("Route to Toilets")
    said = [e.text for e in nav.engine.events if e.text]
    assert nav.repeat_last(4.0).text == said[-1] and said[0] == start.text  # then the new route's own last words
    assert nav.where_text().endswith("to Toilets.") and "Planning" not in nav.where_text()


def test_where_tells_what_the_latest_camera_frame_showed_and_nothing_once_frames_stop(museum, walk):
    truth, poses = walk
    nav = _nav(museum, poses, lost=(3.0, 6.0))
    items = list(_items(truth))
    k_lost = next(i for i, it in enumerate(items) if isinstance(it, FrameSample) and 4.0 <= it.t_s)
    list(nav.run(items[:k_lost + 1]))
    assert nav.where_text().startswith("The camera does not see the tape now. ")
    k_seen = next(i for i, it in enumerate(items) if isinstance(it, FrameSample) and 7.0 <= it.t_s)
    list(nav.run(items[k_lost + 1:k_seen + 1]))
    assert nav.where_text().startswith("The camera sees the tape. ")
    # the phone stops sending pictures: more than TAPE_FRESH_S of IMU alone, and the camera is not vouched for
    t0 = items[k_seen].t_s
    list(nav.run(ImuSample(t0 + 0.01 * k, 0, 0, 9.81, 0, 0, 0) for k in range(1, 150)))
    assert "camera" not in nav.where_text() and nav.where_text().endswith("to Cafe.")
    pdr = _nav(museum, poses, uses_camera=False)
    list(pdr.run(items[:k_seen + 1]))
    assert "camera" not in pdr.where_text()
