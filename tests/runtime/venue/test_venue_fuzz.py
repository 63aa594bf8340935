"""The loader never lets anything but the project's own errors escape, whatever it is fed.

Random documents, mutated copies of a valid venue, mutated text, random bytes and a few
hand-picked nasties (deep nesting, huge numbers, NaN, alias bombs, binary garbage, a huge file).
Hypothesis runs derandomized with a bounded number of examples so the test is fast and repeatable.
"""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from runtime.errors import AriannaError, Problem
from runtime.venue.graph import VenueGraph
from runtime.venue.loader import parse_venue, read_venue
from runtime.venue.validate import validate_venue
from tests.fuzz_helpers import doc_paths

GOOD = (Path(__file__).parent / "fixtures" / "good.yaml").read_text()
BASE = yaml.safe_load(GOOD)
FUZZ = settings(max_examples=150, derandomize=True, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

scalars = st.one_of(
    st.none(), st.booleans(), st.integers(), st.integers(min_value=10**300, max_value=10**400),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=20),
    st.sampled_from(["a", "b", "ab", "DICT_4X4_50", "aruco", "qr", "left", "blue", "red", "", "x", "nodes"]),
)
documents = st.recursive(scalars, lambda kids: st.one_of(
    st.lists(kids, max_size=5), st.dictionaries(st.one_of(st.text(max_size=8), st.sampled_from(
        ["id", "x", "y", "from", "to", "points", "kind", "nodes", "edges", "pois", "landmarks"])), kids, max_size=5),
), max_leaves=25)


def _exercise(data: bytes | str) -> list[Problem]:
    """Parse, validate and (when clean) build the graph: the whole path a command takes."""
    try:
        venue, problems, broken = parse_venue(data, "fuzz.yaml")
        if venue is not None:
            problems = problems + validate_venue(venue, broken=broken)
            if not any(p.severity == "error" for p in problems):
                g = VenueGraph(venue)
                for n in venue.nodes[:2]:
                    g.resolve(n.id)
    except AriannaError:
        return []
    assert all(isinstance(p, Problem) and p.severity in ("error", "warning") for p in problems)
    return problems


@FUZZ
@given(documents)
def test_random_documents(doc):
    _exercise(yaml.safe_dump(doc, allow_unicode=True))


@FUZZ
@given(st.data())
def test_mutated_venues(data):
    doc = copy.deepcopy(BASE)
    for _ in range(data.draw(st.integers(1, 4))):
        paths = [p for p in doc_paths(doc) if p]
        path = data.draw(st.sampled_from(paths))
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        action = data.draw(st.sampled_from(["replace", "delete", "duplicate"]))
        if action == "replace":
            parent[path[-1]] = data.draw(documents)
        elif action == "delete":
            del parent[path[-1]]
        elif isinstance(parent, list):
            parent.append(copy.deepcopy(parent[path[-1]]))
    problems = _exercise(yaml.safe_dump(doc, allow_unicode=True))
    assert all(p.line is None or p.line >= 1 for p in problems)


@FUZZ
@given(st.data())
def test_mutated_text(data):
    text = GOOD
    for _ in range(data.draw(st.integers(1, 5))):
        i = data.draw(st.integers(0, len(text)))
        j = data.draw(st.integers(i, min(len(text), i + 10)))
        text = text[:i] + data.draw(st.text(max_size=6) | st.sampled_from(["{", "}", "[", ":", "- ", "\t", "&a", "*a", "!!binary"])) + text[j:]
    _exercise(text)


@FUZZ
@given(st.binary(max_size=300))
def test_random_bytes(data):
    _exercise(data)


@pytest.mark.parametrize("text", [
    "[" * 5000,
    "a:\n" + "".join("  " * i + "- \n" for i in range(200)),
    "x: 1" + "0" * 500,
    "nodes:\n  - {id: a, x: 1" + "0" * 400 + ", y: 0}\n",
    "nodes:\n  - {id: a, x: .nan, y: .inf}\n  - {id: b, x: -.inf, y: 0}\nedges:\n  - {id: ab, from: a, to: b}\n",
    "a: &a [1, 1, 1, 1, 1, 1, 1, 1]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a]\nc: &c [*b, *b, *b, *b, *b, *b, *b, *b]\n"
    "d: &d [*c, *c, *c, *c, *c, *c, *c, *c]\ne: [*d, *d, *d, *d, *d, *d, *d, *d]\n",
    "format: arianna-venue/1\nid: x\nname: x\nnodes: &n\n  - {id: a, x: 0, y: 0}\nedges: *n\npois: *n\n",
    "\x00\x01\x02binary\xff",
    "- a\n- b\n",
    "--- a\n--- b\n",
    "when: 2024-13-45\n",
    "key: !!python/object:os.system ls\n",
    "nodes: [{? [a, b] : c}]\n",
    "",
])
def test_nasty_documents(text: str):
    problems = _exercise(text)
    assert problems  # every one of these is wrong in some way and says so


def test_binary_garbage_and_huge_files_are_refused_with_a_message(tmp_path: Path):
    junk = tmp_path / "junk.yaml"
    junk.write_bytes(bytes(range(256)) * 4)
    venue, problems = read_venue(junk)
    assert venue is None and problems[0].code == "not-text"
    big = tmp_path / "big" / "venue.yaml"
    big.parent.mkdir()
    big.write_bytes(b"# padding\n" * 600_000)
    venue, problems = read_venue(big.parent)
    assert venue is None and problems[0].code == "file-too-large" and "5000000" in problems[0].message


ids = st.sampled_from(["a", "b", "c", "d", "e1", "", "x y", "é"])
coords = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-20, 20))
words = st.sampled_from(["", "blue", "yellow", "red", "junction", "end", "left", "ahead", "aruco", "qr",
                         "DICT_4X4_50", "DICT_6X6_250", "nope", "indoor", "outdoor"])


@st.composite
def venues_in_code(draw):
    """Venues as the authoring tools could build them, with no loader in between."""
    from runtime.venue.model import Edge, EdgeMessages, GeoRef, Landmark, Node, Poi, TapeStyle, Venue

    nodes = draw(st.lists(st.builds(Node, ids, coords, coords, words, st.text(max_size=5)), max_size=6))
    pts = st.lists(st.tuples(coords, coords), max_size=3).map(tuple)
    edges = draw(st.lists(st.builds(Edge, ids, ids, ids, pts, st.none() | st.tuples(words, words), st.booleans(),
                                    words, st.text(max_size=5), st.builds(EdgeMessages)), max_size=6))
    marks = draw(st.lists(st.builds(Landmark, ids, words, coords, coords, coords, coords, words,
                                    st.integers(-2, 2000), st.text(max_size=5)), max_size=4))
    pois = draw(st.lists(st.builds(Poi, ids, st.text(max_size=5), coords, coords, st.text(max_size=5), ids | st.just(""),
                                   st.none() | coords, words, coords, st.text(max_size=3), st.booleans()), max_size=4))
    geo = draw(st.none() | st.builds(GeoRef, coords, coords, coords))
    return Venue(draw(ids), draw(st.text(max_size=5)), geo=geo, tape=draw(st.builds(TapeStyle, words, words, coords)),
                 nodes=tuple(nodes), edges=tuple(edges), landmarks=tuple(marks), pois=tuple(pois))


@FUZZ
@given(venues_in_code())
def test_validate_never_crashes_on_venues_built_in_code(venue):
    problems = validate_venue(venue)
    assert all(isinstance(p, Problem) for p in problems)
    if not any(p.severity == "error" for p in problems) and venue.edges:
        g = VenueGraph(venue)
        for n in venue.nodes[:3]:
            try:
                g.route(venue.nodes[0].id, n.id)
            except AriannaError:
                pass
