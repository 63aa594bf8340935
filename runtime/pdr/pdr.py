"""The pedestrian dead-reckoning stage: IMU samples in, step and activity events out (paper V).

Per IMU sample, in this order: the gravity estimate, the activity classifier (accelerometer
covariance), the step detector (vertical acceleration) and the heading integrator (gyro on gravity,
bias re-estimated while still). All per-sample work is scalar Python arithmetic (no array
allocation), so 100 Hz costs a few microseconds per sample.

Robustness: a sample whose time does not increase or is not finite is dropped (counted in
``dropped``); one with NaN, infinite or absurd (> ``MAX_ACC_MPS2``) accelerometer values is dropped
too (such gyro values only stop the heading integration); a gap
longer than ``max_gap_s`` restarts the sliding window and the half-seen step and is not integrated;
a sample more than ``clock_jump_s`` older than the last one means the clock was set back, and the
stream goes on from the new time (``clock_jumps``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

from runtime.pdr.activity import ActivityClassifier, ActivityConfig
from runtime.pdr.bouts import AttitudeWatch
from runtime.pdr.gravity import GravityEstimator
from runtime.pdr.heading import HeadingIntegrator
from runtime.pdr.orientation import rotate_xy
from runtime.pdr.steps import StepConfig, StepDetector
from runtime.values import ActivityChange, ImuSample, StepEvent

__all__ = ["PdrConfig", "Pdr", "detect_steps"]

NOMINAL_DT_S = 0.01  # [s] sample interval assumed across a backward clock jump
MAX_ACC_MPS2 = 1000.0  # [m/s^2] ~100 g: larger readings are sensor garbage, the sample is dropped
_NO_EVENTS: tuple[()] = ()  # what update returns for a sample that caused no event


@dataclass(frozen=True, slots=True)
class PdrConfig:
    """Every parameter of the PDR stage.

    Attributes:
        gravity_tau_s: low-pass time constant of the gravity estimate [s].
        handled_gravity_tau_s: the same while the phone is being turned over [s].
        max_gap_s: longest time between samples that is still integrated [s].
        clock_jump_s: a sample this much older than the previous one means the clock was set back
            [s]: the stream continues from the new time instead of being dropped until it catches up.
        min_still_s: shortest still period that re-estimates the gyro bias [s].
        initial_bias_radps: gyro bias vector before the first still period [rad/s].
        activity: the activity classifier's thresholds.
        steps: the step detector's parameters.
    """

    gravity_tau_s: float = 1.0
    handled_gravity_tau_s: float = 0.2
    max_gap_s: float = 0.2
    clock_jump_s: float = 0.5
    min_still_s: float = 1.0
    initial_bias_radps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    activity: ActivityConfig = field(default_factory=ActivityConfig)
    steps: StepConfig = field(default_factory=StepConfig)


class Pdr:
    """Streaming PDR: ``update(sample)`` returns the steps and activity changes it caused."""

    def __init__(self, config: PdrConfig | None = None) -> None:
        self.config = config or PdrConfig()
        cfg = self.config
        self.gravity = GravityEstimator(cfg.gravity_tau_s)
        self.activity = ActivityClassifier(cfg.activity)
        self.steps = StepDetector(cfg.steps)
        self.attitude = AttitudeWatch(cfg.steps.bouts.turn_deg, cfg.steps.bouts.turn_window_s)
        self.heading = HeadingIntegrator(cfg.min_still_s, cfg.initial_bias_radps)
        self.t_s = -math.inf
        self.dropped = 0
        self.gaps = 0
        self.last_gap_s = 0.0  # [s] length of the latest gap in the stream
        self.clock_jumps = 0
        self.last_jump_s = 0.0  # [s] size of the latest backward clock jump (negative)
        self._max_gap_s, self._clock_jump_s = cfg.max_gap_s, cfg.clock_jump_s  # [s] read on every sample
        self._gravity_tau_s, self._handled_tau_s = cfg.gravity_tau_s, cfg.handled_gravity_tau_s
        self._calm_mps2 = cfg.activity.still_off_mps2  # [m/s^2] sigma of a calm phone, for the bout gate

    # ------------------------------------------------------------------ read-outs

    @property
    def yaw_rate_radps(self) -> float:
        """Latest bias-corrected yaw rate u1 [rad/s]."""
        return self.heading.yaw_rate_radps

    @property
    def bias_radps(self) -> float:
        """Current gyro bias projected on the vertical [rad/s]."""
        return self.heading.bias_along(self.gravity.up)

    @property
    def walking(self) -> bool:
        """True while the user is classified as walking."""
        return self.activity.walking

    def pop_heading_change_rad(self) -> float:
        """Heading change integrated since the last call [rad] (consumed by the tracker)."""
        return self.heading.pop_change_rad()

    def turn_axes(self, quarter_turns: int) -> None:
        """The samples' axes turned by ``quarter_turns`` about z (the screen orientation in use
        changed): the gravity estimate and the gyro bias follow, so neither has to be learnt anew."""

        def rotate(x: float, y: float) -> tuple[float, float]:
            return rotate_xy(x, y, quarter_turns)

        self.gravity.turn_axes(rotate)
        self.heading.turn_axes(rotate)
        self.attitude.reset()  # its history is in the old axes

    def _shift_times(self, delta_s: float) -> None:
        """Move the stages' remembered times with a clock that was set back by ``-delta_s``."""
        self.steps.shift_times(delta_s)
        self.attitude.reset()
        self.activity.shift_times(delta_s)
        self.heading.reset_still()

    # ------------------------------------------------------------------ update

    def update(self, sample: ImuSample) -> list[StepEvent | ActivityChange] | tuple[()]:
        """Process one IMU sample: the events it caused, in order (an empty tuple when none, the
        usual case at 100 Hz: no list is built for it)."""
        t = sample.t_s
        ax, ay, az = sample.ax, sample.ay, sample.az
        if not (math.isfinite(t) and abs(ax) < MAX_ACC_MPS2 and abs(ay) < MAX_ACC_MPS2 and abs(az) < MAX_ACC_MPS2):
            self.dropped += 1  # NaN/inf time, NaN/inf/absurd acceleration (abs(nan) < x is False)
            return _NO_EVENTS
        t_prev = self.t_s
        if t < t_prev - self._clock_jump_s:  # the clock was set back: carry on from the new time
            self.clock_jumps += 1
            self.last_jump_s = t - t_prev
            t_prev = self.t_s = t - NOMINAL_DT_S
            self._shift_times(self.last_jump_s)
        if not t > t_prev:
            self.dropped += 1
            return _NO_EVENTS
        dt = t - t_prev
        self.t_s = t
        activity = self.activity
        if dt > self._max_gap_s:  # first sample, or a stall: nothing to integrate over it
            if math.isfinite(dt):
                self.gaps += 1
                self.last_gap_s = dt
            activity.reset_window()
            self.steps.reset_phase()
            dt = 0.0
        handled = t <= self.attitude.handled_until
        # while the phone is turned over, gravity is followed faster: after handling the slow
        # estimate would lag for seconds, and its error, in a_v, would hide the walk's first steps
        a_v = self.gravity.update(ax, ay, az, dt, self._handled_tau_s if handled else self._gravity_tau_s)
        changed = activity.update(t, ax, ay, az)
        self.attitude.update(t, self.gravity.up)
        steps = (self.steps.update(t, a_v, dt, activity.sigma_mps2 < self._calm_mps2, handled)
                 if dt > 0.0 else _NO_EVENTS)
        events: list[StepEvent | ActivityChange] | tuple[()] = _NO_EVENTS
        if changed or steps:
            events = [ActivityChange(t_s=t, walking=activity.walking)] if changed else []
            if steps:
                if activity.note_step(t):  # (before the heading: a step ends a still period)
                    events.append(ActivityChange(t_s=t, walking=True))
                events.extend(steps)
        self.heading.update(t, sample.gx, sample.gy, sample.gz, self.gravity.up, dt, not activity.walking)
        return events


def detect_steps(samples: Iterable[ImuSample], config: PdrConfig | None = None) -> list[StepEvent]:
    """All steps in a batch of IMU samples (a convenience for ``arianna steps`` and tests)."""
    pdr = Pdr(config)
    out: list[StepEvent] = []
    for s in samples:
        for ev in pdr.update(s):
            if isinstance(ev, StepEvent):
                out.append(ev)
    return out
