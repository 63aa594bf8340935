"""Fusion: the 5-state EKF tracker (paper section VI) and the tracking pipeline around it.

* :mod:`runtime.fusion.models`: motion and measurement models with analytic Jacobians;
* :mod:`runtime.fusion.ekf`: filterpy's ``ExtendedKalmanFilter`` behind a typed, gated wrapper;
* :mod:`runtime.fusion.config`: :class:`TrackerConfig`, every noise and gate parameter;
* :mod:`runtime.fusion.tracker`: :class:`Tracker`, PDR + vision + markers -> :class:`runtime.values.Pose`;
* :mod:`runtime.fusion.pipeline`: recording/simulator stream -> vision -> tracker;
* :mod:`runtime.fusion.accuracy`: checkpoint and end errors against ground truth.
"""

from runtime.fusion.config import TrackerConfig
from runtime.fusion.ekf import Ekf
from runtime.fusion.tracker import MODES, Tracker, TrackerStats, left_color_flipped

__all__ = ["TrackerConfig", "Tracker", "TrackerStats", "Ekf", "MODES", "left_color_flipped"]
