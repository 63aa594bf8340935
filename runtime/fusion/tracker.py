"""The fused tracker: PDR predictions, vision and marker updates of the 5-state EKF (paper VI).

Event flow (all inputs in time order; see :mod:`runtime.fusion.models` for the equations):

* ``on_imu``: the PDR stage integrates the gyro; at a detected step the filter first applies the
  heading change integrated so far, then the step prediction; (fused mode) the optical-flow
  displacement over that step then measures ``s`` as soon as the flow has covered the step's end.
  A switch to "still" first adds the flow's distance since the last step (the soft last steps
  before a stop that no step event counted, :meth:`Tracker._catch_up`), then zeroes ``s``.
* ``on_tape``: a heading prediction up to the frame time, then the vision heading made absolute
  with the tape the user is matched to (``z = theta_left - alpha``), then the lateral offset as a
  cross-track constraint to the tape centreline. ``theta_left`` is the tape bearing (from->to) or
  that plus pi when the edge's colors are the venue's swapped (the direction along which the LEFT
  color is on the left, which is what the camera's angle refers to).
* ``on_flow``: adds the frame pair to the flow odometry (:mod:`runtime.fusion.odometry`), which
  measures ``s`` over the step's window. A step event falls inside a frame pair, so that waits for
  the pair covering the step's end (or ``FLOW_WAIT_S``, the next step, a stop or an IMU gap: then
  with what came). A first step after standing also covers the undetected start-up half step.
* ``on_marker``: position + heading with the fix's covariance (floored); a lost track re-anchors on
  two agreeing fixes from different landmarks (:mod:`runtime.fusion.reanchor`).
* ``on_junction``: the crossing point of an identified junction, seen at a floor offset.

Faults: an IMU gap (stall, NaN burst) coasts at the last walking speed, when camera frames show
that the time really passed, and widens the heading by up to 90 deg (a forward clock jump, with no
frame inside the gap, does not coast); a clock set back moves every stored time with it;
``widen`` lets the pipeline admit that the track is lost (tape seen, none near the track).

Modes: ``"fused"`` uses everything; ``"pdr"`` is the same filter fed only by the IMU (the
paper's baseline); ``"quantized"`` replaces vision by what the paper's CNN gives (Fig. 10): the
tape direction as walked and a left/right-of-the-tape tag (a cross-track of +-``quantized_side_m``),
both with coarse noise, and no flow, no markers, no junctions.

Updates pass a Mahalanobis gate (:class:`runtime.fusion.ekf.Ekf`), counted in ``stats``.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from runtime.fusion import models as m
from runtime.fusion.config import TrackerConfig
from runtime.fusion.colors import left_color_flipped
from runtime.fusion.ekf import Ekf, Scalar, UpdateResult
from runtime.fusion.odometry import FlowOdometry, step_measurement
from runtime.fusion.reanchor import GatedFix, reanchor_agrees, reanchor_covariance
from runtime.fusion.stats import TrackerStats
from runtime.pdr import Pdr, PdrConfig
from runtime.values import (ActivityChange, FlowObservation, ImuSample, JunctionObservation, MarkerFix, Pose,
                            StepEvent, TapeObservation)
from runtime.venue.graph import TapePosition
from runtime.venue.model import Venue

__all__ = ["MODES", "Tracker", "TrackerStats", "left_color_flipped"]

MODES = ("fused", "pdr", "quantized")
MAX_FLOW_STEP_S = 1.2  # [s] longest step period over which summed flow still measures one step
FIRST_STEP_WINDOW_S = 1.5  # [s] flow window of the first step after standing (start-up half step + step)
FLOW_MEMORY_S = 8.0  # [s] how much flow history is kept (a stop's catch-up looks back to the last step)
CATCH_UP_MIN_M = 0.2  # [m] least flow distance since the last step that a stop adds to the position
CATCH_UP_MAX_MPS = 2.5  # [m/s] flow pairs faster than this (either way) are not walking: left out
CATCH_UP_SIGMA_FRAC = 0.3  # [1] noise of the catch-up, as a share of its distance
TAPE_MOVES_KEPT = 32  # tape updates' position changes kept since the last step (FIRST_STEP_WINDOW_S at 10 Hz: 15)
FLOW_WAIT_S = 0.3  # [s] longest wait after a step for the flow to cover it (then: what came)
FRAME_MEMORY = 400  # frame times kept (20 s at 20 Hz) to tell an IMU stall from a clock jump
GAP_EDGE_S = 0.1  # [s] frames this close to the end of an IMU gap do not prove that time passed
_EYE = np.eye(m.DIM)  # copied, never written


class Tracker:
    """The 5-state EKF fed by the PDR stage and the vision observations.

    Args:
        config: noise, prior and gate parameters.
        x_m, y_m, heading_rad: the known start pose (paper: "initial position and heading are
            supposed known").
        mode: "fused", "pdr" or "quantized".
        venue: the venue, to read edge color overrides (None: every edge has the default colors).
        pdr_config: parameters of the PDR stage.
        t_s: time of the start pose [s].
    """

    def __init__(self, config: TrackerConfig | None = None, x_m: float = 0.0, y_m: float = 0.0,
                 heading_rad: float = 0.0, mode: str = "fused", *, venue: Venue | None = None,
                 pdr_config: PdrConfig | None = None, t_s: float = 0.0) -> None:
        if mode not in MODES:
            raise ValueError(f"unknown tracker mode {mode!r}; use one of {', '.join(MODES)}")
        self.config = cfg = config or TrackerConfig()
        self.mode = mode
        k = cfg.reported_sigma_scale if mode == "fused" else 1.0
        d = np.array([k, k, 1.0, 1.0, 1.0])[: m.DIM]  # x, y first (runtime.fusion.models)
        self._report_scale = None if k == 1.0 else np.outer(d, d)  # D P D: position block x k^2, stays PSD
        self.venue = venue
        self.pdr = Pdr(pdr_config)
        x0 = [x_m, y_m, 0.0, m.wrap_angle(heading_rad), cfg.beta0_m]
        P0 = np.diag([cfg.sigma_pos0_m**2, cfg.sigma_pos0_m**2, cfg.sigma_step_m**2,
                      cfg.sigma_heading0_rad**2, cfg.sigma_beta0_m**2])
        self.ekf = Ekf(x0, P0, cfg.gate_scale)
        self.t_s = float(t_s)
        self.steps = 0
        self.step_times: list[float] = []  # [s] detected step events (the paper's checkpoints)
        self._t_heading = float(t_s)
        self._turn_rad = 0.0
        self._odometry = FlowOdometry(FLOW_MEMORY_S)
        self._flow_wait: tuple[float, float, bool, float] | None = None  # (t0_s, t1_s, first, slid_m) of the step awaiting flow
        self._tape_moves: deque[tuple[float, float, float]] = deque(maxlen=TAPE_MOVES_KEPT)  # (t_s, dx, dy) since the last step
        self._frame_times: deque[float] = deque(maxlen=FRAME_MEMORY)  # [s] recent camera frame times
        self._last_tape_t = -math.inf
        self._t_step = -math.inf  # [s] time of the last step event
        self._t_fix = -math.inf  # [s] time of the last marker or junction fix used
        self._step_heading = float(heading_rad)  # [rad] heading right after the last step
        self._period_s = 0.55  # [s] step period used to extrapolate between steps
        self.blind_m = 0.0  # [m] walked since the last flow, marker or junction update measured the distance
        self._lead_cap_m = math.inf  # [m] longest lead (a first step's s holds the start-up half step)
        # the last gated marker fix: (t_s, landmark_id, fix (x, y, heading), track (x, y, heading))
        self._gated_fix: GatedFix | None = None
        self._flipped: dict[str, bool] = {}  # edge id -> left_color_flipped (the venue does not change)

    # ------------------------------------------------------------------ read-outs

    @property
    def stats(self) -> TrackerStats:
        """Updates used / gated / invalid per measurement kind, plus the PDR's counts."""
        st = self.ekf.stats
        return TrackerStats(used={k: v["used"] for k, v in st.items()}, gated={k: v["gated"] for k, v in st.items()},
                            invalid={k: v["invalid"] for k, v in st.items()}, steps=self.steps,
                            imu_dropped=self.pdr.dropped, imu_gaps=self.pdr.gaps)

    def lead_m(self, t_s: float, s_m: float | None = None) -> float:
        """How far the phone has walked past the last step position at ``t_s`` [m] (``s_m``: the state's
        step displacement, when the caller has read it already).

        The elapsed fraction of the step period (at most 1) times the last step's displacement
        (after a first step, which holds the start-up half step too, at most that step's predicted
        length); 0 at a step event, and 0 again once a step is overdue by a quarter period (stopped).
        """
        elapsed = t_s - self._t_step
        if not (elapsed > 0.0) or elapsed > 1.25 * self._period_s:
            return 0.0
        s_m = float(self.ekf.x[m.IS]) if s_m is None else s_m
        return min(elapsed / self._period_s, 1.0) * max(min(s_m, self._lead_cap_m), 0.0)

    def pose(self) -> Pose:
        """The current estimate (at the lead point, see :mod:`runtime.fusion.models`) with its covariance.

        Built on demand: the ``advance_*``/``apply_*`` methods only say whether the state changed,
        so a caller that thins the poses (the navigator uses one per ``POSE_PERIOD_S``) does not pay
        for a covariance product and tuple at every frame.
        """
        ekf, t_s = self.ekf, self.t_s
        P, (px, py, s_m, g_rad, beta_m) = ekf.P, ekf.x.tolist()
        lead = self.lead_m(t_s, s_m)
        if lead > 0.0:
            c, sn = math.cos(g_rad), math.sin(g_rad)
            J = _EYE.copy()  # H_lead over the identity's last rows
            J[0, m.IG], J[1, m.IG] = -lead * sn, lead * c
            px, py, P = px + lead * c, py + lead * sn, J.dot(P).dot(J.T)  # lead_point (dot: see runtime.fusion.ekf)
        if self._report_scale is not None:  # the reported covariance (TrackerConfig.reported_sigma_scale)
            P = P * self._report_scale
        # (positional: a frozen dataclass's keyword construction costs ~0.6 us more, at 10-20 poses a second)
        return Pose(t_s, px, py, s_m, m.wrap_angle(g_rad), beta_m, tuple(P.ravel().tolist()), self.mode)

    # ------------------------------------------------------------------ prediction

    def _advance_heading(self, t_s: float) -> None:
        """Apply the gyro's heading change since the last prediction, with its random-walk noise."""
        dg = self.pdr.pop_heading_change_rad()
        dt = t_s - self._t_heading
        if dt > 0.0:
            self._t_heading = t_s
        else:
            dt = 0.0
        self._turn_rad += dg
        self.ekf.shift(m.IG, dg, self.config.q_heading_rad2ps * dt)

    def advance_to(self, t_s: float) -> None:
        """Bring the heading up to ``t_s`` (no measurement); :meth:`pose` then gives the pose there."""
        self._advance_heading(t_s)
        if t_s > self.t_s:
            self.t_s = t_s

    def on_imu(self, sample: ImuSample) -> Pose | None:
        """Feed one IMU sample; returns the pose when a step (or a stop) changed the state."""
        return self.pose() if self.advance_imu(sample) else None

    def advance_imu(self, sample: ImuSample) -> bool:
        """:meth:`on_imu` without the pose: True when a step, a stop or a coast changed the state."""
        changed, pdr = False, self.pdr
        gaps, jumps, t_prev = pdr.gaps, pdr.clock_jumps, pdr.t_s
        events = pdr.update(sample)
        if self._flow_wait is not None and (events or pdr.gaps > gaps or sample.t_s - self._flow_wait[1] > FLOW_WAIT_S):
            self._flow_update()  # before a step, stop or coast changes s; or the flow is late: use what came
        if pdr.clock_jumps > jumps:
            self._rebase(pdr.last_jump_s)
        if pdr.gaps > gaps:
            # frames inside the IMU gap show that time really passed; none: the clock jumped forward
            inside = any(t_prev < t < sample.t_s - GAP_EDGE_S for t in self._frame_times)
            since = self._t_step if t_prev - self._t_step < 1.25 * self._period_s else t_prev
            self._coast(pdr.last_gap_s, sample.t_s - since if inside else 0.0)
            if inside:
                self._t_step = sample.t_s  # the coasted position is where the phone is now
            changed = True
        for ev in events:
            if isinstance(ev, StepEvent):
                self._on_step(ev)
                changed = True
            elif isinstance(ev, ActivityChange) and not ev.walking:
                self._catch_up(ev.t_s)
                x_next, F = m.stop_motion(self.ekf.x)
                self.ekf.predict(x_next, F, np.zeros((m.DIM, m.DIM)))
                changed = True
        if sample.t_s > self.t_s:
            self.t_s = sample.t_s
        return changed

    def _rebase(self, jump_s: float) -> None:
        """The clock was set back by ``-jump_s``: move every stored time with it."""
        self.t_s += jump_s
        self._t_heading += jump_s
        self._t_step += jump_s
        self._t_fix += jump_s
        self._last_tape_t += jump_s
        self._frame_times = deque((t + jump_s for t in self._frame_times), maxlen=FRAME_MEMORY)
        self._odometry.shift(jump_s)
        if self._flow_wait is not None:
            t0, t1, first, slid = self._flow_wait
            self._flow_wait = (t0 + jump_s, t1 + jump_s, first, slid)
        self._tape_moves.clear()
        self.ekf.count("clock_jump", "used")

    def _coast(self, gap_s: float, walked_s: float) -> None:
        """The IMU was silent for ``gap_s``: carry on at the last speed and widen the covariance.

        Steps and turns in the gap are unknown: a walker keeps walking at ``s / period`` along the
        heading for ``walked_s`` (from the last step to now, when camera frames show that the time
        really passed; 0 when none came, which may be a clock jump), with
        step-length noise of half that distance, and the heading may have turned by up to
        ``gap_turn_radps * gap_s`` (capped at 90 deg), so vision and markers can pull it back.
        """
        cfg = self.config
        sigma_g = min(cfg.gap_turn_radps * gap_s, math.pi / 2)
        x = self.ekf.x
        dist = max(float(x[m.IS]), 0.0) / self._period_s * walked_s if self.pdr.walking else 0.0
        beta = float(x[m.IB])
        if dist > 0.0 and beta > 0.0:
            x_next, F = m.step_motion(x, 0.0, dist / beta, 0.0)
            x_next[m.IS], F[m.IS] = x[m.IS], np.eye(m.DIM)[m.IS]  # the last step's length is kept
            Q = m.step_noise(x_next, 0.0, 0.5 * dist, sigma_g, cfg.q_xy_m2, 0.0)
            Q[m.IS, :] = Q[:, m.IS] = 0.0
            self.ekf.predict(x_next, F, Q)
        else:
            self.ekf.shift(m.IG, 0.0, sigma_g**2)
        self.ekf.count("imu_gap", "used")

    def _catch_up(self, t_s: float) -> None:
        """At a stop, the walk since the last step that no step event counted, from the flow (fused mode).

        Slowing down to stand, a walker's last steps can be too soft for the step detector (1.8 m
        on the soak's approach to the toilets, where the track stood still while the flow read
        0.5-0.7 m/s). Over ``[t0, t_s]``, ``t0`` the last step or the last marker or junction fix
        after it (a fix has placed the track already), the flow's distance (gaps filled from the
        neighbouring pairs) moves the position along the last step's heading, with
        ``CATCH_UP_SIGMA_FRAC`` of it as noise, when the pairs cover at least half of that time
        and it is at least ``CATCH_UP_MIN_M``. The next step's flow window starts here.
        """
        t0 = max(self._t_step, self._t_fix)
        if self.mode != "fused" or not (t_s > t0) or t_s - t0 > FLOW_MEMORY_S:
            return
        span = self._odometry.measure(t0, t_s, (-CATCH_UP_MAX_MPS, CATCH_UP_MAX_MPS))
        dist = span.dist_m + span.filled_m
        if span.covered_s < 0.5 * (t_s - t0) or not (dist >= CATCH_UP_MIN_M):
            return
        # along the heading of the last step, not the current one: the stop is often noticed only
        # once the walker has begun to turn round on the spot (the soak's entrance: 180 deg)
        c, s = math.cos(self._step_heading), math.sin(self._step_heading)
        x_next = self.ekf.x.copy()
        x_next[m.IX] += dist * c
        x_next[m.IY] += dist * s
        Q = np.zeros((m.DIM, m.DIM))
        var = (CATCH_UP_SIGMA_FRAC * dist) ** 2
        Q[m.IX, m.IX], Q[m.IX, m.IY], Q[m.IY, m.IX], Q[m.IY, m.IY] = var * c * c, var * c * s, var * c * s, var * s * s
        self.ekf.predict(x_next, np.eye(m.DIM), Q)
        self.blind_m = 0.0
        self._t_step = t_s
        self._tape_moves.clear()
        self.ekf.count("catch_up", "used")

    def _on_step(self, ev: StepEvent) -> None:
        cfg = self.config
        self._advance_heading(ev.t_s)
        turn, self._turn_rad = self._turn_rad, 0.0
        first = not (math.isfinite(ev.period_s) and ev.period_s <= MAX_FLOW_STEP_S)
        # a first step after standing walks off in the heading turned to while standing (a pivot
        # on the spot is no curve: moving along the mid-turn heading put the track ~1 m aside)
        walk_turn = 0.0 if first else turn
        x_next, F = m.step_motion(self.ekf.x, 0.0, ev.u2, walk_turn)
        sigma_s = cfg.sigma_first_step_m if first else cfg.sigma_step_m
        Q = m.step_noise(x_next, walk_turn, sigma_s, cfg.sigma_step_heading_rad, cfg.q_xy_m2, cfg.sigma_beta_step_m**2)
        Q += m.blind_drift_noise(x_next, self.blind_m, cfg.blind_drift_frac)  # so "uncertain" can come true
        self.blind_m += max(float(x_next[m.IS]), 0.0)
        self.ekf.predict(x_next, F, Q)
        self._step_heading = float(self.ekf.x[m.IG])
        self.steps += 1
        self.step_times.append(ev.t_s)
        self._lead_cap_m = float(x_next[m.IS]) if first else math.inf
        if self.mode == "fused":  # measured once the flow has covered the step (at most a pair later)
            t0 = max(ev.t_s - (FIRST_STEP_WINDOW_S if first else ev.period_s), self._t_step, self._t_fix if first else -math.inf)
            self._flow_wait = (t0, ev.t_s, first, self._slid_since(t0) if first else 0.0)
            if self._odometry.end_s >= ev.t_s:
                self._flow_update()
        self._t_step = ev.t_s
        self._tape_moves.clear()
        if not first:
            self._period_s = max(ev.period_s, 0.25)

    def _slid_since(self, t0_s: float) -> float:
        """How far the tape updates since ``t0_s`` have moved the position along the heading [m] (>= 0).

        Between a stand and the first step the state does not move, but a walker who walks off a
        little askew of the tape changes the offset the camera sees, and with the along-track
        uncertainty a stop leaves (its catch-up) the tape updates slide the position along the walk
        (the soak's walk-offs from the toilets' dead end: 1.2 m before the first step). The first
        step's flow covers that walk too: only the rest of it is added (else the track ran 1.1-1.8 m
        ahead).
        """
        g = float(self.ekf.x[m.IG])
        c, sn = math.cos(g), math.sin(g)
        slid = sum(dx * c + dy * sn for t, dx, dy in self._tape_moves if t >= t0_s)
        return max(slid, 0.0)

    # ------------------------------------------------------------------ flow

    def on_flow(self, obs: FlowObservation) -> None:
        """Add a frame pair to the flow odometry (fused mode); a step waiting for it is measured."""
        if self.mode != "fused":
            return
        wait = self._flow_wait
        if not obs.valid or not (math.isfinite(obs.fwd_m) and math.isfinite(obs.dt_s)) or obs.dt_s <= 0.0:
            self.ekf.count("flow", "invalid")
            if wait is not None and obs.t_s >= wait[1]:  # the pair over the step's end is lost: use what came
                self._flow_update()
            return
        self._odometry.add(obs.t_s, obs.dt_s, obs.fwd_m)
        if wait is not None and self._odometry.end_s >= wait[1]:
            self._flow_update()

    def _flow_update(self) -> None:
        """The flow over the waiting step's window measures ``s`` (:func:`odometry.step_measurement`)."""
        if self._flow_wait is None:
            return
        t0, t1, first, slid = self._flow_wait
        self._flow_wait = None
        z, var, refused = step_measurement(self._odometry, self.config, (t0, t1), float(self.ekf.x[m.IS]),
                                           self._period_s, first)
        if z is not None and slid > 0.0:  # the tape updates moved the position over part of it already
            z = max(z - slid, 0.0)
        for _ in range(refused):
            self.ekf.count("flow_pair", "gated")
        # (as update("flow", [z], h_step, H_step, [[var]]), value for value, in floats)
        if z is not None and self.ekf.update_scalars([Scalar("flow", z, float(self.ekf.x[m.IS]), m.STEP_ROW, var)])[0]:
            self.blind_m = 0.0

    # ------------------------------------------------------------------ vision

    def widen(self, sigma_heading_rad: float, sigma_pos_m: float) -> None:
        """Admit being lost: add heading and position variance (vision can then re-anchor the track)."""
        self.ekf.shift(m.IG, 0.0, sigma_heading_rad**2)
        self.ekf.shift(m.IX, 0.0, sigma_pos_m**2)
        self.ekf.shift(m.IY, 0.0, sigma_pos_m**2)
        self.ekf.count("widen", "used")

    def note_frame(self, t_s: float) -> None:
        """A camera frame was taken at ``t_s`` (tells a real IMU stall from a clock jump)."""
        self._frame_times.append(t_s)

    def wants_tape(self, obs: TapeObservation) -> bool:
        """Whether :meth:`on_tape` would use this observation (mode, visibility, rate, confidence).

        Lets the caller skip the tape association for frames the tracker would ignore anyway.
        """
        cfg = self.config
        return (self.mode != "pdr" and obs.visible and math.isfinite(obs.angle_rad)
                and obs.t_s - self._last_tape_t >= cfg.tape_update_period_s and obs.confidence >= cfg.min_tape_confidence)

    def on_tape(self, obs: TapeObservation, tape: TapePosition | None, flipped: bool | None = None) -> Pose | None:
        """A tape observation with the tape reference it belongs to; returns the pose if updated.

        Args:
            obs: the camera's tape observation.
            tape: the tape position the user is matched to (None: no association, ignored).
            flipped: override of the color-order test (None: read it from the venue).
        """
        return self.pose() if self.apply_tape(obs, tape, flipped) else None

    def apply_tape(self, obs: TapeObservation, tape: TapePosition | None, flipped: bool | None = None) -> bool:
        """:meth:`on_tape` without the pose: True when the observation was used."""
        if tape is None or not self.wants_tape(obs):
            return False
        self._last_tape_t = obs.t_s
        self._advance_heading(obs.t_s)
        self.t_s = max(self.t_s, obs.t_s)
        if flipped is None:
            flipped = self._flipped.get(tape.edge_id)
            if flipped is None:  # looked up once per edge (Venue.edge is a scan)
                flipped = self._flipped[tape.edge_id] = left_color_flipped(self.venue, tape.edge_id)
        theta = tape.bearing_rad + (math.pi if flipped else 0.0)
        x0, y0 = float(self.ekf.x[m.IX]), float(self.ekf.x[m.IY])
        if self.mode == "quantized":
            self._quantized_update(obs, tape, theta)
        else:
            self._tape_update(obs, tape, theta)
        dx, dy = float(self.ekf.x[m.IX]) - x0, float(self.ekf.x[m.IY]) - y0
        if dx or dy:
            self._tape_moves.append((obs.t_s, dx, dy))
        return True

    def _tape_update(self, obs: TapeObservation, tape: TapePosition, theta: float) -> None:
        cfg = self.config
        x = self.ekf.x.tolist()  # (floats: the models read a few components)
        g = x[m.IG]
        z_g = m.wrap_angle(theta - obs.angle_rad)
        weak = 1.0 / math.sqrt(min(max(obs.confidence, cfg.min_tape_confidence), 1.0))  # low confidence: noisier
        sigma = cfg.sigma_vision_heading_rad * weak
        if not obs.order_resolved:  # one color seen: the direction may be flipped, take the nearer
            if abs(m.wrap_angle(z_g + math.pi - g)) < abs(m.wrap_angle(z_g - g)):
                z_g = m.wrap_angle(z_g + math.pi)
            sigma *= cfg.unresolved_heading_factor
        batch = [Scalar("heading", z_g, g, m.HEADING_ROW, sigma**2, True, cfg.relock_tape_after)]
        if math.isfinite(obs.offset_m):
            sign = 1.0 if math.cos(theta - z_g) >= 0.0 else -1.0
            args = (tape.x_m, tape.y_m, theta, sign, self.lead_m(obs.t_s))
            batch.append(Scalar("cross_track", obs.offset_m, m.cross_track(x, *args), m.cross_track_row(x, *args),
                                (cfg.sigma_offset_m * weak) ** 2, False, cfg.relock_tape_after))
        self.ekf.update_scalars(batch)

    def _quantized_update(self, obs: TapeObservation, tape: TapePosition, theta: float) -> None:
        cfg = self.config
        x = self.ekf.x.tolist()
        along = math.cos(obs.angle_rad) >= 0.0  # walking with the left-color direction or against it
        z_g = m.wrap_angle(theta if along else theta + math.pi)
        batch = [Scalar("quantized_heading", z_g, x[m.IG], m.HEADING_ROW, cfg.sigma_quantized_heading_rad**2, True,
                        cfg.relock_tape_after)]
        if math.isfinite(obs.offset_m) and obs.offset_m != 0.0:
            z = math.copysign(cfg.quantized_side_m, obs.offset_m)
            args = (tape.x_m, tape.y_m, theta, 1.0 if along else -1.0, self.lead_m(obs.t_s))
            batch.append(Scalar("quantized_side", z, m.cross_track(x, *args), m.cross_track_row(x, *args),
                                cfg.sigma_quantized_side_m**2, False, cfg.relock_tape_after))
        self.ekf.update_scalars(batch)

    def on_marker(self, fix: MarkerFix) -> Pose | None:
        """A marker fix (position + heading with covariance); returns the pose if accepted."""
        if self.mode != "fused":
            return None
        cfg = self.config
        self._advance_heading(fix.t_s)
        self.t_s = max(self.t_s, fix.t_s)
        R = np.array(fix.cov, dtype=float).reshape(3, 3) if len(fix.cov) == 9 else np.full((3, 3), np.nan)
        floors = (cfg.min_marker_sigma_m**2, cfg.min_marker_sigma_m**2, cfg.min_marker_sigma_rad**2)
        for i, f in enumerate(floors):
            R[i, i] = max(R[i, i], f) if math.isfinite(R[i, i]) else R[i, i]
        res = self._marker_update(fix, R)
        if res.reason == "gated":
            p = m.h_pose(self.ekf.x, self.lead_m(fix.t_s))
            if reanchor_agrees(cfg, self._gated_fix, fix, p):
                reanchor_covariance(self.ekf, fix, p)
                self._gated_fix = None
                res = self._marker_update(fix, R)
            else:
                self._gated_fix = GatedFix(fix.t_s, fix.landmark_id, (fix.x_m, fix.y_m, fix.heading_rad),
                                           (float(p[0]), float(p[1]), float(p[2])))
        elif res:
            self._gated_fix = None
        if res:
            self.blind_m = 0.0
            self._t_fix = max(self._t_fix, fix.t_s)
        return self.pose() if res else None

    def _marker_update(self, fix: MarkerFix, R: np.ndarray) -> UpdateResult:
        """The gated EKF update with a fix (pose, or position only without a usable heading)."""
        cfg = self.config
        x, lead = self.ekf.x, self.lead_m(fix.t_s)
        if math.isfinite(fix.heading_rad) and np.all(np.isfinite(R)):
            return self.ekf.update("marker", [fix.x_m, fix.y_m, fix.heading_rad], m.h_pose(x, lead), m.H_pose(x, lead), R,
                                   angles=(2,), relock_after=cfg.relock_marker_after, relock_max=cfg.relock_marker_max_m)
        # a fix without a usable heading still fixes the position
        return self.ekf.update("marker", [fix.x_m, fix.y_m], m.h_position(x, lead), m.H_position(x, lead), R[:2, :2],
                               relock_after=cfg.relock_marker_after, relock_max=cfg.relock_marker_max_m)

    def on_junction(self, obs: JunctionObservation, node_xy: tuple[float, float] | None) -> Pose | None:
        """A junction/corner seen in the image, once identified as the node at ``node_xy``."""
        if self.mode != "fused" or node_xy is None:
            return None
        self._advance_heading(obs.t_s)
        self.t_s = max(self.t_s, obs.t_s)
        x, lead = self.ekf.x, self.lead_m(obs.t_s)
        var = self.config.sigma_junction_m**2
        res = self.ekf.update("junction", list(node_xy), m.h_junction(x, obs.fwd_m, obs.right_m, lead),
                              m.H_junction(x, obs.fwd_m, obs.right_m, lead), np.diag([var, var]))
        if res:
            self.blind_m = 0.0
            self._t_fix = max(self._t_fix, obs.t_s)
        return self.pose() if res else None
