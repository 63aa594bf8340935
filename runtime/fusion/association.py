"""Which tape (and which junction) an observation belongs to: the tracker's default association.

Tape. The camera gives the direction along which the LEFT color lies on the left, relative to the
phone (``alpha``); with the pose heading ``gamma`` that direction in the venue is
``theta_seen = gamma + alpha``. A candidate edge position (``VenueGraph.candidates`` within
``radius_m``) has ``theta_left = bearing`` (``+ pi`` on an edge whose colors are the venue's
swapped). The candidate is plausible when ``|wrap(theta_seen - theta_left)| < max_angle_rad``
(modulo pi when the color order was not resolved); among plausible ones the lowest
``distance / sigma_d + angle / sigma_a`` wins; a candidate whose foot is the end of its edge with
the pose more than ``BEYOND_END_M`` past that end is dropped (that tape ended behind the phone). When the pose's own heading is uncertain (after an
IMU gap) the window widens to 3 heading sigmas and ``sigma_a`` to one, and the search radius to
3 position sigmas. The map matcher (runtime.mapmatch) can replace this
through ``TrackingPipeline(tape_reference=...)``.

Junction. The crossing point seen at ``(fwd, right)`` from the phone is at
``p + fwd (cos g, sin g) + right (sin g, -cos g)``; it is identified with the nearest junction or
corner node within ``max_node_m`` when the second nearest is at least ``ambiguity_ratio`` times
farther, and when the seen branch directions match the tapes leaving that node.
"""

from __future__ import annotations

import math

from runtime.fusion.models import DIM, IG, wrap_angle
from runtime.fusion.colors import left_color_flipped
from runtime.values import JunctionObservation, Pose, TapeObservation
from runtime.venue.graph import TapePosition, VenueGraph

__all__ = ["NearestTape", "identify_junction"]

NODE_PROBE_M = 0.3  # [m] how far from a node its tapes' directions are read
BEYOND_END_M = 0.5  # [m] a pose this far past the end of a tape is not on it
STRAIGHT_RAD = math.radians(30.0)  # [rad] two tapes within this of a straight line do not make a corner


class NearestTape:
    """Nearest-tape association gated by distance and heading agreement.

    Args:
        graph: the venue graph.
        radius_m: search radius around the pose [m]; it grows to 3 position sigmas (at most
            ``max_radius_m``) when the pose is uncertain, e.g. after an IMU gap.
        max_angle_rad: largest disagreement between seen and candidate tape direction [rad].
        sigma_d_m, sigma_a_rad: scales of the cost terms [m], [rad].
    """

    def __init__(self, graph: VenueGraph, radius_m: float = 1.5, max_angle_rad: float = math.radians(35.0),
                 sigma_d_m: float = 0.3, sigma_a_rad: float = math.radians(10.0), max_radius_m: float = 10.0) -> None:
        self.graph = graph
        self.radius_m = radius_m
        self.max_radius_m = max_radius_m
        self.max_angle_rad = max_angle_rad
        self.sigma_d_m = sigma_d_m
        self.sigma_a_rad = sigma_a_rad

    def __call__(self, pose: Pose, vision: object | None) -> TapePosition | None:
        """The tape position the observation in ``vision.tape`` belongs to, or None."""
        tape: TapeObservation | None = getattr(vision, "tape", None)
        if tape is None or not tape.visible or not math.isfinite(tape.angle_rad):
            return None
        theta_seen = pose.heading_rad + tape.angle_rad
        full = len(pose.cov) == DIM * DIM  # a pose with the tracker's covariance
        sigma_g = math.sqrt(max(pose.cov[IG * DIM + IG], 0.0)) if full else 0.0  # heading sigma
        max_angle = min(max(self.max_angle_rad, 3.0 * sigma_g), math.pi)
        sigma_a = max(self.sigma_a_rad, sigma_g)
        radius = min(max(self.radius_m, 3.0 * pose.pos_sigma_m), self.max_radius_m) if full else self.radius_m
        best, best_cost = None, math.inf
        for cand in self.graph.candidates(pose.x_m, pose.y_m, radius):
            if _beyond_end_m_of(self.graph, cand, pose.x_m, pose.y_m) > BEYOND_END_M:
                continue  # the camera cannot see a tape that ended behind the phone
            theta = cand.bearing_rad + (math.pi if left_color_flipped(self.graph.venue, cand.edge_id) else 0.0)
            diff = abs(wrap_angle(theta_seen - theta))
            if not tape.order_resolved:
                diff = min(diff, math.pi - diff)
            if diff > max_angle:
                continue
            cost = cand.distance_m / self.sigma_d_m + diff / sigma_a
            if cost < best_cost:
                best, best_cost = cand, cost
        return best


def _beyond_end_m_of(graph: VenueGraph, cand: TapePosition, x_m: float, y_m: float) -> float:
    """How far past the end of its edge a point lies whose nearest tape position is ``cand`` [m]."""
    c, s = math.cos(cand.bearing_rad), math.sin(cand.bearing_rad)
    along = (x_m - cand.x_m) * c + (y_m - cand.y_m) * s
    if cand.offset_m <= 1e-9:
        return -along
    if cand.offset_m >= graph.length(cand.edge_id) - 1e-9:
        return along
    return 0.0


def _node_directions(graph: VenueGraph, node_id: str) -> list[float]:
    """Directions [rad] of the tapes leaving a node, measured just off it."""
    out = []
    for eid, at_end in graph.node_edges(node_id):
        if not at_end:
            out.append(graph.position(eid, NODE_PROBE_M).bearing_rad)
        else:
            length = graph.length(eid)
            out.append(graph.position(eid, max(length - NODE_PROBE_M, 0.0)).bearing_rad + math.pi)
    return out


def identify_junction(graph: VenueGraph, pose: Pose, obs: JunctionObservation, max_node_m: float = 1.0,
                      ambiguity_ratio: float = 2.0, max_branch_rad: float = math.radians(25.0)) -> tuple[float, float] | None:
    """The (x, y) of the junction/corner node the observation shows, or None when unsure.

    Besides being the unique node near the seen crossing point, the node must look like what was
    seen: at least two seen branches (one at a tape end) made absolute with the pose heading within
    ``max_branch_rad`` of tapes leaving the node, and the node must really turn or branch (two
    tapes continuing nearly straight through a "corner" node on a smooth bend are not a corner
    the camera can locate).
    """
    c, s = math.cos(pose.heading_rad), math.sin(pose.heading_rad)
    px = pose.x_m + obs.fwd_m * c + obs.right_m * s
    py = pose.y_m + obs.fwd_m * s - obs.right_m * c
    # every node within reach_m (all the two nearest can matter: beyond it the nearest is too far,
    # or the second too far to make the nearest ambiguous), by the graph's spatial index
    reach_m = max_node_m * max(1.0, ambiguity_ratio)
    dists = sorted((math.hypot(n.x_m - px, n.y_m - py), n.id, n.x_m, n.y_m)
                   for n in graph.nodes_near(px, py, reach_m) if n.kind in ("junction", "corner"))
    if not dists or dists[0][0] > max_node_m:
        return None
    if len(dists) > 1 and dists[1][0] < ambiguity_ratio * dists[0][0]:
        return None
    dirs = _node_directions(graph, dists[0][1])
    if not dirs or (len(dirs) == 2 and abs(wrap_angle(dirs[0] - dirs[1])) > math.pi - STRAIGHT_RAD):
        return None
    seen = [pose.heading_rad + a for a in obs.angles_rad]
    matched = sum(1 for a in seen if min(abs(wrap_angle(a - d)) for d in dirs) <= max_branch_rad)
    if matched < min(2, len(dirs)):  # a tape end (one tape) needs its one branch
        return None
    return dists[0][2], dists[0][3]
