"""ARIANNA navigation runtime: venue model, sensor streams, vision, PDR, fusion, map matching, guidance.

The runtime never imports :mod:`authoring` or Textual; authoring builds on it.
"""

__version__ = "0.1.0"
