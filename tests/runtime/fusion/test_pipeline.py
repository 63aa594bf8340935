"""The tracking pipeline: stream in, poses out; association, start from a marker, modes, the simulator."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pytest
from fusion_synth import synth_path_walk

from runtime.camera import DEFAULT_CAMERA
from runtime.fusion import TrackerConfig
from runtime.fusion.accuracy import score_track
from runtime.fusion.association import NearestTape, identify_junction
from runtime.fusion.pipeline import TrackingPipeline, start_pose, track, view_ahead_m
from runtime.values import FrameSample, ImuSample, JunctionObservation, MarkerFix, Pose, TapeObservation
from runtime.venue.graph import TapePosition, VenueGraph
from runtime.venue.model import Edge, Landmark, Node, Venue

NOISY = dict(bias=(0.001, -0.001, 0.002), bias_drift_radps=3e-5, acc_noise=0.05, gyro_noise=0.003,
             heading_noise_rad=0.03, offset_noise_m=0.02, flow_noise_m=0.005, cross_m=0.05)
L_VENUE = Venue(id="l", name="L", nodes=(Node("a", 0.0, 0.0, "end"), Node("b", 20.0, 0.0, "corner"), Node("c", 20.0, 15.0, "end")),
                edges=(Edge("ab", "a", "b"), Edge("bc", "b", "c")))


@dataclass(frozen=True)
class FakeVision:
    """What runtime.vision.pipeline.VisionResult carries, for a stand-in vision stage."""

    t_s: float
    tape: TapeObservation
    junction: JunctionObservation | None
    flow: object | None
    fixes: tuple = ()
    detections: tuple = ()
    unknown: tuple = ()


class StubVision:
    """Replays the synthetic walk's observations for the frame at the same time."""

    def __init__(self, walk, fixes=()):
        self.by_t = {round(o.t_s, 3): o for o, _ in walk.tapes}
        self.flow = {round(f.t_s, 3): f for f in walk.flows}
        self.fixes = {round(f.t_s, 3): f for f in fixes}

    def process(self, frame, markers_near=None, still=None):
        k = round(frame.t_s, 3)
        fix = self.fixes.get(k)
        return FakeVision(frame.t_s, self.by_t[k], None, self.flow.get(k), (fix,) if fix else ())


def stream_of(walk):
    image = np.zeros((2, 2, 3), np.uint8)
    items = [(s.t_s, 0, s) for s in walk.imu] + [(o.t_s, 1, FrameSample(o.t_s, i, image)) for i, (o, _) in enumerate(walk.tapes)]
    return [it for _, _, it in sorted(items, key=lambda x: (x[0], x[1]))]


@pytest.fixture(scope="module")
def l_walk():
    return synth_path_walk(3, [(0.0, 0.0), (20.0, 0.0), (20.0, 15.0)], **NOISY)


def test_fused_pipeline_on_a_venue_graph():
    l_walk = synth_path_walk(4, [(0.0, 0.0), (20.0, 0.0), (20.0, 15.0)], still_s=0.5, **NOISY)  # no bias estimate
    graph = VenueGraph(L_VENUE)
    res = track(stream_of(l_walk), L_VENUE, graph, DEFAULT_CAMERA, "fused", start=l_walk.start,
                vision=StubVision(l_walk))
    scores = score_track(res.poses, l_walk.truth, res.step_times)
    assert scores.end_error_pct < 0.5 and scores.checkpoint_mean_m < 0.15
    # the frames of the first START_SETTLE_S wait for the screen orientation (portrait here)
    assert res.stats.frames + res.stats.frames_unoriented == len(l_walk.tapes) and res.stats.frames_unoriented <= 5
    assert res.stats.tape_unmatched < 0.02 * res.stats.frames and res.stats.orientation_changes == 0
    assert res.stats.used["heading"] > 0 and res.stats.used["flow"] > 0
    pdr = track(stream_of(l_walk), L_VENUE, graph, DEFAULT_CAMERA, "pdr", start=l_walk.start, vision=StubVision(l_walk))
    assert pdr.stats.frames == 0 and pdr.stats.used == {}
    assert score_track(pdr.poses, l_walk.truth, pdr.step_times).checkpoint_mean_m > scores.checkpoint_mean_m


def test_pipeline_waits_for_a_marker_when_the_start_is_unknown(l_walk):
    cov = (0.05**2, 0, 0, 0, 0.05**2, 0, 0, 0, math.radians(2) ** 2)
    t_fix = l_walk.tapes[40][0].t_s  # at 2 s, still standing
    s0 = l_walk.truth[0]
    fix = MarkerFix(t_fix, "m", s0.x_m, s0.y_m, s0.heading_rad, cov, 0.5)
    pipe = TrackingPipeline(L_VENUE, VenueGraph(L_VENUE), DEFAULT_CAMERA, "fused", vision=StubVision(l_walk, [fix]))
    first_pose_t = None
    for item in stream_of(l_walk):
        pose = pipe.process(item)
        if pose is not None and first_pose_t is None:
            first_pose_t = pose.t_s
    assert first_pose_t == pytest.approx(t_fix)
    end = pipe.pose()
    assert math.hypot(end.x_m - l_walk.truth[-1].x_m, end.y_m - l_walk.truth[-1].y_m) < 0.3


def test_nearest_tape_uses_heading_agreement_and_color_order():
    graph = VenueGraph(L_VENUE)
    assoc = NearestTape(graph)
    pose = Pose(0.0, 19.8, 0.2, 0.7, 0.0, 0.5, (0.0,) * 25)  # near the corner, walking +x
    along_ab = FakeVision(0.0, TapeObservation(0.0, True, 0.0, 0.0, 0.05, 1.0), None, None)
    along_bc = FakeVision(0.0, TapeObservation(0.0, True, math.pi / 2, 0.0, 0.05, 1.0), None, None)
    assert assoc(pose, along_ab).edge_id == "ab"
    assert assoc(pose, along_bc).edge_id == "bc"
    nothing = FakeVision(0.0, TapeObservation(0.0, False), None, None)
    assert assoc(pose, nothing) is None
    diagonal = FakeVision(0.0, TapeObservation(0.0, True, math.radians(-135), 0.0, 0.05, 1.0), None, None)
    assert assoc(pose, diagonal) is None


def test_junction_identification_needs_a_unique_nearby_node():
    graph = VenueGraph(L_VENUE)
    pose = Pose(0.0, 19.0, 0.0, 0.7, 0.0, 0.5, (0.0,) * 25)
    # branches point away from the crossing: back towards the walker and to the left
    seen = JunctionObservation(0.0, (math.pi, math.pi / 2), 0.9, 0.05, 0.8)
    assert identify_junction(graph, pose, seen) == (20.0, 0.0)
    far = JunctionObservation(0.0, (math.pi, math.pi / 2), 5.0, 0.0, 0.8)
    assert identify_junction(graph, pose, far) is None
    wrong_shape = JunctionObservation(0.0, (math.pi, -math.pi / 2), 0.9, 0.05, 0.8)  # a right turn: not this corner
    assert identify_junction(graph, pose, wrong_shape) is None


def test_start_pose_forms_and_view_ahead():
    assert start_pose((1.0, 2.0, 0.5)) == (0.0, 1.0, 2.0, 0.5)
    assert start_pose(TapePosition("ab", 3.0, 3.0, 0.0, 0.25)) == (0.0, 3.0, 0.0, 0.25)
    assert start_pose(Pose(4.0, 1.0, 1.0, 0.0, 1.5, 0.5, (0.0,) * 25))[0] == 4.0
    with pytest.raises(TypeError):
        start_pose("somewhere")
    assert view_ahead_m(DEFAULT_CAMERA) == pytest.approx(DEFAULT_CAMERA.height_m * math.tan(math.radians(20.0)), rel=1e-6)
    assert view_ahead_m(DEFAULT_CAMERA.with_pose(pitch_deg=0.0)) == pytest.approx(0.0, abs=1e-9)


def test_unknown_mode_is_refused():
    with pytest.raises(ValueError):
        TrackingPipeline(L_VENUE, VenueGraph(L_VENUE), DEFAULT_CAMERA, "magic")


def test_simulated_s_path_fused_beats_pdr():
    """The real chain: simulator frames -> vision -> tracker, on the paper's short S path."""
    sim_mod = pytest.importorskip("runtime.sim")
    from runtime.sim.scenarios import SCENARIOS
    from runtime.venue.loader import find_venue, load_venue

    sc = SCENARIOS["s-path"]
    venue = load_venue(find_venue(sc.venue_id))
    sim = sim_mod.simulate(venue, list(sc.waypoints), sc.settings(), 3)
    graph = VenueGraph(venue)
    first = sim.truth[0]
    start = (first.x_m, first.y_m, first.heading_rad)
    fused = track(sim.stream(), venue, graph, sim.meta.camera, "fused", start=start)
    pdr = track(sim.imu_samples(), venue, graph, sim.meta.camera, "pdr", start=start)
    truth = list(sim.truth)
    f, p = score_track(fused.poses, truth, fused.step_times), score_track(pdr.poses, truth, pdr.step_times)
    assert fused.stats.used.get("heading", 0) > 10  # the bends give low-confidence tape: few are used
    assert f.end_error_m < 0.5 and f.end_error_m < p.end_error_m
    assert all(np.all(np.isfinite(q.cov)) for q in fused.poses)
    assert isinstance(TrackerConfig().beta0_m, float) and isinstance(sim.imu_samples().__next__(), ImuSample)


def test_a_corner_turned_during_an_imu_outage_is_recovered(l_walk):
    """2 s of NaN IMU samples while the walker turns the corner: the gyro never sees the turn."""
    t_corner = next(s.t_s for s in l_walk.truth if s.x_m >= 19.5)
    nan = math.nan

    def broken():
        for item in stream_of(l_walk):
            if isinstance(item, ImuSample) and t_corner - 1.0 <= item.t_s < t_corner + 1.0:
                item = ImuSample(item.t_s, nan, nan, nan, nan, nan, nan)
            yield item

    graph = VenueGraph(L_VENUE)
    res = track(broken(), L_VENUE, graph, DEFAULT_CAMERA, "fused", start=l_walk.start, vision=StubVision(l_walk))
    end = res.poses[-1]
    assert math.hypot(end.x_m - l_walk.truth[-1].x_m, end.y_m - l_walk.truth[-1].y_m) < 0.5
    assert res.stats.used.get("imu_gap", 0) == 1


@pytest.mark.parametrize("t_bad", [math.inf, math.nan])
def test_items_with_a_non_finite_time_are_refused(l_walk, t_bad):
    items = stream_of(l_walk)
    items.insert(1000, ImuSample(t_bad, 0.0, 0.0, 9.81, 0.0, 0.0, 0.0))
    items.insert(1500, FrameSample(t_bad, 0, np.zeros((2, 2, 3), np.uint8)))
    res = track(items, L_VENUE, VenueGraph(L_VENUE), DEFAULT_CAMERA, "fused", start=l_walk.start,
                vision=StubVision(l_walk))
    assert res.stats.bad_items == 2
    assert all(math.isfinite(p.t_s) and math.isfinite(p.x_m) for p in res.poses)
    end = res.poses[-1]
    assert math.hypot(end.x_m - l_walk.truth[-1].x_m, end.y_m - l_walk.truth[-1].y_m) < 0.3


@pytest.mark.parametrize("mode", ["fused", "pdr"])
def test_advance_then_pose_is_what_process_returns(l_walk, mode):
    """The navigator's lazy path (advance, then pose() only for the poses it keeps) sees the same
    poses at the same items as process(), in both pose-emitting regimes (frames; pdr's IMU beat)."""
    graph = VenueGraph(L_VENUE)
    eager = TrackingPipeline(L_VENUE, graph, DEFAULT_CAMERA, mode, start=l_walk.start, vision=StubVision(l_walk))
    lazy = TrackingPipeline(L_VENUE, graph, DEFAULT_CAMERA, mode, start=l_walk.start, vision=StubVision(l_walk))
    n = 0
    for item in stream_of(l_walk):
        pose = eager.process(item)
        t_s = lazy.advance(item)
        assert (pose is None) == (t_s is None)
        if pose is not None:
            assert t_s == pose.t_s and lazy.pose() == pose
            n += 1
    assert n > 100 and lazy.pose() == eager.pose()


class _HintRecorder:
    """A vision stage that sees no tape and records the ``markers_near`` hints it is given."""

    def __init__(self) -> None:
        self.hints: list[tuple[float, bool | None]] = []

    def process(self, frame, markers_near=None, still=None):
        self.hints.append((frame.t_s, markers_near))
        return FakeVision(frame.t_s, TapeObservation(frame.t_s, False), None, None)


def _hints_at(start, duration_s=1.0):
    """The hints a pipeline on a landmark venue gives its vision stage, standing still at ``start``."""
    landmarks = (Landmark("m1", "aruco", 0.0, 0.0, dictionary="DICT_4X4_50", marker_id=7),)
    venue = replace(L_VENUE, landmarks=landmarks)
    vision = _HintRecorder()
    pipe = TrackingPipeline(venue, VenueGraph(venue), DEFAULT_CAMERA, start=start, vision=vision)
    image = np.zeros((2, 2, 3), np.uint8)
    for k in range(int(duration_s * 100)):
        t_s = k / 100
        pipe.process(ImuSample(t_s, 0.0, 0.0, 9.81, 0.0, 0.0, 0.0))
        if k % 5 == 0:
            pipe.process(FrameSample(t_s, k // 5, image))
    return vision.hints


def test_the_vision_stage_is_told_whether_a_landmark_may_be_in_view():
    near = _hints_at((1.0, 0.0, 0.0))
    far = _hints_at((20.0, 14.0, 0.0))  # ~24 m from the only landmark
    unknown = _hints_at(None)
    assert near and {h for _, h in near} == {True}
    assert far and {h for _, h in far} == {False}
    assert unknown and {h for _, h in unknown} == {None}  # no pose yet: the stage searches at its full rate


class WidthRecordingVision(StubVision):
    """The stub vision stage, also recording the band width it is told before each frame."""

    def __init__(self, walk):
        super().__init__(walk)
        self.width, self.told = None, []

    def use_band_width(self, band_width_m):
        self.width = band_width_m

    def process(self, frame, markers_near=None, still=None):
        self.told.append((frame.t_s, self.width))
        return super().process(frame, markers_near, still)


def test_the_vision_stage_is_told_the_band_width_of_the_tape_near_the_pose(l_walk):
    """An edge with a band width of its own (issue 18): the frames walked along it are measured against
    its width, the others against the venue's; a venue without any is never told (nothing changes)."""
    narrow = replace(L_VENUE, edges=(Edge("ab", "a", "b"), Edge("bc", "b", "c", band_width_m=0.02)))
    vision = WidthRecordingVision(l_walk)
    track(stream_of(l_walk), narrow, VenueGraph(narrow), DEFAULT_CAMERA, "fused", start=l_walk.start, vision=vision)
    truth = {round(s.t_s, 3): s for s in l_walk.truth}
    on_ab, on_bc = set(), set()
    for t, width in vision.told:
        s = truth.get(round(t, 3))
        if s is None or math.hypot(s.x_m - 20.0, s.y_m) < 1.5:  # near the corner both tapes are near
            continue
        (on_ab if s.y_m < 1.0 else on_bc).add(width)
    assert on_ab == {0.05} and on_bc == {0.02}
    plain = WidthRecordingVision(l_walk)
    track(stream_of(l_walk), L_VENUE, VenueGraph(L_VENUE), DEFAULT_CAMERA, "fused", start=l_walk.start, vision=plain)
    assert {w for _, w in plain.told} == {None}
