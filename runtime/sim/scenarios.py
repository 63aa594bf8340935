"""Scenario presets: the paper's experiments (section VII) and the demo walk, on the bundled venues.

* ``s-path``: roma-tre-lab, the ~10 m S-shaped path (two opposite bends), start to end;
* ``q-path``: roma-tre-lab, the 6.5 m square loop walked five times without stops (130 m);
* ``outdoor``: farm-cultural-park, the 76 m painted path from the entrance to the back square;
* ``demo``: demo-museum, from the main entrance to the cafe (past the QR entrance marker and the
  hall and east-corridor ArUco markers), stopping at points of interest on the way.

All start with the paper's 10 s of standing still (:class:`SimConfig` default) and use the
Galaxy S6 setting: IMU at 100 Hz, camera at 20 Hz, 192x144.

:data:`WALKERS` are walker profiles spanning the issue's ranges (step 0.5-0.8 m, cadence
1.5-2.1 Hz, phone at 0.9-1.3 m, pitch 0-40 deg); ``SimConfig().with_(**WALKERS["slow"])``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from runtime.errors import UsageError
from runtime.sim.config import SimConfig

__all__ = ["Scenario", "SCENARIOS", "WALKERS", "get_scenario", "walker_profile"]

#: walker profile name -> SimConfig changes
WALKERS: dict[str, dict[str, float]] = {
    "average": {},
    "slow": {"step_length_m": 0.5, "cadence_hz": 1.5, "weinberg_beta_m": 0.42, "phone_height_m": 0.95, "pitch_deg": 35.0,
             "tremor_deg": 0.5},
    "brisk": {"step_length_m": 0.8, "cadence_hz": 2.1, "weinberg_beta_m": 0.52, "phone_height_m": 1.25, "pitch_deg": 10.0},
    "child": {"step_length_m": 0.5, "cadence_hz": 2.0, "weinberg_beta_m": 0.40, "phone_height_m": 0.9, "pitch_deg": 25.0},
    "flat": {"pitch_deg": 0.0},
    "tilted": {"pitch_deg": 40.0},
}


@dataclass(frozen=True, slots=True)
class Scenario:
    """A named walk: venue id, waypoints, laps and the settings it runs with."""

    venue_id: str
    waypoints: tuple[str, ...]
    laps: int = 1
    config: SimConfig = field(default_factory=SimConfig)
    description: str = ""

    def settings(self) -> SimConfig:
        """The scenario's configuration with its lap count."""
        return self.config.with_(laps=self.laps)


SCENARIOS: dict[str, Scenario] = {
    "s-path": Scenario("roma-tre-lab", ("s_start", "s_end"), 1, SimConfig(),
                       "paper Fig. 7: the ~10 m S path in the motion-capture lab"),
    "q-path": Scenario("roma-tre-lab", ("q_corner_a", "q_corner_b", "q_corner_c", "q_corner_d", "q_corner_a"), 5,
                       SimConfig(stop_at_pois=False), "paper Fig. 8: the square loop, 5 laps, 130 m, no stops"),
    "outdoor": Scenario("farm-cultural-park", ("entrance", "back_square"), 1, SimConfig(),
                        "paper Fig. 9: the 76 m outdoor path at Farm Cultural Park"),
    "demo": Scenario("demo-museum", ("entrance", "cafe"), 1, SimConfig(stop_at_pois=True),
                     "demo museum: main entrance to the cafe, stopping at points of interest"),
}


def walker_profile(name: str) -> dict[str, float]:
    """The SimConfig changes of walker profile ``name`` (UsageError listing them otherwise)."""
    try:
        return dict(WALKERS[name])
    except KeyError:
        raise UsageError(f"no walker profile {name!r}", hint=f"use one of {', '.join(WALKERS)}") from None


def get_scenario(name: str) -> Scenario:
    """The preset called ``name`` (UsageError listing the presets otherwise)."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise UsageError(f"no scenario {name!r}", hint=f"use one of {', '.join(SCENARIOS)}") from None
