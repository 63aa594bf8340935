"""Guidance settings: when and how often the navigator speaks, with NavCog / Wayfindr defaults.

Defaults: turn instructions 6 m and 2 m before a turn (NavCog's "in N feet" and "now" prompts,
metric); progress every 12 m (Wayfindr: reassure at regular intervals, 10-15 m); POIs announced
within 4 m, at most one callout every 4 s; arrival within 2 m; off the tape after 2 s without it;
wrong way after 5 m against the route by more than 120 degrees; a turn instruction only when the
walker is before the right junction with 90 % probability given the position's sigma, arrival only
when within 2 m with 80 % probability (:mod:`runtime.guidance.uncertainty`).

A venue may override any field: :meth:`GuidanceConfig.with_overrides` takes a mapping and rejects
unknown keys with the list of known ones; :func:`venue_guidance_config` reads the optional
``guidance.yaml`` beside a venue's ``venue.yaml`` (a flat mapping of field: number), until the venue
model carries such a block itself.

Example::

    >>> GuidanceConfig().with_overrides({"turn_far_m": 8}).turn_far_m
    8.0
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from pathlib import Path

import yaml

from runtime.errors import UsageError
from runtime.venue.yamlsrc import MAX_BYTES

__all__ = ["GUIDANCE_FILE", "GuidanceConfig", "venue_guidance_config"]

GUIDANCE_FILE = "guidance.yaml"


@dataclass(frozen=True, slots=True)
class GuidanceConfig:
    """When the navigator speaks. Distances along the route [m], times [s], angles [deg]."""

    turn_far_m: float = 6.0  # [m] "In 6 metres, turn left"
    turn_near_m: float = 2.0  # [m] "Turn left now"
    combine_turns_m: float = 5.0  # [m] a second turn this soon after the first is announced with it
    straight_deg: float = 22.5  # [deg] below this a node is passed straight on (no turn prompt)
    progress_every_m: float = 12.0  # [m] residual-distance reassurance interval
    progress_min_residual_m: float = 6.0  # [m] no progress prompt this close to the end
    poi_min_interval_s: float = 4.0  # [s] between a spoken message and a POI callout
    arrive_m: float = 2.0  # [m] residual distance that counts as arrived
    off_tape_after_s: float = 2.0  # [s] tape out of view before "The tape is ... to your left"
    off_tape_repeat_s: float = 6.0  # [s] repeat the off-tape hint while still off
    tape_debounce_s: float = 0.3  # [s] a tape in/out change must last this long for the haptic state
    wrong_way_deg: float = 120.0  # [deg] heading against the route by more than this ...
    wrong_way_m: float = 5.0  # [m] ... for this far walked
    reroute_m: float = 1.0  # [m] on another branch this far from the route: new route
    p_right_junction: float = 0.9  # [-] a turn prompt needs this probability of being before the right junction
    p_arrived: float = 0.8  # [-] "You have arrived" needs this probability of being within arrive_m
    marker_repeat_s: float = 20.0  # [s] the same marker is not read out again within this

    @property
    def straight_rad(self) -> float:
        """:attr:`straight_deg` in radians."""
        return math.radians(self.straight_deg)

    @property
    def wrong_way_rad(self) -> float:
        """:attr:`wrong_way_deg` in radians."""
        return math.radians(self.wrong_way_deg)

    def with_overrides(self, overrides: Mapping[str, object] | None, where: str | None = None) -> GuidanceConfig:
        """A copy with the given fields replaced (numbers only).

        Raises:
            UsageError: an unknown key or a value that is not a non-negative number.
        """
        if not overrides:
            return self
        known = {f.name for f in fields(self)}
        changes: dict[str, float] = {}
        for key, value in overrides.items():
            if key not in known:
                raise UsageError(f"unknown guidance setting {key!r}", where=where,
                                 hint=f"known settings: {', '.join(sorted(known))}")
            if isinstance(value, bool) or not isinstance(value, (int, float)) or value < 0 or math.isnan(value):
                raise UsageError(f"guidance setting {key!r} must be a non-negative number, not {value!r}", where=where)
            changes[key] = float(value)
        return replace(self, **changes)


def venue_guidance_config(venue_yaml: str | os.PathLike) -> GuidanceConfig:
    """The defaults with the overrides of ``guidance.yaml`` beside ``venue_yaml``, if there is one.

    Raises:
        UsageError: the file is not YAML, not a mapping, or has unknown keys or bad values.
    """
    path = Path(venue_yaml).with_name(GUIDANCE_FILE)
    if not path.is_file():
        return GuidanceConfig()
    try:
        raw = path.read_bytes()
        if len(raw) > MAX_BYTES:  # the venue files' cap: a settings file this big is not one
            raise UsageError(f"the guidance settings are {len(raw)} bytes, more than the {MAX_BYTES} a venue "
                             "file may have", where=str(path), hint="keep only 'setting: number' lines in it")
        data = yaml.safe_load(raw.decode("utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise UsageError(f"cannot read the guidance settings: {exc}", where=str(path)) from None
    if data is None:
        return GuidanceConfig()
    if not isinstance(data, Mapping):
        raise UsageError("guidance settings must be a mapping of setting: number", where=str(path),
                         hint="e.g. 'turn_far_m: 8'")
    return GuidanceConfig().with_overrides(data, where=str(path))
