"""Which way along an edge the camera's tape angle points: the venue's LEFT color on the left.

Walking an edge from->to, its ``left`` color (``Venue.edge_colors``) lies on the left. The camera
reports the direction along which the venue's default left color (``venue.tape.left_color``) is
on the left; on an edge whose colors are the defaults swapped, that is to->from.
"""

from __future__ import annotations

from runtime.venue.model import Venue

__all__ = ["left_color_flipped"]


def left_color_flipped(venue: Venue | None, edge_id: str) -> bool:
    """True when walking ``edge_id`` from->to puts the venue's RIGHT tape color on the left."""
    if venue is None:
        return False
    try:
        edge = venue.edge(edge_id)
    except KeyError:
        return False
    left, right = venue.edge_colors(edge)
    return (left, right) == (venue.tape.right_color, venue.tape.left_color) and left != right
