"""Hostile GeoJSON and marker requests (issue 24: F8, F15, F16, F17)."""

from __future__ import annotations

import json

from tests.hostile.hostile_helpers import REPO, run_cli


def _collection(coords: list, frame: str = "local-metres") -> dict:
    return {"type": "FeatureCollection", "arianna": {"frame": frame},
            "features": [{"type": "Feature", "properties": {}, "geometry": {"type": "LineString", "coordinates": coords}}]}


def test_f15_a_line_of_more_vertices_than_a_tape_may_have_is_refused_before_writing(tmp_path):
    src = tmp_path / "long.geojson"
    src.write_text(json.dumps(_collection([[k * 0.01, 0.0] for k in range(20_000)])))
    r = run_cli("import-geojson", src, "--out", tmp_path / "v", watch=tmp_path)
    r.assert_clean_error(2, "19998 points", "more than the 10000", "simplify")
    assert not (tmp_path / "v").exists()


def test_f8_many_short_disjoint_lines_import_within_a_cpu_budget(tmp_path):
    """961 short disjoint lines took 34 s (1 936: 117 s, 3 969: > 400 s) when every pair of lines was
    compared; 15 s of CPU is the limit here (it takes ~2 s with its validation: neighbours from an
    STRtree, nodes from a grid)."""
    lines = [[[3.0 * i, 2.0 * j], [3.0 * i + 1.5, 2.0 * j + 0.5]] for i in range(31) for j in range(31)]
    src = tmp_path / "many.geojson"
    src.write_text(json.dumps({"type": "FeatureCollection", "arianna": {"frame": "local-metres"}, "features": [
        {"type": "Feature", "properties": {}, "geometry": {"type": "LineString", "coordinates": c}} for c in lines]}))
    r = run_cli("import-geojson", src, "--out", tmp_path / "v", cpu_s=15, timeout_s=120, watch=tmp_path)
    assert r.rc == 0 and "Traceback" not in r.text, (r.rc, r.text[-2000:])  # killed by the CPU limit: rc < 0
    assert "1922 nodes, 961 tapes" in r.out


def test_f16_an_unknown_frame_is_refused_not_taken_as_wgs84(tmp_path):
    src = tmp_path / "mars.geojson"
    src.write_text(json.dumps(_collection([[0, 0], [1000, 1]], frame="mars-km")))
    r = run_cli("import-geojson", src, "--out", tmp_path / "v")
    r.assert_clean_error(2, "'mars-km'", "WGS84", "local-metres")
    assert not (tmp_path / "v").exists()


def test_f17_a_png_sheet_at_2400_dpi_on_a3_is_refused_up_front(tmp_path):
    r = run_cli("markers", REPO / "venues" / "demo-museum", "--out", tmp_path / "m.png", "--dpi", "2400",
                "--paper", "a3", mem_mb=1024, watch=tmp_path)
    r.assert_clean_error(2, "2400 dpi", "pixels", "--dpi")
    assert not r.created


def test_f17_the_same_request_as_pdf_is_vector_and_bounded(tmp_path):
    r = run_cli("markers", REPO / "venues" / "demo-museum", "--out", tmp_path / "m.pdf", "--dpi", "2400",
                "--paper", "a3", mem_mb=1024, watch=tmp_path)
    assert r.rc == 0 and "Traceback" not in r.text, r.text[-2000:]
    assert r.created == {"m.pdf"}
