"""How often each vision stage runs on a live stream: the one place the real-time budget is set.

A phone's camera gives 20-30 frames per second; the navigator does not need every stage on
every frame, and running them all costs ~15 ms of CPU per frame (OpenCV's QR retries alone were
~12 ms before zxing-cpp replaced them, issue 18), far over the real-time budget (issue 8: real-time factor >= 100, i.e. 10 ms of CPU per second of
recording for the whole runtime). The defaults, and what each one gives up:

* tape at 10 Hz: the paper's own camera rate, and the tracker takes at most one tape update per
  ``TrackerConfig.tape_update_period_s`` (0.1 s) anyway;
* optical flow at 10 Hz (frame pairs 0.1 s apart). The along-track error that once grew
  0.15 -> 0.24-0.27 m at 10 Hz had two causes, both fixed: the tracker summed whole frame pairs
  by their end time (now :mod:`runtime.fusion.odometry` prorates them over each step and waits
  for the pair covering the step's end), and Lucas-Kanade locked one floor-tile period off on ~5%
  of the 10 Hz pairs (now tracks start where the last pair's motion predicts, and the tracker
  refuses pairs far off the predicted speed). ``eval --seeds 3`` fused along RMS median (worst),
  20 Hz -> 10 Hz: s-path 0.19 (0.24) -> 0.21 (0.24) m, q-path 0.10 (0.11) -> 0.10 (0.12) m,
  outdoor 0.15 (0.15) -> 0.14 (0.15) m; end errors equal (0.16 / 0.01 / 0.39 %); ``eval --quick``
  gives the same table at both rates. The 10 Hz flow measures the steps slightly *better*
  (q-path seeds 1-3, flow-measured steps minus truth: +3..+5 mm at 10 Hz, +7..+10 mm at 20 Hz:
  the flow reads 0.5-1 mm too far per pair, whatever its length); the 1-2 cm the s-path median
  loses comes from the corner steps where the flow is refused for fast rotation (Weinberg only,
  2-4.5 cm too short), which the 20 Hz over-reading happened to offset. Against that, the flow
  at 10 Hz takes the ``bench --quick`` real-time factor from ~51x to ~62x (flow 40% -> 26% of
  the runtime's CPU), which the issue-8 budget needs more than those centimetres;
* tape and flow at 2 Hz (``still_tape_hz``, ``still_flow_hz``) while the phone is held still
  (``VisionPipeline.process(still=True)``, from the IMU: :class:`runtime.fusion.still.StillHint`,
  which ends stillness on the first sample that moves, 0-10 ms after the walker starts on the
  simulator's walks). Standing, the view and so the tape and the flow measure the same nothing
  ten times a second (the paper's energy argument, section V): the bench's demo walk stands for
  a third of its time, and is still for ~26 % of its frames (a stop's first ~1.3 s go to the
  accelerometer window); on its 5 min the tape runs 2977 -> 2357 times, the flow 2976 -> 2356,
  with the same 43 marker fixes.
  The slow passes fall on the 10 Hz ticks, so the first frame after a still one is a full-rate
  tick and the flow's pair across the end of a still stretch starts at its last slow frame: up to
  0.5 s long, it measures the motion since then, which the tracker's odometry prorates like any
  pair (the first step after standing measures a 1.5 s window, which covers that pair whole).
  The tracker's tape heading corrections while standing come at 2 Hz instead of 10. On the 60 s
  bench walk (navigator alone, A/B interleaved, best of 5) the real-time factor goes 103.7x ->
  124.4x (CPU 0.579 -> 0.483 s), with the same 8 fixes, 49 steps and 17 navigator events (the
  poses differ: fingerprint 19ccdeb6511a89aa -> 388c05a36917434c); ``eval --quick`` keeps its
  end errors (fused 0.13 / 0.01 / 0.39 %) and the s-path's along RMS goes 0.24 -> 0.20 m
  (checkpoint mean 0.38 -> 0.30 m; the q-path and outdoor tables are unchanged); ``eval --seeds 3`` fused along
  RMS median (worst) s-path 0.21 (0.24) -> 0.20 (0.21) m, q-path 0.11 (0.13) and outdoor 0.14
  (0.16) m both, end errors equal. Standing 60 s at each point of interest of the demo route
  (no marker in view), the heading error at the end of each stop is 0.48 / -0.12 / -0.38 / 0.14
  deg at 10 Hz and 0.57 / -0.08 / -0.35 / 0.12 deg at 2 Hz: the 2 Hz sightings hold it. 1 and
  3 Hz were measured too (60 s walk, interleaved, best of 5, a hint that then also waited for
  the classifier's "still"): off 100.5x, 1 Hz 120.2x, 2 Hz
  118.2x, 3 Hz 116.6x, ``eval --quick`` the same table at all three; 2 Hz keeps a margin on the
  tape's sightings for little CPU. The fault table still survives every fault with no wrong
  instruction, but its along max moves where the tape detector's state after a slow stand
  differs (its re-sampling runs by time; the same frames then give other confidences, and the
  map matching diverges later): upside-down-at-20s 1.51 -> 2.21 m, diagonal-8s 2.67 -> 2.30 m,
  camera-gap-45s 3.70 -> 3.87 m, the sum over the 23 faults 43.8 -> 44.2 m. ``eval --soak 60``:
  the worst error before a marker fix is 2.01 m with and without (the same passage; the 2.0 m
  bound is missed by the code this came on either way);
* tape at 5 Hz (``steady_tape_hz``) while the tape is *steady* (:class:`SteadyTape`): the last
  ``STEADY_RUN`` tape observations each saw both bands with confidence >= ``STEADY_CONFIDENCE``
  and no junction, and the tape's direction in the image moved by under ``STEADY_TURN_RAD``
  from one to the next -- a straight tape walked along without turning, where a tenth of a
  second adds nothing the gyro does not carry (the tracker's tape update corrects a heading
  drift of ~0.1 deg/s and a lateral offset the walker changes slowly). The first observation
  that is not steady (a bend or a junction coming into view, a shadow, the tape lost, a turn)
  brings the 10 Hz rate back from the next tick; so does the end of a still stretch (a new run:
  sightings made standing say nothing of the walk). On the bench's 200 s demo walk the tape
  runs 1561 -> 1068 times and the tracker's tape updates 887 -> 736, with 108 instead of 105
  junction observations (and 60 instead of 55 geometric passes: they run by time), and the
  navigator's CPU on that walk 1.71 / 1.81 -> 1.53 / 1.63 s (A/B interleaved, best of 3, twice:
  116.8 / 110.7x -> 130.4 / 122.8x); ``eval
  --quick`` gives the same fused table (end 0.13 / 0.01 / 0.02 %, along RMS 0.20 / 0.10 / 0.16
  m), where the tape at 5 Hz everywhere cost the s-path's bends 0.20 -> 0.25 m of along RMS
  (checkpoint mean 0.30 -> 0.38 m); ``eval --seeds 3`` fused end 0.16 (0.20) / 0.01 (0.01) /
  0.03 (0.37) %, along RMS 0.20 (0.21) / 0.11 (0.12) / 0.14 (0.16) m, median (worst), as
  before or better. ``eval --soak 60``: worst error before a marker fix 0.86 m (0.91 m before),
  mean 0.19 / 0.22 m, no re-route. The fault table survives every fault with no wrong
  instruction (diagonal-8s' one "uncertain" is gone); its along max sum goes 39.2 -> 44.2 m,
  most of it one event early in the walk that all faults share (t = 37.6 s, 'none' 1.41 ->
  1.80 m): the track was 0.74 m off the tape sideways in both runs, and with the slower
  sightings a tape update came in at a slightly wider covariance, passed the gate and corrected
  the side error at once -- and, through the covariance's heading-position correlation, moved
  the position 0.31 m back along the tape and the heading 10 deg off, which later sightings took
  ~14 s to undo (with 10 Hz sightings the side error went away by t = 40 s without that). The
  tracker's reaction to a large lateral innovation is the weak point; the rate only changed
  which update met it;
* ArUco markers at 5 Hz while a venue landmark may be in view, 1 Hz otherwise. A 15 cm marker
  stays in view for about a second at walking speed, so at 5 Hz it is still seen ~5 times. The
  caller says whether a landmark may be in view (``VisionPipeline.process(markers_near=...)``,
  computed by :func:`runtime.vision.reach.markers_near` from the tracked pose and its sigmas: within
  3 m + 3 sigma and not behind the phone);
  where none can be, the pass runs at ``markers_far_hz`` only, so that a marker the venue file
  does not know, or one the tracker does not expect (lost or wrongly placed track), is still
  found (it stays in view ~1 s, so about once as it passes). The slow passes fall on the 5 Hz
  ticks (a far pass is one of the 5 Hz passes, not a separate clock), so the passes near a
  landmark are on the same frames as without a hint. The bench's demo-museum walk stays near
  landmarks much of the time (its route passes three of the five and stops by them): a landmark
  may be in view on 51 % of its frames (5 min walk), so the hint leaves ~60 % of the marker
  passes (897 of 1493), with the same fixes.
  The pass slows to ``markers_far_hz`` too while an empty view stands still: the last pass
  decoded nothing and the optical flow since then adds up to under ``still_view_m`` = 3 cm of
  floor motion (``|d| + 1 m x |rotation|`` per frame pair, about 4 px at the working size; every
  pair valid), which holds while the walker stands and not while walking, even slowly (0.3 m/s
  is 6 cm between two 5 Hz ticks). The same view gives the same nothing, so standing at a point
  of interest for a minute costs 60 passes, not 300; a pair the flow refused or missed (a gap,
  a blank frame, a fast turn) counts as motion. A view with a marker in it keeps the 5 Hz
  passes: standing on the start or end marker of a walk, their repeated fixes are what holds
  the track there (with them at 1 Hz, or at 2-3 Hz as the hand's tremor moves the view past
  3 cm, the q-path's fused end error went 0.01 -> 0.18 m). On the 5 min bench walk (a third of
  its time standing, at the stops) the two rules together leave 761 of the 1493 passes,
  and the same 43 fixes and navigator output;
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

from runtime.values import TapeObservation
from runtime.vision.tape import MIN_CONFIDENT

__all__ = ["DUE_FRACTION", "EVERY_FRAME", "REALTIME", "StageClock", "SteadyTape", "VisionRates", "min_gap_of"]

DUE_FRACTION = 0.9  # [1] share of a stage's period after which the next frame is due
STEADY_RUN = 3  # [observations] steady tape observations in a row before the tape slows to steady_tape_hz
STEADY_CONFIDENCE = MIN_CONFIDENT  # [1] least confidence of a steady observation: the tape detector's "confident"
STEADY_TURN_RAD = math.radians(6.0)  # [rad] most change of the tape's image direction between steady observations


@dataclass(frozen=True, slots=True)
class VisionRates:
    """Stage rates of the vision pipeline (``math.inf`` = every frame).

    Attributes:
        tape_hz: tape detector [Hz]; flow_hz: optical flow [Hz]; markers_hz: ArUco + QR pass [Hz].
        markers_far_hz: the marker pass while no landmark can be in view (the caller's hint) or
            the view has not moved since the last pass [Hz]; at most ``markers_hz`` (one of its passes).
        still_view_m: the view counts as not moved while the optical flow since the last marker
            pass adds up to less than this much floor motion (0: never) [m].
        qr_gate: decode QR only when the ArUco pass saw a QR-like pattern (or ``qr_period_s`` passed).
        qr_period_s: longest time between two QR attempts on a marker pass, gate or not [s].
        still_tape_hz, still_flow_hz: the tape detector and the optical flow while the caller says
            the phone is held still (``VisionPipeline.process(still=True)``) [Hz]; at most
            ``tape_hz`` / ``flow_hz`` (one of their passes).
        steady_tape_hz: the tape detector while the tape is steady (:class:`SteadyTape`) [Hz];
            at most ``tape_hz`` (one of its passes).
    """

    tape_hz: float = 10.0
    flow_hz: float = 10.0
    markers_hz: float = 5.0
    qr_gate: bool = True
    qr_period_s: float = math.inf
    markers_far_hz: float = 1.0
    still_view_m: float = 0.03
    still_tape_hz: float = 2.0
    still_flow_hz: float = 2.0
    steady_tape_hz: float = 5.0

    def __post_init__(self) -> None:
        for name in ("tape_hz", "flow_hz", "markers_hz", "markers_far_hz", "still_tape_hz", "still_flow_hz",
                     "steady_tape_hz"):
            if not getattr(self, name) > 0:
                raise ValueError(f"VisionRates.{name} must be positive, got {getattr(self, name)}")
        if not self.still_view_m >= 0:
            raise ValueError(f"VisionRates.still_view_m must be >= 0, got {self.still_view_m}")
        if not self.qr_period_s > 0:
            raise ValueError(f"VisionRates.qr_period_s must be positive, got {self.qr_period_s}")


REALTIME = VisionRates()
EVERY_FRAME = VisionRates(math.inf, math.inf, math.inf, qr_gate=False, markers_far_hz=math.inf, still_view_m=0.0,
                          still_tape_hz=math.inf, still_flow_hz=math.inf, steady_tape_hz=math.inf)


def min_gap_of(rate_hz: float) -> float:
    """The least time between two runs of a stage at ``rate_hz`` [s] (0 for an infinite rate)."""
    return DUE_FRACTION / rate_hz if math.isfinite(rate_hz) else 0.0


class StageClock:
    """When one stage last ran; :meth:`due` says whether it runs on the frame at ``t_s``."""

    __slots__ = ("last_t_s", "min_gap_s")

    def __init__(self, rate_hz: float) -> None:
        self.min_gap_s = min_gap_of(rate_hz)
        self.last_t_s = -math.inf

    def is_due(self, t_s: float, min_gap_s: float | None = None) -> bool:
        """Whether the stage should run at ``t_s`` (without counting it as run; see :meth:`ran`).

        ``min_gap_s``: another rate's gap (:func:`min_gap_of`) instead of this clock's, counted from
        the same last run (the still-phone rates slow a stage on its own clock).
        """
        gap = t_s - self.last_t_s
        return gap >= (self.min_gap_s if min_gap_s is None else min_gap_s) or gap < 0.0  # or time went backwards

    def ran(self, t_s: float) -> None:
        """Count the stage as run at ``t_s``."""
        self.last_t_s = t_s

    def due(self, t_s: float) -> bool:
        """True (and the stage counts as run at ``t_s``) when the stage should run now."""
        gap = t_s - self.last_t_s
        if gap >= self.min_gap_s or gap < 0.0:  # as is_due, inline: this runs three times a frame
            self.last_t_s = t_s
            return True
        return False

    def reset(self) -> None:
        """Run on the next frame."""
        self.last_t_s = -math.inf


class SteadyTape:
    """Whether the tape is steady: the last ``STEADY_RUN`` observations confident, junction-free and
    in line (see the module docstring); :meth:`update` with each fresh tape observation."""

    __slots__ = ("_last_angle_rad", "_run")

    def __init__(self) -> None:
        self._run = 0
        self._last_angle_rad = math.nan

    @property
    def steady(self) -> bool:
        """The last ``STEADY_RUN`` observations were steady."""
        return self._run >= STEADY_RUN

    def update(self, tape: TapeObservation, junction: object | None) -> bool:
        """Count one fresh observation (and the junction seen with it, if any); :attr:`steady` after it."""
        angle_rad = tape.angle_rad
        turn_rad = abs(math.remainder(angle_rad - self._last_angle_rad, math.tau))  # NaN after a miss: a new run
        ok = tape.visible and tape.order_resolved and tape.confidence >= STEADY_CONFIDENCE and junction is None
        self._run = (self._run + 1 if turn_rad < STEADY_TURN_RAD else 1) if ok else 0
        self._last_angle_rad = angle_rad if ok else math.nan
        return self._run >= STEADY_RUN

    def reset(self) -> None:
        """Not steady until ``STEADY_RUN`` more steady observations."""
        self._run = 0
        self._last_angle_rad = math.nan
