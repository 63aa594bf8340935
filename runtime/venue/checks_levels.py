"""Validation rules of a venue with several levels (called by :func:`validate.validate_venue`).

Levels: ids and spoken names present, ordinals unique, heights finite and rising with the
ordinal. Every node, marker and free-standing POI names its level; a tape joins two nodes of one
level (a way between levels is a connector). Connectors: a known kind; their nodes exist, lie
on the levels they join (a lift: one stop per level, at least two; stairs, escalators and ramps:
two different levels) and are tape ends; stairs say their steps, handrail sides and door sides
are known words. Every level can be reached from every other through tapes and connectors
(:func:`_reach`). The geometric rules of :mod:`checks_geometry` (crossings, markers and POIs
off the tape) run on each level's view alone, since tapes of two floors do not meet; the graph
rules (disconnected parts, one-way traps) run on the whole venue with the connectors as edges.
Markers stay unique across the whole venue (so also per level): the existing marker rules.
"""

from __future__ import annotations

import math

import networkx as nx

from runtime.venue import checks_geometry as G
from runtime.venue.levels import connector_ends, on_level
from runtime.venue.model import CONNECTOR_KINDS, DOOR_SIDES, HANDRAIL_SIDES, Connector
from runtime.venue.validate import ID_PATTERN, Checker

__all__ = ["run", "MAX_STEP_RISE_M"]

MAX_STEP_RISE_M = 0.25  # [m] steps higher than this (height difference / steps) are likely a typo
MIN_STEP_RISE_M = 0.05  # [m] ... and lower than this (a flight of 3 m in 60+ steps): a typo spoken as a count


def run(c: Checker) -> None:
    """Every level rule, then the geometric rules per level and the graph rules on the whole venue."""
    v = c.venue
    if v.connectors and not v.levels:
        c.error("connectors", v.connectors[0], "", "connectors join levels, but the venue declares no `levels`; "
                "add a `levels:` list (id, name, ordinal) or remove the connectors", "no-levels")
        G.run(c)
        return
    levels = _levels(c)
    _placed(c, levels)
    _connectors(c, levels)
    lines = G._usable_lines(c)
    for lid in levels:
        view = on_level(v, lid)
        sub = Checker(view, c.broken)
        level_lines = {k: item for k, item in lines.items() if item[0].from_node in {n.id for n in view.nodes}}
        G._crossings(sub, level_lines)
        G._off_tape(sub, level_lines)
        c.problems.extend(sub.problems)
    _graph(c, lines)
    _reach(c, levels)


def _levels(c: Checker) -> dict[str, object]:
    out: dict = {}
    ordinals: dict[int, str] = {}
    for lv in c.venue.levels:
        if not ID_PATTERN.match(lv.id):
            c.error("levels", lv, "id", f"level id {lv.id!r} must be 1-64 letters, digits, '-' or '_'", "bad-id")
        if lv.id in out:
            c.error("levels", lv, "id", f"level id {lv.id!r} is used twice; give each level its own id",
                    "duplicate-id")
            continue
        out[lv.id] = lv
        if not lv.name.strip():
            c.error("levels", lv, "name", f"level {lv.id!r} needs a `name` users will hear (\"first floor\")",
                    "missing-field")
        if lv.ordinal in ordinals:
            c.error("levels", lv, "ordinal", f"ordinal {lv.ordinal} is also level {ordinals[lv.ordinal]!r}'s; "
                    "each level has its own (0 ground floor, 1 above, -1 below)", "duplicate-ordinal")
        else:
            ordinals[lv.ordinal] = lv.id
        if not math.isfinite(lv.height_m) or abs(lv.height_m) > 1000.0:
            c.error("levels", lv, "height_m", f"`height_m` is {lv.height_m}; give the floor's height above "
                    "the ground floor in metres", "out-of-range")
    ranked = sorted(out.values(), key=lambda lv: lv.ordinal)
    for lo, hi in zip(ranked, ranked[1:]):
        if math.isfinite(lo.height_m) and math.isfinite(hi.height_m) and hi.height_m <= lo.height_m:
            c.warn("levels", hi, "height_m", f"level {hi.id!r} (ordinal {hi.ordinal}) is not higher than "
                   f"level {lo.id!r} (ordinal {lo.ordinal}): {hi.height_m:g} m <= {lo.height_m:g} m; the "
                   "barometer cannot tell them apart", "level-height")
    return out


def _placed(c: Checker, levels: dict) -> None:
    """Every node, marker and free-standing POI on a declared level; tapes on one level."""
    known = ", ".join(levels) or "none"
    for section, els in (("nodes", c.venue.nodes), ("landmarks", c.venue.landmarks), ("pois", c.venue.pois)):
        for el in els:
            if not el.level:
                if section == "pois" and el.edge:
                    continue  # its edge's level (the loader filled it when the edge exists)
                c.error(section, el, "", f"{section[:-1] if section != 'pois' else 'POI'} {el.id!r} has no "
                        f"`level`; in a venue with levels every one names its level (levels: {known})",
                        "missing-level")
            elif el.level not in levels:
                c.error(section, el, "level", f"level {el.level!r} is not declared (levels: {known})", "unknown-ref")
    nodes = {n.id: n for n in c.venue.nodes}
    for p in c.venue.pois:
        if p.edge and p.edge in {e.id for e in c.venue.edges}:
            e = c.venue.edge(p.edge)
            if e.from_node in nodes and p.level != nodes[e.from_node].level:
                c.error("pois", p, "level", f"POI {p.id!r} says level {p.level!r}, but its edge {p.edge!r} is on "
                        f"level {nodes[e.from_node].level!r}; remove `level` (it follows the edge)", "level-mismatch")
    for e in c.venue.edges:
        a, b = nodes.get(e.from_node), nodes.get(e.to_node)
        if a is not None and b is not None and a.level != b.level and a.level in levels and b.level in levels:
            c.error("edges", e, "to", f"tape {e.id!r} joins level {a.level!r} ({a.id}) and level {b.level!r} "
                    f"({b.id}); a tape lies on one floor: end it at a connector (lift, stairs, escalator, ramp) "
                    "and add the connector", "tape-between-levels")


def _connectors(c: Checker, levels: dict) -> None:
    nodes = {n.id: n for n in c.venue.nodes}
    taped = {e.from_node for e in c.venue.edges} | {e.to_node for e in c.venue.edges}
    for k in c.venue.connectors:
        if not c.choice("connectors", k, "kind", k.kind, CONNECTOR_KINDS, "connector kind"):
            continue
        field = "stops" if k.kind == "lift" else "from"
        ends = [nodes.get(n) for n in k.nodes]
        for nid, n in zip(k.nodes, ends):
            if n is None:
                c.error("connectors", k, field, f"{k.kind} {k.id!r} names node {nid!r}, which does not exist; "
                        "add the node (on its level, at the end of a tape) or fix the id", "unknown-ref")
            elif nid not in taped:
                c.error("connectors", k, field, f"no tape reaches node {nid!r} of {k.kind} {k.id!r}; tape ends at "
                        "a connector: lay a tape to it", "connector-without-tape")
            elif n.kind != "end":
                c.warn("nodes", n, "kind", f"node {nid!r} is where {k.kind} {k.id!r} starts, but its kind is "
                       f"{n.kind!r}; the tape ends at a connector: make it `kind: end`", "connector-not-end")
        on = [n.level for n in ends if n is not None]
        if k.kind == "lift":
            if len(k.nodes) < 2:
                c.error("connectors", k, "stops", f"lift {k.id!r} has {len(k.nodes)} stop; a lift joins at least two "
                        "levels: list one door node per level", "lift-stops")
            for lv in {x for x in on if on.count(x) > 1}:
                c.error("connectors", k, "stops", f"lift {k.id!r} has two stops on level {lv!r}; list one door "
                        "node per level", "lift-stops")
            if k.door not in DOOR_SIDES:
                c.choice("connectors", k, "door", k.door, DOOR_SIDES, "door side")
            if not (math.isfinite(k.wait_s) and 0.0 <= k.wait_s <= 600.0):
                c.error("connectors", k, "wait_s", f"`wait_s` is {k.wait_s:g}; give the usual wait in seconds "
                        "(0-600)", "out-of-range")
            if not k.call.strip():
                c.warn("connectors", k, "call", f"lift {k.id!r} has no `call` text; say where the call button is "
                       "(\"The call button is to the right of the door, at waist height\")", "no-description")
        else:
            if len(on) == 2 and on[0] == on[1]:
                c.error("connectors", k, "to", f"{k.kind} {k.id!r} starts and ends on level {on[0]!r}; a "
                        "connector joins two levels (a way on one level is a tape)", "connector-one-level")
            if k.handrail and k.handrail not in HANDRAIL_SIDES:
                c.choice("connectors", k, "handrail", k.handrail, HANDRAIL_SIDES, "handrail side")
            if k.kind == "stairs":
                _stairs(c, k, ends)
            if k.kind == "escalator" and k.bidirectional:
                c.error("connectors", k, "bidirectional", f"escalator {k.id!r} runs one way: from its `from` node "
                        "to its `to` node; remove `bidirectional: true` (add a second escalator for the other way)",
                        "escalator-two-way")
        if not (math.isfinite(k.length_m) and 0.0 <= k.length_m <= 1000.0):
            c.error("connectors", k, "length_m", f"`length_m` is {k.length_m:g}; give metres (0-1000)", "out-of-range")


def _stairs(c: Checker, k: Connector, ends: list) -> None:
    if k.steps < 0:
        c.error("connectors", k, "steps", f"`steps` is {k.steps}; give the number of steps", "out-of-range")
    elif k.steps == 0:
        c.warn("connectors", k, "steps", f"stairs {k.id!r} have no `steps`; people count the steps: say how many",
               "no-steps")
    if not k.handrail:
        c.warn("connectors", k, "handrail", f"stairs {k.id!r} do not say where the handrail is (`handrail: left`, "
               "`right`, `both` or `none`, walking from `from` to `to`)", "no-handrail")
    if k.steps > 0 and all(n is not None for n in ends):
        try:
            rise = abs(c.venue.level(ends[1].level).height_m - c.venue.level(ends[0].level).height_m)
        except KeyError:
            return
        if math.isfinite(rise) and rise > 0 and rise / k.steps > MAX_STEP_RISE_M:
            c.warn("connectors", k, "steps", f"{k.steps} steps for a rise of {rise:g} m is {rise / k.steps:.2f} m "
                   f"a step (more than {MAX_STEP_RISE_M} m); check `steps` or the levels' `height_m`", "step-rise")
        elif math.isfinite(rise) and rise > 0 and rise / k.steps < MIN_STEP_RISE_M:
            c.warn("connectors", k, "steps", f"{k.steps} steps for a rise of {rise:g} m is {rise / k.steps * 1000:.1f} mm "
                   f"a step (less than {MIN_STEP_RISE_M * 1000:.0f} mm); check `steps` or the levels' `height_m`",
                   "step-rise")


def _graph(c: Checker, lines: dict) -> None:
    """The whole-venue graph rules with each connector as edges between its nodes."""
    nodes = {n.id for n in c.venue.nodes}
    extra = []
    for k in c.venue.connectors:
        if k.kind in CONNECTOR_KINDS and all(n in nodes for n in k.nodes):
            extra.extend(connector_ends(k))
    G._graph(c, lines, extra)


def _reach(c: Checker, levels: dict) -> None:
    """Every level reachable from every other (levels joined by connectors whose nodes exist)."""
    if len(levels) < 2:
        return
    g = nx.DiGraph()
    g.add_nodes_from(levels)
    nodes = {n.id: n for n in c.venue.nodes}
    for k in c.venue.connectors:
        if k.kind not in CONNECTOR_KINDS:
            continue
        for a, b in connector_ends(k):
            if a in nodes and b in nodes and nodes[a].level in levels and nodes[b].level in levels:
                g.add_edge(nodes[a].level, nodes[b].level)
    ranked = sorted(levels.values(), key=lambda lv: lv.ordinal)
    base = ranked[0].id
    for lv in ranked[1:]:
        if not nx.has_path(g, base, lv.id):
            c.error("levels", lv, "", f"level {lv.id!r} ({lv.name}) cannot be reached from level {base!r}: no "
                    "connector leads to it; add a lift, stairs, escalator or ramp", "level-unreachable")
        elif not nx.has_path(g, lv.id, base):
            c.error("levels", lv, "", f"from level {lv.id!r} ({lv.name}) there is no way back to level {base!r} "
                    "(only one-way connectors lead there); add a way back", "level-unreachable")
