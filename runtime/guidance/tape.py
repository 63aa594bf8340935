"""Tape guidance from what the camera sees: the on-tape vibration and the off-tape hints.

The vibration follows the camera alone: ``on_tape`` / ``tape_lost`` (haptic only) when the
camera's tape visibility changes and the change lasts ``tape_debounce_s``. Without a camera
(PDR-only, ``visible`` None) there is no tape state and nothing is said about the tape.

Once the tape has been lost (the debounced state) for ``off_tape_after_s``, repeated every
``off_tape_repeat_s`` while still lost:

* the camera measured the tape's offset within the last ``SEEN_WITHIN_S`` (a worn stretch gives
  single frames with the tape at the edge of the view): "The tape is 20 centimetres to your left",
  from that measured offset (+ right of the camera's floor point);
* else "Tape lost: sweep slowly left and right", with "starting to your left" when the pose is
  at least ``SWEEP_HINT_M`` off the matched tape (the pose gives the direction to sweep first,
  never a distance: after seconds without the camera it may be metres off);

and "You are back on the tape." when the camera has it again.

Example::

    >>> from runtime.guidance.config import GuidanceConfig
    >>> guide = TapeGuide(GuidanceConfig())
    >>> [k for k, _, _ in guide.update(0.0, True, None, "")]
    ['on_tape']
"""

from __future__ import annotations

import math

from runtime.guidance import phrases
from runtime.guidance.config import GuidanceConfig
from runtime.values import MapMatch, Pose, TapeObservation

__all__ = ["ACROSS_DEG", "SEEN_WITHIN_S", "SWEEP_HINT_M", "TapeGuide", "tape_side"]

SEEN_WITHIN_S = 1.0  # [s] a camera offset this recent may be spoken as a distance
ACROSS_DEG = 60.0  # [deg] heading this far off the tape's direction: the walker faces across it
SWEEP_HINT_M = 0.3  # [m] the pose this far off the matched tape: say which way to sweep first
EPS_S = 1e-6  # [s]


class TapeGuide:
    """The tape state and its hints for one walk (see the module docstring)."""

    def __init__(self, config: GuidanceConfig, lang: str = "en") -> None:
        self.config = config
        self.lang = lang
        self.state: bool | None = None  # debounced camera visibility (None: not known yet)
        self._candidate: tuple[bool, float] | None = None
        self._lost_since_s: float | None = None
        self._told_s: float | None = None
        self._seen: tuple[float, float] | None = None  # (t_s, offset_m + right) of the last camera offset

    def update(self, t_s: float, visible: bool | None, seen: TapeObservation | None,
               sweep_side: str) -> list[tuple[str, str, dict]]:
        """The (kind, text, extra) events due at ``t_s``.

        Args:
            visible: the camera sees the tape now (None: no camera).
            seen: the camera's last tape observation (its offset is used when recent).
            sweep_side: "left"/"right" where the pose puts the tape (``SWEEP_HINT_M`` or more
                off it), else "".
        """
        if visible is None:
            return []
        offset_m = getattr(seen, "offset_m", math.nan) if seen is not None and seen.visible else math.nan
        if math.isfinite(offset_m):
            self._seen = (seen.t_s, offset_m)
        cfg, out = self.config, []
        if self._candidate is None or self._candidate[0] != visible:
            self._candidate = (visible, t_s)
        if self.state != visible and (self.state is None or t_s - self._candidate[1] >= cfg.tape_debounce_s - EPS_S):
            self.state = visible
            out.append(("on_tape" if visible else "tape_lost", "", {}))
            if not visible:
                self._lost_since_s = self._candidate[1]
        if self.state:
            if self._told_s is not None:
                out.append(("back_on_tape", phrases.say(phrases.BACK_ON_TAPE, self.lang), {}))
            self._lost_since_s = self._told_s = None
            return out
        if self._lost_since_s is None or t_s - self._lost_since_s < cfg.off_tape_after_s - EPS_S:
            return out
        if self._told_s is not None and t_s - self._told_s < cfg.off_tape_repeat_s - EPS_S:
            return out
        self._told_s = t_s
        if self._seen is not None and t_s - self._seen[0] <= SEEN_WITHIN_S + EPS_S:
            side = "left" if self._seen[1] < 0 else "right"
            dist_m = abs(self._seen[1])
            out.append(("off_tape", phrases.off_tape_text(side, dist_m, self.lang), {"side": side, "distance_m": dist_m,
                                                                         "source": "camera"}))
        else:
            out.append(("off_tape", phrases.tape_lost_text(sweep_side, self.lang), {"side": sweep_side, "source": "pose"}))
        return out


def tape_side(pose: Pose, match: MapMatch) -> str:
    """Where the matched tape is for the walker: left/right of the way they walk along it, or,
    when they face across it (more than ``ACROSS_DEG`` off its direction), ahead/behind/left/right
    of their heading."""
    bearing = match.bearing_rad
    if abs(math.remainder(pose.heading_rad - bearing, 2.0 * math.pi)) > math.pi / 2:
        bearing += math.pi  # walking the tape to->from
    pose_xy, tape_xy = (pose.x_m, pose.y_m), (match.x_m, match.y_m)
    if abs(math.remainder(pose.heading_rad - bearing, 2.0 * math.pi)) <= math.radians(ACROSS_DEG):
        return phrases.lateral_side(bearing, pose_xy, tape_xy, min_m=0.0) or "left"
    return phrases.side_of(pose.heading_rad, pose_xy, tape_xy)
