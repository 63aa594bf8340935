"""What the camera truly saw of the tape in a frame, from the true pose and the venue geometry.

Every tape edge is sampled every ``SPACING_M`` along its centreline, each sample carrying the
direction along which the detector's *left* colour lies on the left (the edge's from->to bearing
when its colours are the detector's (left, right), the reverse when they are swapped; samples of
other-coloured tape are left out). For a frame with true floor point ``p``, yaw ``psi``, pitch,
roll and height, a sample ``q`` is in the floor frame at

    right = (q - p) . (sin psi, -cos psi),      fwd = (q - p) . (cos psi, sin psi)

and it is *seen* when ``floor_to_pixel(pitch, roll, height)`` puts it inside the image (with a
margin). The tape is *in view* when at least ``MIN_VIEW_LENGTH_M`` of centreline is seen; it is
*straight* when every sample seen or just past the border (``STRAIGHT_MARGIN_PX``: a band's
width still shows there) lies within ``STRAIGHT_TOL_M`` of one line with one direction.
Then the true angle is ``wrap(beta - psi)`` and the true offset ``(q - p) . n_r(beta)`` with
``n_r(beta) = (sin beta, -cos beta)``, turned into the device sense like the observations
(:func:`runtime.vision.geometry.device_offset`).
Truth per frame comes from a :class:`runtime.sim.Simulation` (``pose_at``) or a recording's
``truth_frames.csv`` (``t_s,x,y,heading,pitch_deg,roll_deg,height_m,dropped``), falling back to
``truth.csv`` with the camera model's nominal pitch and height.
"""

from __future__ import annotations

import csv
import itertools
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from runtime.camera import CameraModel
from runtime.errors import RecordingError
from runtime.values import TruthSample
from runtime.venue.graph import VenueGraph
from runtime.venue.model import Venue
from runtime.vision.geometry import device_offset

__all__ = ["FrameTruth", "TapeTruth", "TrueTape", "read_truth_frames", "truth_from_samples"]

SPACING_M = 0.01  # [m] centreline sampling step
MIN_VIEW_LENGTH_M = 0.3  # [m] seen centreline needed to call the tape "in view"
STRAIGHT_TOL_M = 0.01  # [m] seen samples this close to one line make a straight view
VIEW_MARGIN_PX = 2.0  # [px] samples this close to the image border do not count as seen
STRAIGHT_MARGIN_PX = 4.0  # [px] ... but samples this far past it still make the view "not straight"
BEND_MIN_RAD = math.radians(25.0)  # [rad] a direction change above this is a corner for the truth
BEND_MARGIN_PX = 10.0  # [px] a corner must be this far inside the image to count as seen
SEARCH_RADIUS_M = 4.0  # [m] only samples this close to the phone are projected


@dataclass(frozen=True, slots=True)
class FrameTruth:
    """The phone's true pose at a frame (floor point, yaw, pitch, roll, height)."""

    t_s: float
    x_m: float
    y_m: float
    heading_rad: float
    pitch_rad: float
    roll_rad: float
    height_m: float


@dataclass(frozen=True, slots=True)
class TrueTape:
    """What of the tape a frame truly shows.

    Attributes:
        in_view: enough centreline is inside the image; straight: it is one straight piece.
        angle_rad, offset_m: the true observation (NaN unless straight).
        seen_m: length of centreline inside the image [m].
    """

    in_view: bool
    straight: bool
    angle_rad: float
    offset_m: float
    seen_m: float


class TapeTruth:
    """Samples of a venue's tape with their left-colour directions, for per-frame truth."""

    def __init__(self, venue: Venue, left: str, right: str, graph: VenueGraph | None = None) -> None:
        graph = graph or VenueGraph(venue)
        pts, dirs = [], []
        for edge in venue.edges:
            colors = venue.edge_colors(edge)
            if colors == (left, right):
                flip = 0.0
            elif colors == (right, left):
                flip = math.pi
            else:
                continue
            line = np.asarray(graph.line(edge.id).coords, dtype=float)
            for a, b in itertools.pairwise(line):
                seg = b - a
                length = float(np.hypot(*seg))
                if length <= 1e-9:
                    continue
                n = max(math.ceil(length / SPACING_M), 1)
                t = (np.arange(n) + 0.5) / n
                pts.append(a + t[:, None] * seg)
                dirs.append(np.full(n, math.atan2(seg[1], seg[0]) + flip))
        self.points = np.vstack(pts) if pts else np.zeros((0, 2))
        self.bearings = np.concatenate(dirs) if dirs else np.zeros(0)
        self.bends = _bend_points(venue, graph)

    def bend_in_view(self, camera: CameraModel, ft: FrameTruth) -> tuple[float, float] | None:
        """(right_m, fwd_m) of the nearest bend or junction of the tape inside the image, or None."""
        if not len(self.bends):
            return None
        rel = self.bends - np.array([ft.x_m, ft.y_m])
        s, c = math.sin(ft.heading_rad), math.cos(ft.heading_rad)
        right, fwd = rel[:, 0] * s - rel[:, 1] * c, rel[:, 0] * c + rel[:, 1] * s
        p = camera.floor_to_pixel(ft.pitch_rad, ft.roll_rad, ft.height_m) @ np.vstack([right, fwd, np.ones(len(rel))])
        with np.errstate(divide="ignore", invalid="ignore"):
            u, v = p[0] / p[2], p[1] / p[2]
        m = BEND_MARGIN_PX
        ok = (p[2] > 1e-9) & (u >= m) & (u <= camera.width - 1 - m) & (v >= m) & (v <= camera.height - 1 - m)
        if not ok.any():
            return None
        k = int(np.argmin(np.where(ok, right**2 + fwd**2, np.inf)))
        return float(right[k]), float(fwd[k])

    def at(self, camera: CameraModel, ft: FrameTruth) -> TrueTape:
        """The true tape of one frame seen by ``camera`` (working or full size) at pose ``ft``."""
        none = TrueTape(False, False, math.nan, math.nan, 0.0)
        if not len(self.points):
            return none
        rel = self.points - np.array([ft.x_m, ft.y_m])
        near = np.einsum("ij,ij->i", rel, rel) <= SEARCH_RADIUS_M**2
        rel, bearings = rel[near], self.bearings[near]
        if not len(rel):
            return none
        s, c = math.sin(ft.heading_rad), math.cos(ft.heading_rad)
        right, fwd = rel[:, 0] * s - rel[:, 1] * c, rel[:, 0] * c + rel[:, 1] * s
        p = camera.floor_to_pixel(ft.pitch_rad, ft.roll_rad, ft.height_m) @ np.vstack([right, fwd, np.ones(len(rel))])
        with np.errstate(divide="ignore", invalid="ignore"):
            u, v = p[0] / p[2], p[1] / p[2]
        def inside(m: float) -> np.ndarray:
            return (p[2] > 1e-9) & (u >= m) & (u <= camera.width - 1 - m) & (v >= m) & (v <= camera.height - 1 - m)

        seen = inside(VIEW_MARGIN_PX)
        seen_m = float(seen.sum()) * SPACING_M
        if seen_m < MIN_VIEW_LENGTH_M:
            return TrueTape(False, False, math.nan, math.nan, seen_m)
        rel_seen, b_seen = rel[seen], bearings[seen]
        k = int(np.argmin(np.einsum("ij,ij->i", rel_seen, rel_seen)))
        touching = inside(-STRAIGHT_MARGIN_PX)  # tape just past the border still shows its band
        rel_all, b_all = rel[touching], bearings[touching]
        beta = float(b_seen[k])
        n_r = np.array([math.sin(beta), -math.cos(beta)])
        dist = np.abs((rel_all - rel_seen[k]) @ n_r)
        same_dir = np.abs(np.angle(np.exp(1j * (b_all - beta)))) < math.radians(1.0)
        if not (np.all(dist <= STRAIGHT_TOL_M) and np.all(same_dir)):
            return TrueTape(True, False, math.nan, math.nan, seen_m)
        angle = math.remainder(beta - ft.heading_rad, 2.0 * math.pi)
        return TrueTape(True, True, angle, device_offset(float(rel_seen[k] @ n_r), angle), seen_m)


def _bend_points(venue: Venue, graph: VenueGraph) -> np.ndarray:
    """Nodes and polyline vertices where the tape changes direction by more than ``BEND_MIN_RAD``."""
    out = []
    away: dict[str, list[float]] = {}
    for edge in venue.edges:
        line = np.asarray(graph.line(edge.id).coords, dtype=float)
        if len(line) < 2:
            continue
        a0, a1 = line[1] - line[0], line[-2] - line[-1]
        away.setdefault(edge.from_node, []).append(math.atan2(a0[1], a0[0]))
        away.setdefault(edge.to_node, []).append(math.atan2(a1[1], a1[0]))
        for prev, cur, nxt in zip(line[:-2], line[1:-1], line[2:]):
            a, b = cur - prev, nxt - cur
            turn = math.atan2(float(a[0] * b[1] - a[1] * b[0]), float(a @ b))
            if abs(turn) > BEND_MIN_RAD:
                out.append(cur)
    for node_id, dirs in away.items():
        straight_through = len(dirs) == 2 and abs(math.remainder(dirs[0] - dirs[1], 2 * math.pi)) > math.pi - BEND_MIN_RAD
        if len(dirs) >= 2 and not straight_through:
            n = venue.node(node_id)
            out.append(np.array([n.x_m, n.y_m]))
    return np.array(out) if out else np.zeros((0, 2))


def truth_from_samples(samples: list[TruthSample], camera: CameraModel) -> callable:
    """A per-time truth lookup from ``truth.csv`` samples, with the nominal pitch and height."""
    if not samples:
        raise RecordingError("the recording has no truth", hint="evaluation needs truth.csv or truth_frames.csv")
    t = np.array([s.t_s for s in samples])
    x = np.array([s.x_m for s in samples])
    y = np.array([s.y_m for s in samples])
    h = np.unwrap(np.array([s.heading_rad for s in samples]))
    pitch, height = math.radians(camera.pitch_deg), camera.height_m

    def at(t_s: float) -> FrameTruth:
        return FrameTruth(t_s, float(np.interp(t_s, t, x)), float(np.interp(t_s, t, y)),
                          math.remainder(float(np.interp(t_s, t, h)), 2 * math.pi), pitch, 0.0, height)

    return at


def read_truth_frames(folder: str | os.PathLike) -> dict[float, FrameTruth] | None:
    """``truth_frames.csv`` of a recording folder keyed by frame time (dropped frames left out).

    Returns None when the file does not exist.
    """
    path = Path(folder) / "truth_frames.csv"
    if not path.is_file():
        return None
    out: dict[float, FrameTruth] = {}
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        need = {"t_s", "x", "y", "heading", "pitch_deg", "roll_deg", "height_m"}
        if reader.fieldnames is None or not need <= set(reader.fieldnames):
            raise RecordingError(f"bad header, expected {','.join(sorted(need))}", where=f"{path}:1")
        for line_no, row in enumerate(reader, start=2):
            try:
                if row.get("dropped", "0").strip() in ("1", "true", "True"):
                    continue
                ft = FrameTruth(float(row["t_s"]), float(row["x"]), float(row["y"]), float(row["heading"]),
                                math.radians(float(row["pitch_deg"])), math.radians(float(row["roll_deg"])),
                                float(row["height_m"]))
            except (TypeError, ValueError) as exc:
                raise RecordingError(f"unreadable row ({exc})", where=f"{path}:{line_no}") from None
            out[round(ft.t_s, 6)] = ft
    return out
