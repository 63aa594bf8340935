"""What the tracker did with its inputs: updates used, gated and refused per measurement kind."""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["TrackerStats"]


@dataclass(frozen=True)
class TrackerStats:
    """What the tracker did with its inputs.

    Attributes:
        used, gated, invalid: updates per measurement kind ("heading", "cross_track", "flow",
            "marker", "junction", "quantized_heading", "quantized_side"): applied, refused by the
            Mahalanobis gate, refused as non-finite.
        steps: steps detected; imu_dropped: IMU samples dropped (time not increasing, NaN);
        imu_gaps: gaps in the IMU stream longer than the PDR's ``max_gap_s``.
    """

    used: dict[str, int] = field(default_factory=dict)
    gated: dict[str, int] = field(default_factory=dict)
    invalid: dict[str, int] = field(default_factory=dict)
    steps: int = 0
    imu_dropped: int = 0
    imu_gaps: int = 0

    @property
    def total_gated(self) -> int:
        """Updates refused by the gate, all kinds together."""
        return sum(self.gated.values())

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {"used": dict(self.used), "gated": dict(self.gated), "invalid": dict(self.invalid),
                "steps": self.steps, "imu_dropped": self.imu_dropped, "imu_gaps": self.imu_gaps}
