"""The fusion imports filterpy's EKF without scipy.stats (start-up), and filterpy.stats still works."""

from __future__ import annotations

import subprocess
import sys

from tests.conftest import REPO_ROOT

PROBE = """
import sys
import runtime.fusion.ekf as ekf
import filterpy.kalman
assert ekf.ExtendedKalmanFilter is filterpy.kalman.ExtendedKalmanFilter
print("stats before use:", "scipy.stats" in sys.modules)
import numpy as np
from filterpy.stats import logpdf  # the stand-in's: imports the real module on use
value = logpdf(np.array([0.3, -0.2]), cov=np.array([[1.0, 0.2], [0.2, 2.0]]))
import filterpy.stats, scipy.stats
real = scipy.stats.multivariate_normal(mean=[0.0, 0.0], cov=[[1.0, 0.2], [0.2, 2.0]]).logpdf([0.3, -0.2])
print("stats after use:", "scipy.stats" in sys.modules, value == real, filterpy.stats.logpdf is not logpdf)
print("gaussian:", filterpy.stats.gaussian(0.5, 0.0, 1.0) == scipy.stats.norm(0.0, 1.0).pdf(0.5))
"""


def test_the_ekf_imports_without_scipy_stats_and_filterpy_stats_still_works():
    out = subprocess.run([sys.executable, "-c", PROBE], cwd=REPO_ROOT, capture_output=True, text=True,
                         timeout=120, env=None, check=True).stdout
    assert out.splitlines() == ["stats before use: False", "stats after use: True True True", "gaussian: True"]
