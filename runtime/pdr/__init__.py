"""Pedestrian dead reckoning: activity, steps, heading and Weinberg step length (paper section V).

``Pdr(config).update(sample)`` turns IMU samples into :class:`runtime.values.StepEvent` and
:class:`runtime.values.ActivityChange` values; the tracker reads the integrated heading change
with ``pop_heading_change_rad()``. ``detect_steps(samples)`` is the batch helper.
"""

from runtime.pdr.activity import ActivityClassifier, ActivityConfig
from runtime.pdr.gravity import GravityEstimator
from runtime.pdr.heading import HeadingIntegrator
from runtime.pdr.pdr import Pdr, PdrConfig, detect_steps
from runtime.pdr.steps import StepConfig, StepDetector
from runtime.pdr.weinberg import fit_beta, step_length_m, walked_distance_m, weinberg_u2

__all__ = [
    "Pdr",
    "PdrConfig",
    "detect_steps",
    "ActivityClassifier",
    "ActivityConfig",
    "GravityEstimator",
    "HeadingIntegrator",
    "StepConfig",
    "StepDetector",
    "fit_beta",
    "step_length_m",
    "walked_distance_m",
    "weinberg_u2",
]
