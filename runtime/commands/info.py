"""``arianna info VENUE``: counts, total tape length, bounding box and destinations of a venue."""

from __future__ import annotations

import argparse
import json
import math

from runtime.venue.graph import VenueGraph
from runtime.venue.loader import find_venue, load_venue

__all__ = ["add_arguments", "run", "summary"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``arianna info``."""
    parser.add_argument("venue", metavar="VENUE", help="venue folder, its venue.yaml, or a bundled venue id")
    parser.add_argument("--json", action="store_true", help="one JSON object per destination, then a summary")


def summary(graph: VenueGraph) -> dict:
    """The venue's figures as plain data."""
    v = graph.venue
    xs = [n.x_m for n in v.nodes] + [x for e in v.edges for x, _ in e.points]
    ys = [n.y_m for n in v.nodes] + [y for e in v.edges for _, y in e.points]
    bbox = [min(xs), min(ys), max(xs), max(ys)] if xs else [math.nan] * 4
    return {
        "summary": True, "venue": v.id, "name": v.name,
        "nodes": len(v.nodes), "edges": len(v.edges), "landmarks": len(v.landmarks),
        "aruco": sum(lm.kind == "aruco" for lm in v.landmarks), "qr": sum(lm.kind == "qr" for lm in v.landmarks),
        "pois": len(v.pois), "destinations": len(v.destinations),
        "tape_length_m": round(graph.total_length_m, 3), "bbox_m": [round(b, 3) for b in bbox],
        "one_way_edges": sum(not e.bidirectional for e in v.edges),
        "environments": sorted({e.environment for e in v.edges}),
        "geo": None if v.geo is None else {"lat_deg": v.geo.lat_deg, "lon_deg": v.geo.lon_deg,
                                           "bearing_deg": v.geo.bearing_deg},
    }


def run(args: argparse.Namespace) -> int:
    """Print the venue's figures; returns the exit code."""
    graph = VenueGraph(load_venue(find_venue(args.venue)))
    s = summary(graph)
    v = graph.venue
    if v.levels:  # (a one-floor venue's summary stays as it was)
        s["levels"] = [{"id": lv.id, "name": lv.name, "ordinal": lv.ordinal, "height_m": lv.height_m} for lv in v.levels]
        s["connectors"] = [{"id": k.id, "kind": k.kind, "nodes": list(k.nodes)} for k in v.connectors]
    dests = graph.venue.destinations
    if args.json:
        for p in dests:
            print(json.dumps({"destination": p.id, "name": p.name, "x_m": p.x_m, "y_m": p.y_m,
                              "category": p.category}, ensure_ascii=False))
        print(json.dumps(s, ensure_ascii=False))
        return 0
    x0, y0, x1, y1 = s["bbox_m"]
    print(f"{s['name']} ({s['venue']})")
    print(f"  nodes {s['nodes']}, edges {s['edges']} ({s['one_way_edges']} one-way), landmarks "
          f"{s['landmarks']} ({s['aruco']} ArUco, {s['qr']} QR), points of interest {s['pois']}")
    print(f"  tape {s['tape_length_m']:.1f} m ({', '.join(s['environments']) or 'none'})")
    print(f"  bounding box x {x0:.1f} .. {x1:.1f} m, y {y0:.1f} .. {y1:.1f} m "
          f"({x1 - x0:.1f} x {y1 - y0:.1f} m)")
    for lv in sorted(graph.venue.levels, key=lambda lv: lv.ordinal):
        n = sum(node.level == lv.id for node in graph.venue.nodes)
        print(f"  level {lv.id}: {lv.name} (ordinal {lv.ordinal}, {lv.height_m:g} m), {n} nodes")
    for k in graph.venue.connectors:
        print(f"  {k.kind} {k.id}: " + " <-> ".join(f"{n} (level {graph.venue.node(n).level})" for n in k.nodes)
              + (f", {k.steps} steps" if k.steps else "") + ("" if k.bidirectional else ", one way"))
    if s["geo"]:
        g = s["geo"]
        print(f"  origin at {g['lat_deg']:.6f} N, {g['lon_deg']:.6f} E, +y bearing {g['bearing_deg']:g} deg")
    print(f"  destinations ({len(dests)}):")
    for p in dests:
        print(f"    {p.id}: {p.name}" + (f" [{p.category}]" if p.category else ""))
    return 0
