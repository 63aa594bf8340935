"""Online map matching of the fused pose onto the tape graph (an HMM, as in Newson & Krumm).

* :mod:`runtime.mapmatch.distances`: cached shortest distances between tape positions.
* :mod:`runtime.mapmatch.hmm`: :class:`MapMatcher` and :class:`MapMatchConfig`.
"""

from runtime.mapmatch.hmm import MapMatchConfig, MapMatcher

__all__ = ["MapMatchConfig", "MapMatcher"]
