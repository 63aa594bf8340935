"""The navigator end to end: tracker + map matcher + guidance over a walk, its accuracy and plot.

* :mod:`runtime.nav.navigator`: :class:`Navigator` (sensor items in, guidance events out).
* :mod:`runtime.nav.accuracy`: along/cross-track, end error and turn-timing against ground truth.
* :mod:`runtime.nav.plot`: PNG of truth, PDR-only and fused tracks on the venue map.
"""
