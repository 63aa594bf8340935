"""Levels of a venue with several floors: the view of one level, and where each element is.

A venue without ``levels`` is one plane and everything here hands it back unchanged, so the
one-floor runtime (vision, PDR, fusion, map matching, guidance, the simulator) works on a
level's view exactly as it works on a one-floor venue: :func:`on_level` keeps the level's nodes,
the tapes between them, its markers and POIs, in venue order, and the same ``lines`` and
``source`` (problems found in a view point at the right lines of the file).
"""

from __future__ import annotations

import dataclasses
from runtime.venue.model import Connector, Level, Venue

__all__ = ["on_level", "level_of_node", "edge_level", "levels_by_ordinal", "connector_levels",
           "connector_ends", "level_phrase"]


def on_level(venue: Venue, level_id: str) -> Venue:
    """The venue as seen on one level (the venue itself when it has no levels).

    Raises:
        KeyError: the venue has levels and none is called ``level_id``.
    """
    if not venue.levels:
        return venue
    return _view(venue, level_id)


def _view(venue: Venue, level_id: str) -> Venue:
    venue.level(level_id)  # KeyError for an unknown level
    nodes = tuple(n for n in venue.nodes if n.level == level_id)
    ids = {n.id for n in nodes}
    edges = tuple(e for e in venue.edges if e.from_node in ids)
    return dataclasses.replace(
        venue, nodes=nodes, edges=edges,
        landmarks=tuple(m for m in venue.landmarks if m.level == level_id),
        pois=tuple(p for p in venue.pois if p.level == level_id),
        levels=(), connectors=(), lines=venue.lines)


def level_of_node(venue: Venue, node_id: str) -> str:
    """The level id of a node ("" in a one-floor venue or for an unknown node)."""
    try:
        return venue.node(node_id).level
    except KeyError:
        return ""


def edge_level(venue: Venue, edge_id: str) -> str:
    """The level of a tape (that of its from-node)."""
    try:
        return level_of_node(venue, venue.edge(edge_id).from_node)
    except KeyError:
        return ""


def levels_by_ordinal(venue: Venue) -> tuple[Level, ...]:
    """The levels from the lowest up."""
    return tuple(sorted(venue.levels, key=lambda lv: lv.ordinal))


def connector_levels(venue: Venue, c: Connector) -> tuple[str, ...]:
    """The level of each of a connector's nodes, in its order."""
    return tuple(level_of_node(venue, n) for n in c.nodes)


def connector_ends(c: Connector) -> list[tuple[str, str]]:
    """The (enter, leave) node pairs a connector can be taken by: a lift between any two stops,
    stairs and ramps both ways unless one-way, an escalator from->to only."""
    if c.kind == "lift":
        return [(a, b) for a in c.nodes for b in c.nodes if a != b]
    a, b = c.nodes[0], c.nodes[-1]
    return [(a, b), (b, a)] if c.bidirectional else [(a, b)]


def level_phrase(level: Level, lang: str = "en") -> str:
    """How a level is named in speech: "level 1, First floor" (the name alone when it already
    holds the button label, e.g. "Level 1"); in ``lang`` ("livello 1, First floor": the level's
    name is the venue's text)."""
    from runtime.guidance.i18n import tr  # (the catalogues: a leaf module, nothing of the guidance)

    label = level.button_label
    if label.casefold() in level.name.casefold().split():
        return level.name
    return tr(lang).gettext("level {button}, {name}").format(button=label, name=level.name)
