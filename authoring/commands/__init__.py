"""Authoring commands, imported lazily by :mod:`runtime.cli`."""
