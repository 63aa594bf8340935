"""``arianna route VENUE --from A --to B [--profile P]``: the route and the instructions that would be spoken.

A and B are node ids, POI ids or names (case-insensitive) or landmark ids. In a venue with
levels the route may take lifts, stairs, escalators and ramps as ``--profile`` allows
(:mod:`runtime.venue.levelroute`); a one-floor venue's route is the one-floor route, whatever
the profile.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from runtime.guidance.floors import level_route_instructions
from runtime.guidance.i18n import spoken_language
from runtime.guidance.wording import route_instructions
from runtime.venue.graph import VenueGraph
from runtime.venue.levelroute import PROFILE_HELP, PROFILES, ConnectorLeg, LevelRouter, check_profile
from runtime.venue.loader import find_venue, load_venue

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``arianna route``."""
    parser.add_argument("venue", metavar="VENUE", help="venue folder, its venue.yaml, or a bundled venue id")
    parser.add_argument("--from", dest="start", required=True, metavar="A",
                        help="start: node id, POI id or name, or landmark id")
    parser.add_argument("--to", dest="goal", required=True, metavar="B",
                        help="goal: node id, POI id or name, or landmark id")
    parser.add_argument("--needs", "--profile", dest="profile", default="shortest", metavar="P",
                        help=f"the person's needs between levels (--needs, as navigate and simulate call it), one of {', '.join(PROFILES)} ({PROFILE_HELP})")
    parser.add_argument("--lang", metavar="LANG",
                        help="language of the instructions: en or it (default: the venue's `language`)")
    parser.add_argument("--json", action="store_true", help="one JSON object per instruction, then a summary")


def run(args: argparse.Namespace) -> int:
    """Compute and print the route; returns the exit code."""
    check_profile(args.profile)
    venue = load_venue(find_venue(args.venue))
    lang = spoken_language(venue, args.lang, warn=lambda m: print(f"arianna: note: {m}", file=sys.stderr))
    if venue.levels:
        return _run_levels(args, venue, lang)
    graph = VenueGraph(venue)
    route = graph.route(args.start, args.goal)
    steps = route_instructions(graph, route, venue, goal_ref=args.goal, lang=lang)
    edges = [p.edge_id for p in route.pieces]
    if args.json:
        for i in steps:
            print(json.dumps({"at_m": round(i.at_m, 3), "spoken_at_m": round(i.spoken_at_m, 3), "kind": i.kind,
                              "text": i.text, "node": i.node_id,
                              "angle_deg": round(math.degrees(i.angle_rad), 1)}, ensure_ascii=False))
        print(json.dumps({"summary": True, "venue": venue.id, "from": args.start, "to": args.goal, "lang": lang,
                          "length_m": round(route.length_m, 3), "nodes": list(route.nodes), "edges": edges,
                          "turns": [{"node": t.node_id, "at_m": round(t.at_m, 3),
                                     "angle_deg": round(math.degrees(t.angle_rad), 1)} for t in route.turns]},
                         ensure_ascii=False))
        return 0
    print(f"route in {venue.name} from {args.start} to {args.goal}: {route.length_m:.1f} m")
    print(f"  nodes: {' -> '.join(route.nodes) or '(none: start and goal on one tape)'}")
    pieces = [f"{p.edge_id}{'' if p.forward else ' (reversed)'} {p.length_m:.1f} m" for p in route.pieces]
    print(f"  edges: {' -> '.join(pieces)}")
    print("  instructions (the distance along the route where each is said):")
    for i in sorted(steps, key=lambda s: s.spoken_at_m):  # stable: the order of equal places is kept
        print(f"    {i.spoken_at_m:6.1f} m  {i.text}")
    return 0


def _run_levels(args: argparse.Namespace, venue, lang: str) -> int:
    router = LevelRouter(venue)
    route = router.route(args.start, args.goal, args.profile)
    steps = level_route_instructions(router, route, goal_ref=args.goal, lang=lang)
    names = {lv.id: lv.name for lv in venue.levels}
    if args.json:
        for i in steps:
            print(json.dumps({"at_m": round(i.at_m, 3), "spoken_at_m": round(i.spoken_at_m, 3), "kind": i.kind,
                              "text": i.text, "node": i.node_id,
                              "angle_deg": round(math.degrees(i.angle_rad), 1)}, ensure_ascii=False))
        legs = []
        for leg in route.legs:
            if isinstance(leg, ConnectorLeg):
                legs.append({"connector": leg.connector.id, "kind": leg.connector.kind, "enter": leg.enter,
                             "leave": leg.leave, "from_level": leg.from_level, "to_level": leg.to_level,
                             "at_m": round(leg.at_m, 3), "cost_s": round(leg.cost_s, 1)})
            else:
                legs.append({"level": leg.level, "length_m": round(leg.route.length_m, 3),
                             "nodes": list(leg.route.nodes), "edges": [p.edge_id for p in leg.route.pieces]})
        print(json.dumps({"summary": True, "venue": venue.id, "from": args.start, "to": args.goal, "lang": lang,
                          "profile": route.profile, "length_m": round(route.length_m, 3),
                          "cost_s": round(route.cost_s, 1),
                          "connectors": [leg.connector.id for leg in route.connectors], "legs": legs},
                         ensure_ascii=False))
        return 0
    taken = ", ".join(f"{leg.connector.kind} {leg.connector.id!r}" for leg in route.connectors) or "none"
    print(f"route in {venue.name} from {args.start} to {args.goal} (profile {route.profile}): "
          f"{route.length_m:.1f} m of tape, about {route.cost_s:.0f} s; connectors: {taken}")
    for leg in route.legs:
        if isinstance(leg, ConnectorLeg):
            print(f"  {leg.connector.kind} {leg.connector.id}: {leg.enter} (level {leg.from_level}, "
                  f"{names[leg.from_level]}) -> {leg.leave} (level {leg.to_level}, {names[leg.to_level]}), "
                  f"about {leg.cost_s:.0f} s")
        else:
            pieces = [f"{p.edge_id}{'' if p.forward else ' (reversed)'} {p.length_m:.1f} m" for p in leg.route.pieces]
            print(f"  level {leg.level} ({names[leg.level]}): {' -> '.join(pieces) or '(no tape)'}")
    print("  instructions (the distance along the route where each is said):")
    for i in sorted(steps, key=lambda s: s.spoken_at_m):  # stable: the order of equal places is kept
        print(f"    {i.spoken_at_m:6.1f} m  {i.text}")
    return 0
