"""Along-track error on the path walked counts every match, also those on the wrong tape (issue 20).

The walker goes 20 m north up the entrance tape of the demo museum at 1 m/s. The matches are
1 m ahead of the truth; in the last 5 s they sit on the west corridor (the wrong tape) 3 m past
the hall junction while the truth is still on the entrance tape. The right-tape figure drops
those samples (it said 0.78 m where the walked path had 5.30 m RMS); the walked-path figure keeps
them, and a lap of the same tape later does not confuse it.
"""

from __future__ import annotations

import math

from runtime.nav.accuracy import nav_accuracy
from runtime.nav.navigator import NavRecord
from runtime.values import MapMatch, TruthSample
from tests.synthetic_poses import pose_at


def test_the_walked_path_counts_matches_on_the_wrong_tape(museum):
    truth = [TruthSample(k / 10, 0.0, min(k / 10, 10.0) if k <= 100 else 10.0 - (k - 100) / 10, math.pi / 2)
             for k in range(0, 201)]  # up to the hall in 10 s, back down in the next 10 s (a second passage)
    track = []
    for k in range(0, 101, 2):
        t_s = k / 10
        y = min(t_s + 1.0, 10.0)
        if t_s < 5.0:
            match = MapMatch(t_s, "entrance_hall", y, 0.0, y, math.pi / 2, 0.0, 0.9)
        else:  # on the west corridor, 3 m from the hall: 3 + (10 - t) m ahead of the truth
            match = MapMatch(t_s, "hall_west", 3.0, -3.0, 10.0, math.pi, 0.0, 0.5)
        track.append(NavRecord(pose_at(t_s, match.x_m, match.y_m, math.pi / 2, 0.3), match, True))
    acc = nav_accuracy(museum, truth, track)
    right = [1.0] * 25  # the first 5 s: 1 m ahead on the right tape
    wrong = [3.0 + (10.0 - k / 10) for k in range(50, 101, 2)]  # along the walked path to the match
    assert acc.right_edge_pct < 70.0  # most wrong-tape samples are dropped from the right-tape figure
    expected = math.sqrt(sum(e * e for e in right + wrong) / (len(right) + len(wrong)))
    # the walked path ends at the hall: the match 3 m down the west corridor is placed at the hall
    # (the path's nearest point), so the walked-path error is at least (10 - t) there
    floor = math.sqrt(sum(e * e for e in right + [10.0 - k / 10 for k in range(50, 101, 2)]) / (len(right) + len(wrong)))
    assert floor - 1e-6 <= acc.walked_along_rms_m <= expected + 1e-6
    assert acc.walked_along_rms_m > 1.3 * acc.along_rms_m  # the dropped samples were the worst
    assert 0.0 <= acc.sigma1_pct <= 100.0 and acc.sigma1_pct <= acc.sigma2_pct
