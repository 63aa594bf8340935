"""Pause Python's cyclic garbage collector while a big structure is built.

Building a venue makes about a million objects that all stay alive (the YAML node tree, then
the data, the venue's elements, the graph's dicts, shapely geometries). Python's collector runs
every 700 new container objects and, every so often, walks every live object: on a 50 000-tape
campus it took most of the time (libyaml's compose 5.2 s with it, 1.5 s without; graph build
3.8 s -> 1.8 s). Nothing these builders make is cyclic garbage, so the collector finds nothing
to free there; pausing it changes no result, only when (not whether) other garbage is freed.
"""

from __future__ import annotations

import functools
import gc
from contextlib import contextmanager
from typing import Callable, Iterator, TypeVar

__all__ = ["gc_paused", "without_gc"]

F = TypeVar("F", bound=Callable)


@contextmanager
def gc_paused() -> Iterator[None]:
    """The collector off inside (nested or not); on again after, if it was on before."""
    was_on = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_on:
            gc.enable()


def without_gc(fn: F) -> F:
    """Decorator: ``fn`` runs inside :func:`gc_paused`."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with gc_paused():
            return fn(*args, **kwargs)

    return wrapper  # type: ignore[return-value]
