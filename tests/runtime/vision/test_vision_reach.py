"""The map-aided marker hint: a landmark within the markers' reach plus three position sigmas."""

from __future__ import annotations

import math

from runtime.values import Pose
from runtime.venue.model import Landmark
from runtime.vision.markers import MAX_FIX_DISTANCE_M
from runtime.vision.reach import SIGMA_MARGIN, markers_near

LANDMARKS = (
    Landmark("m1", "aruco", 10.0, 0.0, dictionary="DICT_4X4_50", marker_id=1),
    Landmark("q1", "qr", 0.0, 20.0, payload="arianna:t/q1"),
)


def _pose(x_m: float, y_m: float, sigma_m: float) -> Pose:
    var = sigma_m * sigma_m / 2.0  # split between x and y: pos_sigma_m = sqrt(var_x + var_y)
    cov = [0.0] * 25
    cov[0] = cov[6] = var
    return Pose(0.0, x_m, y_m, 0.7, 0.0, 0.0, tuple(cov))


def test_a_landmark_inside_the_reach_is_near_and_one_just_outside_is_not() -> None:
    inside, outside = 10.0 - MAX_FIX_DISTANCE_M + 0.05, 10.0 - MAX_FIX_DISTANCE_M - 0.05
    assert markers_near(_pose(inside, 0.0, 0.0), LANDMARKS) is True
    assert markers_near(_pose(outside, 0.0, 0.0), LANDMARKS) is False
    assert markers_near(_pose(0.0, 20.0 - MAX_FIX_DISTANCE_M + 0.05, 0.0), LANDMARKS) is True  # QR landmarks count


def test_the_position_sigma_widens_the_reach() -> None:
    x_m = 10.0 - MAX_FIX_DISTANCE_M - 0.5
    assert markers_near(_pose(x_m, 0.0, 0.1), LANDMARKS) is False  # 3 sigma = 0.3 m < 0.5 m
    assert markers_near(_pose(x_m, 0.0, 0.2), LANDMARKS) is True  # 3 sigma = 0.6 m
    assert markers_near(_pose(x_m, 0.0, 0.2), LANDMARKS, k_sigma=2.0) is False
    assert SIGMA_MARGIN == 3.0


def test_no_pose_or_a_broken_pose_is_dont_know_and_no_landmarks_is_never_near() -> None:
    assert markers_near(None, LANDMARKS) is None
    assert markers_near(_pose(math.nan, 0.0, 0.1), LANDMARKS) is None
    assert markers_near(_pose(0.0, 0.0, math.inf), LANDMARKS) is None
    assert markers_near(_pose(0.0, 0.0, math.nan), LANDMARKS) is None
    assert markers_near(_pose(10.0, 0.0, 0.1), ()) is False


def _facing(x_m: float, heading_rad: float, sigma_m: float = 0.1, sigma_heading_rad: float = 0.0) -> Pose:
    pose = _pose(x_m, 0.0, sigma_m)
    cov = list(pose.cov)
    cov[18] = sigma_heading_rad * sigma_heading_rad
    return Pose(0.0, x_m, 0.0, 0.7, heading_rad, 0.0, tuple(cov))


def test_a_landmark_behind_the_phone_is_not_in_view_unless_within_the_view_behind_it() -> None:
    from runtime.vision.reach import VIEW_BEHIND_M

    away = math.pi  # facing -x from x < 10 m: the landmark m1 at x = 10 m is behind
    margin = VIEW_BEHIND_M + SIGMA_MARGIN * 0.1
    assert markers_near(_facing(10.0 - 1.5, away), LANDMARKS) is False  # 1.5 m behind
    assert markers_near(_facing(10.0 - margin + 0.05, away), LANDMARKS) is True  # just inside the view behind
    assert markers_near(_facing(10.0 - margin - 0.05, away), LANDMARKS) is False
    assert markers_near(_facing(10.0 - 1.5, 0.0), LANDMARKS) is True  # the same distance ahead
    # an unsure heading widens the view: 3 sigma of 0.4 rad turns 1.5 m by ~1.4 m
    assert markers_near(_facing(10.0 - 1.5, away, sigma_heading_rad=0.4), LANDMARKS) is True
    assert markers_near(_facing(10.0 - 1.5, math.nan), LANDMARKS) is True  # heading unknown: within reach counts
    assert markers_near(_facing(10.0, math.pi / 2), LANDMARKS) is True  # the landmark under the phone
