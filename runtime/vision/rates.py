"""How often each vision stage runs on a live stream: the one place the real-time budget is set.

A phone's camera gives 20-30 frames per second; the navigator does not need every stage on
every frame, and running them all costs ~15 ms of CPU per frame (the QR ladder alone ~12 ms), far
over the real-time budget (issue 8: real-time factor >= 100, i.e. 10 ms of CPU per second of
recording for the whole runtime). The defaults, and why each one loses nothing:

* tape at 10 Hz: the paper's own camera rate, and the tracker takes at most one tape update per
  ``TrackerConfig.tape_update_period_s`` (0.1 s) anyway;
* optical flow on every frame: at 10 Hz (Lucas-Kanade between frames 0.1 s apart) the distance
  it measures is within 1% of the 20 Hz one, but the fused track's along-track error grew from
  0.15 to 0.24-0.27 m (q-path, seeds 1 and 2; outdoor 0.20 -> 0.27 m). The cause is not found:
  the tracker sums frame-pair displacements over each step window, and prorating the pairs that
  straddle a step's start fixed the q-path end error (0.11 -> 0.01 m) but not the along-track
  error. So the flow keeps the camera rate (``flow_hz`` is here to try again);
* ArUco markers at 5 Hz: a 15 cm marker stays in view for about a second at walking speed, so it
  is still seen ~5 times;
* QR codes only when the ArUco pass found a *QR-like* pattern (:func:`qr.qr_finder_triple`: three
  rejected square candidates of similar size in an L, each with a dark centre in a light ring,
  like the three finder patterns of a QR code), and at least every ``qr_period_s`` regardless.
  On the demo walk the gate opens on 1 of 1195 frames (floor tiles framed by grout are square
  candidates too, but light in the middle); on the 24 scaled QR photos it stays open wherever
  the per-frame decoder succeeds. A code whose finder patterns are too small to be square
  candidates (under ~6 px a side at 192 px, i.e. modules under ~1 px) cannot be decoded anyway.

A stage is due at frame time ``t`` when ``t - t_last >= DUE_FRACTION / rate`` (so 10 Hz on a
20 Hz stream is every second frame despite timestamp jitter) or when time went backwards.
:data:`EVERY_FRAME` runs everything on every frame (offline evaluation, still images).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["DUE_FRACTION", "EVERY_FRAME", "REALTIME", "StageClock", "VisionRates"]

DUE_FRACTION = 0.9  # [1] share of a stage's period after which the next frame is due


@dataclass(frozen=True, slots=True)
class VisionRates:
    """Stage rates of the vision pipeline (``math.inf`` = every frame).

    Attributes:
        tape_hz: tape detector [Hz]; flow_hz: optical flow [Hz]; markers_hz: ArUco + QR pass [Hz].
        qr_gate: decode QR only when the ArUco pass saw a QR-like pattern (or ``qr_period_s`` passed).
        qr_period_s: longest time between two QR attempts on a marker pass, gate or not [s].
    """

    tape_hz: float = 10.0
    flow_hz: float = math.inf
    markers_hz: float = 5.0
    qr_gate: bool = True
    qr_period_s: float = math.inf

    def __post_init__(self) -> None:
        for name in ("tape_hz", "flow_hz", "markers_hz"):
            if not getattr(self, name) > 0:
                raise ValueError(f"VisionRates.{name} must be positive, got {getattr(self, name)}")
        if not self.qr_period_s > 0:
            raise ValueError(f"VisionRates.qr_period_s must be positive, got {self.qr_period_s}")


REALTIME = VisionRates()
EVERY_FRAME = VisionRates(math.inf, math.inf, math.inf, qr_gate=False)


class StageClock:
    """When one stage last ran; :meth:`due` says whether it runs on the frame at ``t_s``."""

    __slots__ = ("last_t_s", "min_gap_s")

    def __init__(self, rate_hz: float) -> None:
        self.min_gap_s = DUE_FRACTION / rate_hz if math.isfinite(rate_hz) else 0.0
        self.last_t_s = -math.inf

    def due(self, t_s: float) -> bool:
        """True (and the stage counts as run at ``t_s``) when the stage should run now."""
        gap = t_s - self.last_t_s
        if gap >= self.min_gap_s or gap < 0.0:  # due, or time went backwards (a new recording)
            self.last_t_s = t_s
            return True
        return False

    def reset(self) -> None:
        """Run on the next frame."""
        self.last_t_s = -math.inf
