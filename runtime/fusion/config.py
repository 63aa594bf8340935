"""Every noise, prior and gate parameter of the tracker, with units and the reason for its value.

The paper's Table 2 ("Parameters initialization") is missing from the text we have, so the values
below are chosen from the sensors' data sheets, the paper's own error figures and the simulator's
documented noise levels, and are the same for the PDR-only baseline and the fused tracker:

* gyro: MPU6500 noise density ~0.01 deg/s/sqrt(Hz); after the at-rest bias estimate the residual
  bias is ~0.05-0.1 deg/s, i.e. ~5-10 deg of heading error after 100 s. A random walk with
  ``q_heading = 1e-4 rad^2/s`` gives sigma 0.1 rad (5.7 deg) after 100 s: the right size.
* step length: Weinberg's model is good to ~5-8 % per step (ref. [35]); ``sigma_step = 0.05 m``
  for 0.6-0.8 m steps. ``beta`` starts at 0.5 m (the ``arianna steps`` default) with sigma 0.1 m
  (20 %: people differ) and may drift slowly (``sigma_beta_step``).
* vision heading: the paper's Fig. 5 errors are a few degrees on straight tape; body sway makes
  the phone's yaw differ from the walking direction by a few more -> sigma 5 deg.
* tape lateral offset: a 5 cm band resolves to ~1 cm at 192x144, sway and pitch errors add
  a few cm -> sigma 5 cm.
* optical flow: the paper's Fig. 6 shows ~0.1 m/s speed error at 20 Hz, i.e. ~5 mm per frame,
  plus a scale error from the camera height (~5 %).
* markers: their own covariance (from the vision stage), floored at 8 cm / 3 deg: on the
  simulator's frames the fixes scatter by 0.1-0.3 m while claiming 2-3 cm.
* junctions: the crossing point is located to ~10-15 cm.
* quantized mode (the paper's CNN comparison): only "left of the tape" / "right of the tape" and
  the tape's direction, coarse: heading sigma 15 deg, side as a cross-track of +-0.15 m with
  sigma 0.15 m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["TrackerConfig"]


@dataclass(frozen=True, slots=True)
class TrackerConfig:
    """Tracker parameters (documented units; see the module docstring for the reasoning).

    Attributes:
        sigma_pos0_m: initial position sigma [m].
        sigma_heading0_rad: initial heading sigma [rad].
        beta0_m: initial Weinberg coefficient [m]; sigma_beta0_m its sigma [m].
        sigma_step_m: step-length noise per step [m].
        sigma_first_step_m: the same for the first step after standing still [m] (gait initiation:
            the start-up half step before it is too gentle to detect, so that step is uncertain).
        sigma_step_heading_rad: heading noise per step (sway, gait) [rad].
        q_heading_rad2ps: heading random-walk intensity (residual gyro bias and noise) [rad^2/s].
        q_xy_m2: extra position noise per step [m^2].
        sigma_beta_step_m: random walk of beta per step [m].
        sigma_vision_heading_rad: vision heading noise [rad].
        unresolved_heading_factor: sigma multiplier when the tape color order was not resolved [-].
        sigma_offset_m: tape lateral-offset noise [m].
        sigma_flow_frame_m: flow displacement noise per frame [m]; flow_scale_sigma: relative [-].
        min_flow_coverage: fraction of a step that flow must cover to be used [-].
        blind_drift_frac: along-track error growth while nothing measures the distance walked
            (no flow, marker or junction update), as a share of that distance [-]: the PDR's
            step-length bias drifts linearly, not as a random walk (PDR-only end errors 1-7 %).
        flow_gap_sigma: relative sigma of the displacement guessed for the uncovered part of a step
            (the covered part's mean speed; walking speed varies within a step) [-].
        flow_pair_ratio: a frame pair slower or faster than the step's predicted mean speed by more
            than this factor is refused as an outlier [-] (the speed varies by ~15 % within a step,
            good pairs at 20 Hz stay within 0.6-1.4 of it; at 10 Hz 5 % of the pairs read ~0 or
            backwards: tracks locked one tile period off).
        min_marker_sigma_m, min_marker_sigma_rad: floors of the marker covariance [m], [rad].
        sigma_junction_m: junction position noise [m].
        sigma_quantized_heading_rad: quantized-mode heading noise [rad].
        quantized_side_m: cross-track implied by "left"/"right" [m]; sigma_quantized_side_m its sigma.
        gate_scale: multiplier of the chi-square gates (1 = 99.7 %) [-].
        gap_turn_radps: heading sigma added per second of IMU gap [rad/s] (a walker turns a 90 deg
            corner in about 2 s; capped at 90 deg).
        relock_tape_after: gated tape updates in a row before the covariance is inflated [-].
        relock_marker_after: gated marker fixes in a row (each within ``relock_marker_max_m`` of
            the track [m]) after which the track is taken to be over-confident and the covariance is
            inflated so the next fix is used [-]; a fix farther away is used only by a re-anchor:
        reanchor_window_s: a gated marker fix re-anchors the track when the previous gated fix, at most
            this long before [s], came from a DIFFERENT landmark and the two fixes agree with each
            other: their distance matches the track's displacement between them within
            ``reanchor_tol_m + reanchor_tol_frac * distance`` [m], [-], and their heading change
            matches the track's within ``reanchor_heading_tol_rad`` [rad] (both rotation-invariant,
            so a lost heading does not stop it). One swapped marker cannot do that on its own.
        tape_update_period_s: shortest time between two tape updates [s] (consecutive frames'
            errors are correlated, so 20 Hz updates would make the filter over-confident).
        min_tape_confidence: tape observations below this detector confidence are not used [-];
            above it the heading and offset sigmas are divided by sqrt(confidence).
        reported_sigma_scale: the fused tracker reports its position covariance with the position
            rows and columns times this [-] (the filter itself keeps its own): its errors are not
            all in its model (the pose trails the walker by a steady 7-11 cm along the tape, and
            corners are cut on loops), so its own covariance covered the true error only 52 % of
            the time at 1 sigma. Derived from the filter's NEES e' P^-1 e over the evaluation's
            walks (s-path, q-path, outdoor, seeds 1-2: 9,668 poses): its 68.3rd percentile is 4.39
            where a consistent 2-D Gaussian has 2.30, so sqrt(4.39 / 2.30) = 1.38; ``arianna
            eval`` prints the NEES percentile of the reported covariance again (1 when calibrated,
            see runtime.evaluation.report.format_coverage), so the factor is checked on every run
            and on held-out seeds. PDR-only and quantized tracking report their own (they cover
            94-99 %).
    """

    sigma_pos0_m: float = 0.3
    sigma_heading0_rad: float = math.radians(5.0)
    beta0_m: float = 0.5
    sigma_beta0_m: float = 0.1
    sigma_step_m: float = 0.05
    sigma_first_step_m: float = 0.3
    sigma_step_heading_rad: float = math.radians(1.0)
    q_heading_rad2ps: float = 1e-4
    q_xy_m2: float = 0.02**2
    sigma_beta_step_m: float = 0.002
    sigma_vision_heading_rad: float = math.radians(5.0)
    unresolved_heading_factor: float = 3.0
    sigma_offset_m: float = 0.05
    sigma_flow_frame_m: float = 0.005
    flow_scale_sigma: float = 0.05
    min_flow_coverage: float = 0.7
    flow_gap_sigma: float = 0.2
    blind_drift_frac: float = 0.03
    flow_pair_ratio: float = 2.0
    min_marker_sigma_m: float = 0.08
    min_marker_sigma_rad: float = math.radians(3.0)
    sigma_junction_m: float = 0.15
    sigma_quantized_heading_rad: float = math.radians(15.0)
    quantized_side_m: float = 0.15
    sigma_quantized_side_m: float = 0.15
    gate_scale: float = 1.0
    gap_turn_radps: float = 0.8
    relock_tape_after: int = 20
    relock_marker_after: int = 3
    relock_marker_max_m: float = 1.5
    reanchor_window_s: float = 90.0  # [s]
    reanchor_tol_m: float = 1.5  # [m]
    reanchor_tol_frac: float = 0.15  # [-]
    reanchor_heading_tol_rad: float = math.radians(25.0)  # [rad]
    tape_update_period_s: float = 0.1
    min_tape_confidence: float = 0.3
    reported_sigma_scale: float = 1.38
