"""Helpers shared by the fuzz tests of the venue YAML and GeoJSON readers."""

from __future__ import annotations

from collections.abc import Iterator


def doc_paths(doc, prefix: tuple = ()) -> Iterator[tuple]:
    """Every key path into a nested JSON/YAML document (dict keys and list indices), root first."""
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from doc_paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from doc_paths(v, (*prefix, i))
