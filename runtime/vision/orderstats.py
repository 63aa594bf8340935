"""Order statistics of small 1-D arrays without numpy's per-call overhead.

The tape detectors take a few medians per frame of arrays of tens to hundreds of values, where
``np.median``'s argument handling and NaN checks cost more than the partition itself. The value is
``np.median``'s: the middle order statistic, or for an even count the mean of the two middle ones
computed in the array's own dtype (``(a + b) / 2`` on numpy scalars, as ``np.mean`` of the pair).
"""

from __future__ import annotations

import numpy as np

__all__ = ["median"]


def median(values: np.ndarray) -> float:
    """``float(np.median(values))`` of a non-empty 1-D float array without NaNs."""
    n = values.shape[0]
    mid = n // 2
    if n % 2:
        return float(np.partition(values, mid)[mid])
    part = np.partition(values, (mid - 1, mid))
    return float((part[mid - 1] + part[mid]) / 2)
