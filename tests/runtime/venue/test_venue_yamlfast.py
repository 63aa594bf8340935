"""The fast YAML path (plain documents built and their lines collected in one walk)
gives exactly what PyYAML's general constructor and the line map give: data with the same types
and order, the same lines in the same order, the same problems; anything unusual falls back."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from runtime.evaluation.campus import campus_venue, campus_yaml
from runtime.venue.yamlsrc import parse_yaml
from tests.conftest import VENUES_DIR
from tests.runtime.venue.test_venue_fuzz import FUZZ, GOOD, documents

FIXTURES = Path(__file__).parent / "fixtures"
FEW = settings(FUZZ, max_examples=60)  # the suite is near its time limit
TRICKY = [
    "a: &x {b: 1}\nc: *x\n",  # an alias
    "base: &b {x: 1, y: 2}\nn: {<<: *b, y: 3}\n",  # a merge key
    "1: int\n'1': str\n",  # two keys of the same text
    "1: a\n1.0: b\ntrue: c\nTrue: d\n",  # keys equal once built
    "a: 1\na: 2\n",  # a repeated key (an error)
    "t: 2024-05-01\nb: !!binary aGVsbG8=\n",  # timestamp and binary scalars
    "s: !!str 12\nf: !!float 1\ni: 0x1F\no: 0o17\nsix: 1:30\ne: 1e3\nn: ~\nq: '3'\n",
    "x: !custom 1\n",  # an unknown tag
    "=: value key\n",
    "? [a, b]\n: complex key\n",
    "a:\n" + "".join("  " * i + "- \n" for i in range(45)),  # deeper than the lines are kept
    "just a scalar\n",
    "~\n",
    "",
    "- 1\n- [2, {a: 3}]\n- b\n",
    "nodes: [{id: a, x: 0.5, y: -1}, {id: b, x: .inf, y: .nan}]\n",
    "a: 'unterminated\n",
    "a: [1, 2\n",
    "{a: 1} trailing\n",
]


def _same(text: str | bytes) -> None:
    data = text.encode("utf-8") if isinstance(text, str) else text
    fast = parse_yaml(data, "f.yaml")
    ref = parse_yaml(data, "f.yaml", fast=False)
    assert repr(fast[0]) == repr(ref[0])
    assert list(fast[1].items()) == list(ref[1].items())
    assert fast[2] == ref[2]


@pytest.mark.parametrize("text", TRICKY)
def test_tricky_documents(text):
    _same(text)


@pytest.mark.parametrize("path", [*sorted(VENUES_DIR.glob("*/venue.yaml")), FIXTURES / "good.yaml",
                                  *sorted((FIXTURES / "bad").glob("*.yaml"))], ids=lambda p: p.name)
def test_venue_files(path, monkeypatch):
    _same(path.read_bytes())
    if path.parent != FIXTURES / "bad":
        _fast_only(path.read_bytes(), monkeypatch)


def test_a_campus(monkeypatch):
    text = campus_yaml(campus_venue(300))
    _same(text)
    _fast_only(text.encode(), monkeypatch)


def _fast_only(data: bytes, monkeypatch) -> None:
    """A venue file is a plain document: the general path is not needed for it."""
    from runtime.venue import yamlsrc

    def general(*args):
        raise AssertionError("the general path was taken")

    monkeypatch.setattr(yamlsrc, "_line_map", general)
    assert parse_yaml(data, "f.yaml")[0] is not None


@FEW
@given(documents)
def test_random_documents(doc):
    _same(yaml.safe_dump(doc, allow_unicode=True))


@FEW
@given(st.data())
def test_mutated_text(data):
    text = GOOD
    for _ in range(data.draw(st.integers(1, 5))):
        i = data.draw(st.integers(0, len(text)))
        j = data.draw(st.integers(i, min(len(text), i + 10)))
        text = text[:i] + data.draw(st.text(max_size=6) | st.sampled_from(
            ["{", "}", "[", ":", "- ", "\t", "&a ", "*a", "!!binary", "<<: ", "1: ", "~"])) + text[j:]
    _same(text)
