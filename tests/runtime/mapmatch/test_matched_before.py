"""The map matcher with the spatial index and lazy bounded distances matches exactly what the
all-pairs matcher before it did (issue 23): the recorded walks of tests/runtime/mapmatch/match_walks.py
on the bundled venues and on campuses of 1 000 and 2 500 tapes, every update's edge and offset, the
committed matches and the re-initialisations."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from runtime.mapmatch.hmm import MapMatcher
from tests.runtime.mapmatch.match_walks import CASES, load_graph, matched, walk

RECORDED = json.loads((Path(__file__).parent / "data" / "matched_before.json").read_text(encoding="utf-8"))


@pytest.mark.parametrize("name,seeds", CASES, ids=[c[0] for c in CASES])
def test_matched_edges_equal_the_recording(name, seeds):
    graph = load_graph(name)
    for seed in seeds:
        got = matched(graph, MapMatcher, walk(graph, seed))
        want = RECORDED[f"{name}/{seed}"]
        assert len(got) == len(want)
        edges = [g[0] if g else None for g in got[:-1]]
        assert edges == [w[0] if w else None for w in want[:-1]], f"{name}/{seed}: another edge matched"
        assert [g[1] for g in got[:-1] if g] == [w[1] for w in want[:-1] if w], f"{name}/{seed}: offsets differ"
        assert got[-1][1:] == want[-1][1:], f"{name}/{seed}: committed matches or resets differ"
        assert len(set(edges)) > 2 and want[-1][2] > 0  # the walk crossed tapes and re-initialised
