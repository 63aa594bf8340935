"""Seeded walks whose map-matched edges are recorded (``matched_before.json``) and compared.

The recording was made with the matcher before the spatial index and the lazy bounded distances
(issue 23; commit 9808044, its all-pairs GraphDistances and linear candidate scan), by running
this file: ``PYTHONPATH=<that tree> python tests/runtime/mapmatch/match_walks.py OUT.json``.
Each walk: noisy fused poses along a route (runtime.evaluation.campus.route_walk), with the tape
out of view for 4 s of every 25 (the matcher's free and re-initialising modes) and one 3 m jump
(a marker fix) a third of the way.
"""

from __future__ import annotations

import json
import sys
from dataclasses import replace

#: (venue, seeds): bundled venue ids, or "campus-N" for a synthetic campus of N edges
CASES = (("demo-museum", (0, 1, 2)), ("farm-cultural-park", (0, 1)), ("roma-tre-lab", (0, 1)),
         ("campus-1000", (0, 1, 2)), ("campus-2500", (0, 1)))


def load_graph(name: str):
    from runtime.venue.graph import VenueGraph

    if name.startswith("campus-"):
        from runtime.evaluation.campus import campus_venue

        return VenueGraph(campus_venue(int(name.split("-")[1])))
    from runtime.venue.loader import find_venue, load_venue

    return VenueGraph(load_venue(find_venue(name)))


def walk(graph, seed: int) -> list[tuple]:
    """(pose, tape_visible) of one walk."""
    from runtime.evaluation.campus import campus_walk

    _, poses = campus_walk(graph, seed, min_length_m=40.0, max_length_m=160.0)
    out = []
    jump_at = len(poses) // 3
    for k, p in enumerate(poses):
        if k >= jump_at:
            p = replace(p, x_m=p.x_m + 3.0 * (k < jump_at + 5))
        out.append((p, (p.t_s % 25.0) < 21.0))
    return out


def matched(graph, matcher_cls, items) -> list[list]:
    """[edge id, offset] of every update (None for no match), then the committed matches."""
    m = matcher_cls(graph)
    out = []
    for pose, visible in items:
        r = m.update(pose, tape_visible=visible)
        out.append(None if r is None else [r.edge_id, r.offset_m])
    out.append(["committed", [[c.edge_id, c.offset_m] for c in m.committed], m.resets])
    return out


def record() -> dict:
    from runtime.mapmatch.hmm import MapMatcher

    out = {}
    for name, seeds in CASES:
        graph = load_graph(name)
        for seed in seeds:
            out[f"{name}/{seed}"] = matched(graph, MapMatcher, walk(graph, seed))
    return out


if __name__ == "__main__":
    with open(sys.argv[1], "w", encoding="utf-8") as f:
        json.dump(record(), f)
