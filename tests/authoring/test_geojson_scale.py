"""GeoJSON import of many tapes (issue 24 F8, issue 23): neighbours from an STRtree and nodes from a
grid, not every pair: 3 969 short disjoint lines (> 400 s before) import in seconds, and crossings
still become junctions."""

from __future__ import annotations

from authoring.geojson_import import geojson_to_venue

LOCAL = {"arianna": {"frame": "local-metres"}}


def _fc(lines):
    return {"type": "FeatureCollection", **LOCAL, "features": [
        {"type": "Feature", "geometry": {"type": "LineString", "coordinates": c}, "properties": {}} for c in lines]}


def test_many_short_disjoint_lines_import():
    lines = [[[3.0 * i, 2.0 * j], [3.0 * i + 1.5, 2.0 * j + 0.5]] for i in range(63) for j in range(63)]
    v = geojson_to_venue(_fc(lines), "many")
    assert len(v.edges) == 3969 and len(v.nodes) == 7938
    assert {n.kind for n in v.nodes} == {"end"}


def test_a_grid_of_crossing_lines_is_cut_at_every_crossing():
    n = 40  # 40 horizontal and 40 vertical lines: 1 600 crossings
    lines = [[[0.0, 2.0 * k + 1.0], [2.0 * n, 2.0 * k + 1.0]] for k in range(n)]
    lines += [[[2.0 * k + 1.0, 0.0], [2.0 * k + 1.0, 2.0 * n]] for k in range(n)]
    v = geojson_to_venue(_fc(lines), "grid")
    kinds = [nd.kind for nd in v.nodes]
    assert kinds.count("junction") == n * n and kinds.count("end") == 4 * n
    assert len(v.edges) == 2 * n * (n + 1)
