"""A PNG of the venue map with the true, PDR-only and fused tracks (as the paper's Figs. 7-9).

Drawn with matplotlib's Agg backend (no display needed) into memory and written atomically.
Tapes are grey lines, nodes dots, POIs labelled diamonds, markers squares; each track is a
polyline of (x_m, y_m) in the venue frame, with equal axis scales, the view fitted to the tracks
with a ``MARGIN_M`` border (the whole venue when there are no tracks).
"""

from __future__ import annotations

import io
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

from runtime.fsio import atomic_write_bytes
from runtime.venue.graph import VenueGraph

__all__ = ["TRACK_STYLES", "plot_tracks"]

#: track name -> matplotlib style (colour, line style, width)
TRACK_STYLES: dict[str, dict[str, object]] = {
    "truth": {"color": "black", "linestyle": "-", "linewidth": 2.0},
    "pdr": {"color": "tab:red", "linestyle": "--", "linewidth": 1.3},
    "fused": {"color": "tab:blue", "linestyle": "-", "linewidth": 1.3},
    "matched": {"color": "tab:green", "linestyle": ":", "linewidth": 1.3},
}
MARGIN_M = 4.0  # [m] map shown around the tracks
LABELS = {"truth": "ground truth", "pdr": "PDR only", "fused": "fused (camera + IMU)", "matched": "map-matched"}


def _draw_venue(ax, graph: VenueGraph) -> None:
    venue = graph.venue
    for e in venue.edges:
        xs, ys = graph.line(e.id).xy
        ax.plot(xs, ys, color="0.75", linewidth=6, solid_capstyle="round", zorder=1)
    ax.scatter([n.x_m for n in venue.nodes], [n.y_m for n in venue.nodes], s=12, color="0.4", zorder=2)
    if venue.landmarks:
        ax.scatter([m.x_m for m in venue.landmarks], [m.y_m for m in venue.landmarks], marker="s", s=14,
                   color="tab:purple", zorder=3, label="markers")
    for p in venue.pois:
        ax.scatter([p.x_m], [p.y_m], marker="D", s=18, color="tab:orange", zorder=3)
        ax.annotate(p.name, (p.x_m, p.y_m), fontsize=6, xytext=(3, 3), textcoords="offset points", color="0.25")


def plot_tracks(graph: VenueGraph, tracks: Mapping[str, Sequence[tuple[float, float]]],
                path: str | os.PathLike, title: str = "") -> Path:
    """Write the venue map with ``tracks`` (name -> [(x_m, y_m), ...]) to a PNG at ``path``."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 7.0), dpi=120)
    ax = fig.add_subplot(1, 1, 1)
    _draw_venue(ax, graph)
    for name, pts in tracks.items():
        if len(pts) < 2:
            continue
        xs, ys = zip(*pts)
        ax.plot(xs, ys, label=LABELS.get(name, name), zorder=4, **TRACK_STYLES.get(name, {}))
        ax.scatter([xs[0]], [ys[0]], marker="o", s=20, color=TRACK_STYLES.get(name, {}).get("color", "k"), zorder=5)
    pts = [p for track in tracks.values() for p in track]
    if pts:
        xs, ys = zip(*pts)
        half_m = max(max(xs) - min(xs), max(ys) - min(ys)) / 2.0 + MARGIN_M
        cx, cy = (max(xs) + min(xs)) / 2.0, (max(ys) + min(ys)) / 2.0
        ax.set_xlim(cx - half_m, cx + half_m)
        ax.set_ylim(cy - half_m, cy + half_m)
        ax.set_aspect("equal", adjustable="box")
    else:
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, linewidth=0.3, alpha=0.5)
    ax.set_title(title or graph.venue.name, fontsize=9)
    ax.legend(loc="best", fontsize=7)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight")
    return atomic_write_bytes(path, buf.getvalue())
