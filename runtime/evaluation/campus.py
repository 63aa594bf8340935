"""Synthetic campus venues of any size, and walks on them, for the scale bench and its tests.

A campus is a grid of junctions ``SPACING_M`` apart joined by straight tapes (every
``BENT_EVERY``-th horizontal one bent through a point ``BEND_M`` north of its middle), with
dead-end spurs into the middle of some blocks (a diagonal tape from a block's south-west corner,
``SPUR_M`` long, ending at an ``end`` node), ArUco and QR markers on the tape next to some
junctions, and points of interest along some tapes (a quarter of them destinations). The grid is
the smallest square-ish one whose tapes plus spurs reach the asked number of edges exactly; every
venue validates without errors (no tapes cross, none come closer than the camera tolerates,
markers and POIs are on the tape).

Walks are fused-pose streams as the map matcher sees them: a shortest route between two seeded
junctions, walked at ``SPEED_MPS``, a pose every ``1 / POSE_HZ`` s with seeded Gaussian position
and heading noise.

Example::

    >>> v = campus_venue(1000)
    >>> len(v.edges)
    1000
"""

from __future__ import annotations

import math
import re

import numpy as np

from runtime.values import Pose
from runtime.venue.model import Edge, Landmark, Node, Poi, Venue

__all__ = ["SPACING_M", "campus_venue", "campus_yaml", "campus_walk", "route_walk"]

SPACING_M = 8.0  # [m] between neighbouring junctions
BEND_M = 0.6  # [m] how far a bent tape's middle point lies north of the straight line
BENT_EVERY = 7  # every 7th horizontal tape is bent
SPUR_M = 2.5  # [m] along each axis: a spur ends at (x + 2.5, y + 2.5) of its junction
MARKER_EVERY = 11  # a marker beside every 11th junction
MARKER_AT_M = 0.8  # [m] east of its junction, on the tape
POI_EVERY = 23  # a POI on every 23rd tape
ARUCO_DICT, ARUCO_SIZE = "DICT_6X6_1000", 1000  # then QR markers
SPEED_MPS = 1.2  # [m/s] walking speed of the walks
POSE_HZ = 10.0  # [Hz] fused poses a second
POS_NOISE_M = 0.15  # [m] one-sigma position noise per axis
HEADING_NOISE_RAD = 0.08  # [rad]


def _grid(n_edges: int) -> tuple[int, int, int]:
    """(rows, cols, spurs) with 2 r c - r - c + spurs == n_edges and spurs < (r - 1)(c - 1)."""
    if n_edges < 1:
        raise ValueError("a campus needs at least one edge")
    side = 2
    while True:
        for rows, cols in ((side, side), (side, side + 1)):
            grid = 2 * rows * cols - rows - cols
            if grid <= n_edges <= grid + (rows - 1) * (cols - 1):
                return rows, cols, n_edges - grid
        side += 1
        if 2 * side * side - 2 * side > n_edges:  # only spurs could not fill: a line of tapes
            return 1, n_edges + 1, 0


def campus_venue(n_edges: int, seed: int = 0) -> Venue:
    """A campus venue with exactly ``n_edges`` tapes (see the module docstring)."""
    rows, cols, spurs = _grid(n_edges)
    rng = np.random.default_rng(seed)
    nodes = []
    for r in range(rows):
        for c in range(cols):
            deg = (r > 0) + (r < rows - 1) + (c > 0) + (c < cols - 1)
            kind = "junction" if deg > 2 else "corner" if deg == 2 else "end"
            nodes.append(Node(f"n{r}_{c}", c * SPACING_M, r * SPACING_M, kind))
    edges: list[Edge] = []
    for r in range(rows):
        for c in range(cols - 1):
            k = len(edges)
            bend = ((c * SPACING_M + SPACING_M / 2, r * SPACING_M + BEND_M),) if k % BENT_EVERY == 3 else ()
            edges.append(Edge(f"e{k}", f"n{r}_{c}", f"n{r}_{c + 1}", points=bend))
    for r in range(rows - 1):
        for c in range(cols):
            edges.append(Edge(f"e{len(edges)}", f"n{r}_{c}", f"n{r + 1}_{c}"))
    blocks = [(r, c) for r in range(rows - 1) for c in range(cols - 1)]
    for i in sorted(rng.choice(len(blocks), size=spurs, replace=False).tolist()) if spurs else ():
        r, c = blocks[i]
        nodes.append(Node(f"s{r}_{c}", c * SPACING_M + SPUR_M, r * SPACING_M + SPUR_M, "end", f"Room {r}-{c}"))
        edges.append(Edge(f"e{len(edges)}", f"n{r}_{c}", f"s{r}_{c}"))
    return Venue(id=f"campus-{n_edges}", name=f"Synthetic campus ({n_edges} tapes)",
                 description="A generated campus for the scale bench.", nodes=tuple(nodes), edges=tuple(edges),
                 landmarks=_markers(rows, cols, n_edges), pois=_pois(edges))


def _markers(rows: int, cols: int, n_edges: int) -> tuple[Landmark, ...]:
    out = []
    for i in range(0, rows * (cols - 1), MARKER_EVERY):  # junctions with a tape to the east
        r, c = divmod(i, cols - 1)
        x, y, k = c * SPACING_M + MARKER_AT_M, r * SPACING_M, len(out)
        if k < ARUCO_SIZE:
            out.append(Landmark(f"m{k}", "aruco", x, y, 0.0, 0.15, ARUCO_DICT, k, text=f"Junction {r}-{c}."))
        else:
            out.append(Landmark(f"q{k}", "qr", x, y, 0.0, 0.2, payload=f"arianna:campus-{n_edges}:{k}",
                                text=f"Junction {r}-{c}."))
    return tuple(out)


def _pois(edges: list[Edge]) -> tuple[Poi, ...]:
    out = []
    for k in range(0, len(edges), POI_EVERY):
        e = edges[k]
        side = "left" if (k // POI_EVERY) % 2 else "right"
        out.append(Poi(f"p{k}", f"Room {k}", 0.0, 0.0, edge=e.id,
                       offset_m=1.5, side=side, radius_m=3.0, category="room",
                       destination=(k // POI_EVERY) % 4 == 0))
    return tuple(out)


_PLAIN = re.compile(r"^[A-Za-z_][A-Za-z0-9_-]*$")  # written unquoted
_KEYWORDS = {"true", "false", "yes", "no", "on", "off", "null", "y", "n"}


def _flow(d: dict) -> str:
    return "{" + ", ".join(f"{k}: {_scalar(v)}" for k, v in d.items()) + "}"


def _scalar(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, list):
        return "[" + ", ".join(_scalar(w) for w in v) + "]"
    text = str(v)
    if _PLAIN.match(text) and text.lower() not in _KEYWORDS:
        return text
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _compact(section: str, item: dict) -> dict:
    """An element's mapping without the values the loader defaults to anyway."""
    if section == "edges" and item.get("environment") == "indoor":
        item = {k: v for k, v in item.items() if k != "environment"}
    return item


def campus_yaml(venue: Venue) -> str:
    """The venue as compact ``venue.yaml`` text (one flow mapping a line: a 50 000-tape campus is
    about 3 MB, under the loader's size limit; the writer's block style would not be)."""
    from runtime.venue.writer import venue_to_dict

    d = venue_to_dict(venue)
    lines = [f"# ARIANNA synthetic campus, {len(venue.edges)} tapes (runtime/evaluation/campus.py)"]
    for key, value in d.items():
        if isinstance(value, list):
            lines.append(f"{key}:" + ("" if value else " []"))
            lines.extend(f"  - {_flow(_compact(key, item))}" for item in value)
        elif isinstance(value, dict):
            lines.append(f"{key}: {_flow(value)}")
        else:
            lines.append(f"{key}: {_scalar(value)}")
    return "\n".join(lines) + "\n"


def route_walk(graph, route, seed: int = 0, speed_mps: float = SPEED_MPS, pose_hz: float = POSE_HZ) -> list[Pose]:
    """Noisy fused poses along ``route`` (a :class:`~runtime.venue.graph.Route` of ``graph``)."""
    rng = np.random.default_rng(seed)
    n = max(int(route.length_m / speed_mps * pose_hz), 1)
    var = POS_NOISE_M ** 2
    cov = (var, 0.0, 0.0, 0.0, 0.0, 0.0, var, 0.0, 0.0, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0,
           0.0, 0.0, 0.0, HEADING_NOISE_RAD ** 2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.01)
    noise = rng.normal(size=(n + 1, 3))
    poses = []
    for i in range(n + 1):
        p = graph.route_point(route, route.length_m * i / n)
        poses.append(Pose(i / pose_hz, p.x_m + POS_NOISE_M * float(noise[i, 0]), p.y_m + POS_NOISE_M * float(noise[i, 1]),
                          0.7, p.bearing_rad + HEADING_NOISE_RAD * float(noise[i, 2]), 0.0, cov))
    return poses


def campus_walk(graph, seed: int = 0, min_length_m: float = 60.0, max_length_m: float = 200.0):
    """(route, poses): a walk on a venue graph between two seeded nodes whose Manhattan distance is
    ``min_length_m`` to ``max_length_m`` (or as far apart as the venue allows below the maximum)."""
    rng = np.random.default_rng(seed)
    grid = list(graph.venue.nodes)
    best, best_d = (grid[0], grid[-1]), -1.0
    for _ in range(200):
        a, b = (grid[int(i)] for i in rng.choice(len(grid), size=2, replace=False))
        d = abs(a.x_m - b.x_m) + abs(a.y_m - b.y_m)
        if min_length_m <= d <= max_length_m:
            best = (a, b)
            break
        if best_d < d <= max_length_m:
            best, best_d = (a, b), d
    route = graph.route(best[0].id, best[1].id)
    return route, route_walk(graph, route, seed)


def _check() -> None:  # pragma: no cover - a quick manual look: python -m runtime.evaluation.campus
    v = campus_venue(1000)
    print(len(v.nodes), len(v.edges), len(v.landmarks), len(v.pois), math.floor(len(campus_yaml(v)) / 1024), "KiB")


if __name__ == "__main__":  # pragma: no cover
    _check()
