"""Vision: tape direction and lateral offset, optical-flow speed, ArUco and QR marker fixes.

Modules (each one idea): :mod:`colors` (HSV models per tape colour), :mod:`floorgrid` (per-pixel
floor coordinates and floor moments), :mod:`stages` (the paper's Table 1 stages, separately
callable), :mod:`tape_color`, :mod:`tape_geometric`, :mod:`junction`, :mod:`tape` (the
:class:`TapeDetector` with the colour, geometric and mixed schemes).
"""
