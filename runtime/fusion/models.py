"""Motion and measurement models of the tracker, as pure functions with analytic Jacobians.

State (paper eq. 1): ``X = [x, y, s, gamma, beta]`` -- position [m] in the venue frame, the
displacement of the last step [m], the walking heading [rad, CCW from +x] and the Weinberg
coefficient [m]. Index constants: ``IX, IY, IS, IG, IB``.

Motion
------
The filter predicts at two kinds of events instead of at every IMU sample (the PDR stage integrates
the gyro in between, so a prediction costs the same whatever the IMU rate):

*Heading* (at camera frames and before any update), input ``dg = integral of u1 dt`` [rad]::

    gamma' = gamma + dg,          F = I

*Step* (at each detected step), inputs ``dg`` (the not yet applied heading change), ``u2`` (the
Weinberg input) and ``turn`` (the whole heading change during this step, known from the gyro)::

    gamma' = gamma + dg
    s'     = beta u2
    phi    = gamma' - turn / 2                 (mid-step direction)
    x'     = x + beta u2 cos(phi),   y' = y + beta u2 sin(phi),   beta' = beta

    F = d f / d X = | 1 0 0  -beta u2 sin(phi)  u2 cos(phi) |
                    | 0 1 0   beta u2 cos(phi)  u2 sin(phi) |
                    | 0 0 0   0                 u2          |
                    | 0 0 0   1                 0           |
                    | 0 0 0   0                 1           |

Unlike the paper's ``x(k+1) = x(k) + s(k) cos(gamma(k)) T`` this moves the position by the step
just detected (no one-step lag); ``s`` still carries the displacement, which optical flow observes.
Step-length noise ``w_s`` moves ``s``, ``x`` and ``y`` together and heading noise ``w_g`` rotates
the step, so ``Q = G diag(sigma_s^2, sigma_g^2) G^T + diag(q_xy, q_xy, 0, 0, q_beta)`` with
``G = [[cos phi, -s' sin phi], [sin phi, s' cos phi], [1, 0], [0, 1], [0, 0]]``.

*Stop* (the activity classifier says "still"): ``s' = 0`` (paper V-C), ``F = I`` with ``F[s, s] = 0``.

Measurements (``z = h(X) + v``)
-------------------------------
Between two step events the position state stays where the last step put it, while the phone
walks on. Measurements of *where the phone is* (cross-track, marker, junction) therefore look at
the *lead point*, ``l = k s`` further along the heading, with ``k`` the elapsed fraction of the
step period (from the tracker, 0 at a step event and while standing)::

    p(X, l) = (x + l cos(gamma), y + l sin(gamma))
    dp/dX   = [[1, 0, 0, -l sin(gamma), 0], [0, 1, 0, l cos(gamma), 0]]

``l`` enters as a known input (evaluated with the current ``s``), not through ``s``: otherwise every
cross-track residual on a bend would leak into ``s`` and, through their correlation, into ``beta``.

* heading: ``h = gamma``, ``H = e_g`` (residual wrapped to (-pi, pi]);
* step displacement (optical flow summed over the step): ``h = s``, ``H = e_s`` -- the paper's
  ``|v| = s / T`` with both sides multiplied by the step period;
* position (marker or identified junction without geometry): ``h = p(X, l)``;
* pose (marker fix): ``h = (p(X, l), gamma)``;
* tape cross-track: for a tape through ``(px, py)`` with the direction ``theta`` along which the
  left color is on the left, the signed distance of the phone, + left of ``theta``, is
  ``c = -(p_x - px) sin(theta) + (p_y - py) cos(theta)``; the camera reports the tape *to the right*
  as positive, which is ``+c`` walking along ``theta`` and ``-c`` walking against it, so
  ``h = sign * c`` with ``sign = sign(cos(alpha))`` from the measured relative tape angle ``alpha``;
  ``H = sign * [-sin(theta), cos(theta)] dp/dX``;
* junction seen at floor offset ``(f, r)`` (forward, right of the phone) from a node at ``(nx, ny)``:
  ``h = (p_x + f cos(gamma) + r sin(gamma), p_y + f sin(gamma) - r cos(gamma))``,
  ``H = dp/dX + [[0, 0, 0, -f sin(gamma) + r cos(gamma), 0], [0, 0, 0, f cos(gamma) + r sin(gamma), 0]]``.

Every Jacobian is checked against central finite differences in ``tests/runtime/fusion``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "IX", "IY", "IS", "IG", "IB", "DIM",
    "wrap_angle",
    "heading_motion", "step_motion", "step_noise", "stop_motion",
    "h_heading", "H_heading", "h_step", "H_step", "h_position", "H_position", "h_pose", "H_pose",
    "h_cross_track", "H_cross_track", "cross_track", "cross_track_row", "HEADING_ROW", "STEP_ROW", "h_junction", "H_junction", "lead_point", "H_lead",
]

IX, IY, IS, IG, IB = 0, 1, 2, 3, 4
DIM = 5


def wrap_angle(a: float | np.ndarray) -> float | np.ndarray:
    """Angle(s) wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


# --------------------------------------------------------------------------- motion


def heading_motion(x: np.ndarray, dg_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """Heading-only prediction: ``(f(x), F)``."""
    out = x.copy()
    out[IG] = x[IG] + dg_rad
    return out, np.eye(DIM)


def step_motion(x: np.ndarray, dg_rad: float, u2: float, turn_rad: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Step prediction: ``(f(x), F)`` (see the module docstring)."""
    g = x[IG] + dg_rad
    beta = x[IB]
    phi = g - 0.5 * turn_rad
    c, s = math.cos(phi), math.sin(phi)
    d = beta * u2
    out = np.array([x[IX] + d * c, x[IY] + d * s, d, g, beta])
    F = np.array([
        [1.0, 0.0, 0.0, -d * s, u2 * c],
        [0.0, 1.0, 0.0, d * c, u2 * s],
        [0.0, 0.0, 0.0, 0.0, u2],
        [0.0, 0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 1.0],
    ])
    return out, F


def blind_drift_noise(x_next: np.ndarray, blind_m: float, frac: float) -> np.ndarray:
    """Extra along-track variance of a step walked with nothing measuring the distance.

    An along-track error growing linearly with the blind distance ``D`` (sigma = ``frac * D``)
    needs the variance increment ``frac^2 ((D + s)^2 - D^2)`` for a step of length ``s``, along
    the step's heading; returned as the (DIM, DIM) addition to the step's ``Q``.
    """
    s = max(float(x_next[IS]), 0.0)
    inc = frac * frac * ((blind_m + s) ** 2 - blind_m * blind_m)
    c, sn = math.cos(x_next[IG]), math.sin(x_next[IG])
    Q = np.zeros((DIM, DIM))
    Q[IX, IX], Q[IX, IY], Q[IY, IX], Q[IY, IY] = inc * c * c, inc * c * sn, inc * c * sn, inc * sn * sn
    return Q


def step_noise(x_next: np.ndarray, turn_rad: float, sigma_s_m: float, sigma_g_rad: float,
               q_xy_m2: float, q_beta_m2: float) -> np.ndarray:
    """Process noise ``Q`` of one step, evaluated at the predicted state."""
    phi = x_next[IG] - 0.5 * turn_rad
    c, s = math.cos(phi), math.sin(phi)
    d = x_next[IS]
    G = np.array([[c, -d * s], [s, d * c], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    Q = G @ np.diag([sigma_s_m**2, sigma_g_rad**2]) @ G.T
    Q[IX, IX] += q_xy_m2
    Q[IY, IY] += q_xy_m2
    Q[IB, IB] += q_beta_m2
    return Q


def stop_motion(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Standing still: the step displacement becomes 0."""
    out = x.copy()
    out[IS] = 0.0
    F = np.eye(DIM)
    F[IS, IS] = 0.0
    return out, F


# --------------------------------------------------------------------------- measurements


HEADING_ROW = (0.0, 0.0, 0.0, 1.0, 0.0)  # [-] the row of H_heading
STEP_ROW = (0.0, 0.0, 1.0, 0.0, 0.0)  # [-] the row of H_step


def h_heading(x: np.ndarray) -> np.ndarray:
    """Heading [rad]."""
    return np.array([x[IG]])


def H_heading(x: np.ndarray) -> np.ndarray:
    """Jacobian of :func:`h_heading`."""
    H = np.zeros((1, DIM))
    H[0, IG] = 1.0
    return H


def h_step(x: np.ndarray) -> np.ndarray:
    """Displacement of the last step [m]."""
    return np.array([x[IS]])


def H_step(x: np.ndarray) -> np.ndarray:
    """Jacobian of :func:`h_step`."""
    H = np.zeros((1, DIM))
    H[0, IS] = 1.0
    return H


def lead_point(x: np.ndarray, lead_m: float = 0.0) -> np.ndarray:
    """Where the phone is ``lead_m`` metres along the heading past the last step position [m]."""
    return np.array([x[IX] + lead_m * math.cos(x[IG]), x[IY] + lead_m * math.sin(x[IG])])


def H_lead(x: np.ndarray, lead_m: float = 0.0) -> np.ndarray:
    """Jacobian (2, 5) of :func:`lead_point` (``lead_m`` is an input, not a state)."""
    c, s = math.cos(x[IG]), math.sin(x[IG])
    return np.array([
        [1.0, 0.0, 0.0, -lead_m * s, 0.0],
        [0.0, 1.0, 0.0, lead_m * c, 0.0],
    ])


def h_position(x: np.ndarray, lead_m: float = 0.0) -> np.ndarray:
    """Position (x, y) [m], ``lead_m`` along the heading past the last step position."""
    return lead_point(x, lead_m)


def H_position(x: np.ndarray, lead_m: float = 0.0) -> np.ndarray:
    """Jacobian of :func:`h_position`."""
    return H_lead(x, lead_m)


def h_pose(x: np.ndarray, lead_m: float = 0.0) -> np.ndarray:
    """Position and heading (x, y, gamma)."""
    p = lead_point(x, lead_m)
    return np.array([p[0], p[1], x[IG]])


def H_pose(x: np.ndarray, lead_m: float = 0.0) -> np.ndarray:
    """Jacobian of :func:`h_pose`."""
    H = np.zeros((3, DIM))
    H[:2] = H_lead(x, lead_m)
    H[2, IG] = 1.0
    return H


def cross_track(x, px_m: float, py_m: float, theta_rad: float, sign: float, lead_m: float = 0.0) -> float:
    """:func:`h_cross_track` as a float (``x`` an array or its ``tolist()``)."""
    g = x[IG]
    lx, ly = x[IX] + lead_m * math.cos(g), x[IY] + lead_m * math.sin(g)  # lead_point, as scalars
    c = -(lx - px_m) * math.sin(theta_rad) + (ly - py_m) * math.cos(theta_rad)
    return sign * c


def h_cross_track(x: np.ndarray, px_m: float, py_m: float, theta_rad: float, sign: float, lead_m: float = 0.0) -> np.ndarray:
    """Camera-frame lateral offset of the tape [m] (+ tape to the right)."""
    return np.array([cross_track(x, px_m, py_m, theta_rad, sign, lead_m)])


def cross_track_row(x, px_m: float, py_m: float, theta_rad: float, sign: float, lead_m: float = 0.0) -> list[float]:
    """The row of :func:`H_cross_track` as floats (``x`` an array or its ``tolist()``)."""
    nx, ny = -sign * math.sin(theta_rad), sign * math.cos(theta_rad)
    g = x[IG]
    return [nx, ny, 0.0, lead_m * (ny * math.cos(g) - nx * math.sin(g)), 0.0]


def H_cross_track(x: np.ndarray, px_m: float, py_m: float, theta_rad: float, sign: float, lead_m: float = 0.0) -> np.ndarray:
    """Jacobian of :func:`h_cross_track`: ``sign * n^T dp/dX`` with ``n = (-sin theta, cos theta)``.

    Written out (one small array instead of two and a product: it runs at every tape update).
    """
    return np.array([cross_track_row(x, px_m, py_m, theta_rad, sign, lead_m)])


def h_junction(x: np.ndarray, fwd_m: float, right_m: float, lead_m: float = 0.0) -> np.ndarray:
    """Venue position of a floor point seen ``fwd_m`` ahead and ``right_m`` right of the phone."""
    c, s = math.cos(x[IG]), math.sin(x[IG])
    p = lead_point(x, lead_m)
    return np.array([p[0] + fwd_m * c + right_m * s, p[1] + fwd_m * s - right_m * c])


def H_junction(x: np.ndarray, fwd_m: float, right_m: float, lead_m: float = 0.0) -> np.ndarray:
    """Jacobian of :func:`h_junction`."""
    c, s = math.cos(x[IG]), math.sin(x[IG])
    H = H_lead(x, lead_m)
    H[0, IG] += -fwd_m * s + right_m * c
    H[1, IG] += fwd_m * c + right_m * s
    return H
