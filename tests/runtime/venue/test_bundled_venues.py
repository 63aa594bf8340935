"""The bundled venues validate cleanly and have what the issue asks of each."""

from __future__ import annotations

import math
from pathlib import Path

import networkx as nx
import pytest

from runtime.venue.graph import VenueGraph
from runtime.venue.loader import check_venue, load_venue
REPO_ROOT = Path(__file__).resolve().parents[3]
VENUES_DIR = REPO_ROOT / "venues"


@pytest.mark.parametrize("name", ["roma-tre-lab", "farm-cultural-park", "demo-museum", "civic-library"])
def test_bundled_venue_has_no_errors_and_no_warnings(name: str):
    venue, problems = check_venue(VENUES_DIR / name)
    assert venue is not None and venue.id == name
    assert [str(p) for p in problems] == []


@pytest.mark.parametrize("name", ["roma-tre-lab", "farm-cultural-park", "demo-museum"])
def test_markers_sit_on_the_tape_and_pois_beside_it(name: str):
    g = VenueGraph(load_venue(VENUES_DIR / name))
    for lm in g.venue.landmarks:
        assert g.nearest(lm.x_m, lm.y_m).distance_m <= 0.1, lm.id
    for p in g.venue.pois:
        d = g.nearest(p.x_m, p.y_m).distance_m
        assert d == pytest.approx(0.0, abs=1e-9) if p.edge else 0.3 <= d <= 0.5, (p.id, d)


def test_roma_tre_lab_has_the_s_path_and_the_130_m_q_path():
    g = VenueGraph(load_venue(VENUES_DIR / "roma-tre-lab"))
    s = g.route("s_start", "s_end")
    assert 9.5 <= s.length_m <= 10.5 and len(g.venue.edge("s_first_bend").points) >= 3
    loop = sum(g.length(e) for e in ("q_south", "q_east", "q_north", "q_west"))
    assert 5 * loop == pytest.approx(130.0)
    assert nx.is_connected(g.graph)
    assert {"Lab door", "OptiTrack desk"} <= {p.name for p in g.venue.pois}


def test_farm_cultural_park_is_an_outdoor_76_m_path_with_markers_at_ends_and_turns():
    g = VenueGraph(load_venue(VENUES_DIR / "farm-cultural-park"))
    v = g.venue
    assert g.total_length_m == pytest.approx(76.0, abs=1.0)
    assert all(e.environment == "outdoor" and e.surface == "pavement" for e in v.edges)
    assert v.geo is not None and abs(v.geo.lat_deg - 37.312) < 0.01 and abs(v.geo.lon_deg - 13.658) < 0.01
    r = g.route("entrance", "back_square")
    turning = [t.node_id for t in r.turns if abs(t.angle_rad) > math.radians(22.5)]
    assert len(turning) >= 3
    for node_id in ["entrance", "back_square", *turning]:
        n = v.node(node_id)
        assert min(math.dist((n.x_m, n.y_m), (lm.x_m, lm.y_m)) for lm in v.landmarks) <= 1.0, node_id
    assert sum(p.category == "artwork" and len(p.description) > 40 for p in v.pois) >= 3


def test_demo_museum_is_a_realistic_museum():
    g = VenueGraph(load_venue(VENUES_DIR / "demo-museum"))
    v = g.venue
    degrees = dict(g.graph.degree())
    assert 3 in degrees.values() and 4 in degrees.values()  # a T and an X junction
    assert nx.cycle_basis(nx.Graph(g.graph))  # a loop, so routes have alternatives
    assert 150.0 <= g.total_length_m <= 250.0
    assert sum(len(p.description) > 30 for p in v.pois) >= 8 and len(v.destinations) >= 4
    junctions = [n for n, d in degrees.items() if d >= 3]
    for node_id in junctions:
        n = v.node(node_id)
        near = [lm for lm in v.landmarks if math.dist((n.x_m, n.y_m), (lm.x_m, lm.y_m)) <= 1.0]
        assert any(lm.kind == "aruco" and lm.dictionary == "DICT_4X4_50" and lm.size_m == 0.15 for lm in near), node_id
    qr = [lm for lm in v.landmarks if lm.kind == "qr"]
    assert len(qr) >= 2 and all(lm.payload.startswith("arianna:demo-museum:entrance-") and lm.size_m == 0.2 for lm in qr)
    for lm in qr:  # at an entrance: near an end node
        assert any(degrees[n.id] == 1 and math.dist((n.x_m, n.y_m), (lm.x_m, lm.y_m)) <= 1.0 for n in v.nodes)


def test_demo_museum_route_length_matches_the_geometry():
    g = VenueGraph(load_venue(VENUES_DIR / "demo-museum"))
    r = g.route("entrance", "Cafe")
    assert r.length_m == pytest.approx(10.0 + 15.0 + 11.0)  # straight tapes along the plan
    assert g.route_polyline(r).length == pytest.approx(r.length_m)


def test_the_complete_example_in_venues_readme_is_valid(tmp_path: Path):
    text = (VENUES_DIR / "README.md").read_text()
    example = text.split("```yaml\n", 1)[1].split("```", 1)[0]
    (tmp_path / "venue.yaml").write_text(example)
    venue, problems = check_venue(tmp_path)
    assert venue is not None and venue.id == "small-gallery" and [str(p) for p in problems] == []
    assert {e.id for e in venue.edges if not e.bidirectional} == {"to_back"}
    assert VenueGraph(venue).route("door", "statue").length_m == pytest.approx(17.0)


def test_every_bundled_venue_travels_with_a_wheel():
    """Each venues/<id>/ file is listed in pyproject's data-files, under the folder find_venue searches."""
    import sys
    import tomllib

    from runtime.venue.loader import venue_roots

    data_files = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["data-files"]
    for folder in sorted(p for p in VENUES_DIR.iterdir() if p.is_dir()):
        files = sorted(str(f.relative_to(REPO_ROOT)) for f in folder.rglob("*") if f.is_file())
        assert data_files.get(f"share/arianna/venues/{folder.name}") == files, folder.name
    assert Path(sys.prefix) / "share" / "arianna" / "venues" in venue_roots()


def test_a_venue_id_is_found_under_the_installed_share_folder(tmp_path, monkeypatch):
    import sys

    from runtime.venue.loader import find_venue

    share = tmp_path / "share" / "arianna" / "venues" / "only-installed"
    share.mkdir(parents=True)
    (share / "venue.yaml").write_text("x")
    monkeypatch.setattr(sys, "prefix", str(tmp_path))
    monkeypatch.chdir(tmp_path)
    assert find_venue("only-installed") == share / "venue.yaml"
