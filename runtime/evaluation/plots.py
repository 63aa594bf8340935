"""``arianna eval --plots``: the tracks of every scenario (paper Figs. 7-9) and the error over time
of PDR-only, quantized (the CNN-like left/right signal, Fig. 10) and fused tracking."""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from runtime.evaluation.experiments import WalkResult
from runtime.fsio import atomic_write_bytes

__all__ = ["write_plots"]

_COLORS = {"pdr": "tab:red", "quantized": "tab:orange", "fused": "tab:blue"}
_LABELS = {"pdr": "PDR only", "quantized": "quantized left/right vision (CNN-like)", "fused": "fused (camera + IMU)"}


def _error_over_time(walk: WalkResult, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg", force=True)
    from matplotlib.figure import Figure

    truth = np.array(walk.truth)
    fig = Figure(figsize=(7.0, 3.6), dpi=120)
    ax = fig.add_subplot(1, 1, 1)
    for mode, track in walk.tracks.items():
        if len(track) < 2:
            continue
        tr = np.array(track)
        tx = np.interp(tr[:, 0], truth[:, 0], truth[:, 1])
        ty = np.interp(tr[:, 0], truth[:, 0], truth[:, 2])
        ax.plot(tr[:, 0], np.hypot(tr[:, 1] - tx, tr[:, 2] - ty), color=_COLORS.get(mode, "k"),
                label=_LABELS.get(mode, mode), linewidth=1.1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("position error [m]")
    ax.set_title(f"{walk.scenario} (seed {walk.seed}): position error over time", fontsize=9)
    ax.grid(True, linewidth=0.3, alpha=0.5)
    ax.legend(fontsize=7)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight")
    return atomic_write_bytes(path, buf.getvalue())


def write_plots(walks: Sequence[WalkResult], out_dir: Path) -> list[Path]:
    """For the first seed of every scenario: the tracks on the venue map and the error over time."""
    from runtime.nav.plot import plot_tracks
    from runtime.sim.scenarios import get_scenario
    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    out_dir.mkdir(parents=True, exist_ok=True)
    written, seen = [], set()
    for w in walks:
        if w.scenario in seen or not w.tracks:
            continue
        seen.add(w.scenario)
        graph = VenueGraph(load_venue(find_venue(get_scenario(w.scenario).venue_id)))
        tracks = {"truth": [(x, y) for _, x, y in w.truth]}
        tracks.update({m: [(x, y) for _, x, y in tr] for m, tr in w.tracks.items() if m in ("pdr", "fused")})
        written.append(plot_tracks(graph, tracks, out_dir / f"{w.scenario}-tracks.png",
                                   title=f"{w.scenario} (seed {w.seed}): truth, PDR only and fused"))
        written.append(_error_over_time(w, out_dir / f"{w.scenario}-error.png"))
    return written
