"""Hand-built venues and small walks shared by the simulator tests."""

from __future__ import annotations

import math

import numpy as np

from runtime.sim import SimConfig, simulate
from runtime.venue.model import Edge, Landmark, Node, Venue

ARUCO_ID = 7
QR_PAYLOAD = "arianna:sim-test:q1"


def straight_venue() -> Venue:
    """One 12 m tape due north, an ArUco marker beside it at 4 m and a QR code beside it at 8 m."""
    return Venue(
        "sim-straight", "Straight test tape",
        nodes=(Node("a", 0.0, 0.0, "end"), Node("b", 0.0, 12.0, "end")),
        edges=(Edge("e", "a", "b", surface="tiles"),),
        landmarks=(
            Landmark("m1", "aruco", 0.25, 4.0, 90.0, 0.15, "DICT_4X4_50", ARUCO_ID),
            Landmark("q1", "qr", 0.25, 8.0, 90.0, 0.16, payload=QR_PAYLOAD),
        ),
    )


def square_venue() -> Venue:
    """A 6 m square loop (four left turns walking a->b->c->d->a) and a tail to the south."""
    return Venue(
        "sim-square", "Square test loop",
        nodes=(Node("a", 0.0, 0.0), Node("b", 6.0, 0.0), Node("c", 6.0, 6.0), Node("d", 0.0, 6.0), Node("s", 0.0, -4.0, "end")),
        edges=(Edge("ab", "a", "b"), Edge("bc", "b", "c"), Edge("cd", "c", "d"), Edge("da", "d", "a"), Edge("sa", "s", "a")),
    )


def short_config(**changes) -> SimConfig:
    """Default settings with a 2 s stand-still (keeps tests fast)."""
    return SimConfig(stand_still_s=2.0, end_still_s=1.0).with_(**changes)


def heading_from_gyro(sim) -> np.ndarray:
    """Integrate the gyroscope projected on the true gravity direction from the true initial heading."""
    imu = sim.imu
    rate = np.sum(imu.gyro_rads * imu.gravity_dev, axis=1)
    inc = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(imu.t_s))])
    return sim.track.yaw_rad[0] + inc


def wrap(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def fully_in_view(sim, pose, mp, margin_px: float = 3.0) -> bool:
    """True when the marker's printed sheet projects entirely inside the frame."""
    from runtime.sim.markers import bitmap_to_venue

    r = sim.renderer
    n = mp.levels[0].shape[0]
    c = r.venue_to_image_ss(pose) @ bitmap_to_venue(mp, 0) @ np.array([[0, 0, 1], [n, 0, 1], [n, n, 1], [0, n, 1]], float).T
    if np.any(c[2] <= 0):
        return False
    uv = (c[:2] / c[2] - (r.ss - 1) / 2) / r.ss
    cam = sim.camera
    return bool(uv.min() >= margin_px and uv[0].max() <= cam.width - 1 - margin_px and uv[1].max() <= cam.height - 1 - margin_px)


def walk(venue: Venue, waypoints: list[str], cfg: SimConfig, seed: int = 1):
    return simulate(venue, waypoints, cfg, seed)
