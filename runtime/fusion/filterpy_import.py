"""filterpy's ``ExtendedKalmanFilter``, imported without ``scipy.stats``.

``filterpy.kalman`` imports every filter it has, and each of them imports ``logpdf`` from
``filterpy.stats``, which imports ``scipy.stats`` at its top: about 1-2 s of CPU in every process
that fuses (measured with ``python -X importtime``; half of a command's start-up), for a function
only the filters' ``log_likelihood`` properties call. The fusion never reads them (it gates with
its own Mahalanobis distance, :mod:`runtime.fusion.ekf`).

So before filterpy is imported, ``filterpy.stats`` is registered as a stand-in module whose
``logpdf`` and every other attribute import the real ``filterpy.stats`` on first use, and
replace the stand-in with it: any code that uses ``filterpy.stats`` gets the real functions, just
later. Nothing is re-implemented; the EKF is filterpy's own class. When ``filterpy.stats`` was
imported already (or filterpy itself, whose ``__init__`` imports it), nothing is done.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import Any

__all__ = ["ExtendedKalmanFilter", "real_filterpy_stats"]

_NAME = "filterpy.stats"


def real_filterpy_stats() -> types.ModuleType:
    """The real ``filterpy.stats`` (imported now if only the stand-in is there)."""
    mod = sys.modules.get(_NAME)
    if mod is not None and not getattr(mod, "_arianna_stand_in", False):
        return mod
    sys.modules.pop(_NAME, None)
    real = importlib.import_module(_NAME)
    parent = sys.modules.get("filterpy")
    if parent is not None:  # ``filterpy.stats`` as an attribute is the real module from now on
        parent.stats = real  # type: ignore[attr-defined]
    return real


def _install_stand_in() -> None:
    if _NAME in sys.modules or "filterpy" in sys.modules:
        return  # too late (or done): filterpy's __init__ imports its stats itself
    from importlib.util import find_spec

    spec = find_spec("filterpy")  # where it is, without importing it
    if spec is None or not spec.submodule_search_locations:
        return
    stand_in = types.ModuleType(_NAME, "filterpy.stats, imported on first use (runtime.fusion.filterpy_import)")
    stand_in._arianna_stand_in = True  # type: ignore[attr-defined]
    stand_in.__path__ = [f"{p}/stats" for p in spec.submodule_search_locations]  # its submodules still import
    stand_in.__package__ = _NAME

    def logpdf(*args: Any, **kwargs: Any) -> Any:
        return real_filterpy_stats().logpdf(*args, **kwargs)

    def __getattr__(name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(real_filterpy_stats(), name)

    stand_in.logpdf = logpdf  # type: ignore[attr-defined]
    stand_in.__getattr__ = __getattr__  # type: ignore[attr-defined]
    sys.modules[_NAME] = stand_in


_install_stand_in()
from filterpy.kalman import ExtendedKalmanFilter  # noqa: E402 -- after the stand-in
