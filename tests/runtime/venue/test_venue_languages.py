"""A venue's spoken texts per language: `text: {en: ..., it: ...}` or plain text (issue 20)."""

from __future__ import annotations

from runtime.venue.i18n import localize, texts_of, with_texts
from runtime.venue.loader import check_venue, parse_venue
from runtime.venue.roundtrip import patch_venue_text
from runtime.venue.writer import venue_to_yaml

VENUE = """\
format: arianna-venue/1
id: tv
name: {it: Museo di prova, en: Test museum}
language: it
languages: [it, en]
nodes:
  - {id: a, x: 0, y: 0, name: {it: Ingresso, en: Entrance}}
  - {id: b, x: 10, y: 0}
  - {id: c, x: 10, y: 8, name: Sala}   # plain: Italian, the venue's language
edges:
  - {id: e1, from: a, to: b, messages: {forward: {it: Segui il nastro blu., en: Follow the blue tape.}}}
  - {id: e2, from: b, to: c}
landmarks:
  - {id: m1, kind: aruco, dictionary: DICT_4X4_50, marker_id: 0, x: 10, y: 0.5, text: {it: Incrocio., en: Junction.}}
pois:
  - {id: cafe, name: {it: Caffè, en: Cafe}, x: 10.5, y: 7, side: right, destination: true,
     description: {it: Caffè e dolci., en: Coffee and cakes.}}
  - {id: shop, name: Negozio, edge: e1, offset_m: 5, side: left, description: {it: Libri., fr: Livres.}}
"""


def check_text(text):
    from runtime.venue.validate import validate_venue

    venue, problems, broken = parse_venue(text)
    return problems + validate_venue(venue, broken=broken)


def _codes(problems):
    return [(p.element, p.code) for p in problems]


def test_texts_per_language_load_localize_and_plain_text_is_the_default_language(tmp_path):
    path = tmp_path / "venue.yaml"
    path.write_text(VENUE, encoding="utf-8")
    venue, problems = check_venue(path)
    assert venue.language == "it" and venue.spoken_languages == ("it", "en")
    cafe = venue.poi("cafe")
    assert (cafe.name, cafe.description) == ("Caffè", "Caffè e dolci.")  # the field: the default language
    assert texts_of(cafe, "name", "it") == {"it": "Caffè", "en": "Cafe"}
    en = localize(venue, "en")
    assert (en.poi("cafe").name, en.node("a").name, en.node("c").name, en.name) == ("Cafe", "Entrance", "Sala", "Test museum")
    assert en.edge("e1").messages.forward == "Follow the blue tape." and en.landmark("m1").text == "Junction."
    assert en.poi("shop").name == "Negozio"  # no English: the default language's text is heard
    assert localize(venue, "it") is venue
    # the validator: a text missing in a declared language, a text in an undeclared one
    assert ("c", "missing-translation") in _codes(problems)
    assert ("shop", "missing-translation") in _codes(problems) and ("shop", "undeclared-language") in _codes(problems)
    assert ("cafe", "missing-translation") not in _codes(problems)
    assert not [p for p in problems if p.severity == "error"]


def test_texts_per_language_survive_saving_whole_and_patched():
    venue, problems, _ = parse_venue(VENUE)
    again, _, _ = parse_venue(venue_to_yaml(venue))
    assert again == venue and "name: {it: Caffè, en: Cafe}" in venue_to_yaml(venue)
    changed = with_texts(venue.poi("shop"), "name", {"it": "Negozio", "en": "Shop"}, "it")
    new = venue.__class__(**{**{f: getattr(venue, f) for f in ("id", "name", "description", "nodes", "edges", "landmarks",
                                                               "language", "languages", "i18n")},
                             "pois": (venue.poi("cafe"), changed)})
    out = patch_venue_text(VENUE, venue, new)
    assert out is not None and "name: {it: Negozio, en: Shop}" in out
    assert "# plain: Italian, the venue's language" in out  # the author's comment kept
    assert parse_venue(out)[0] == new


def test_a_venue_without_languages_is_read_as_before():
    plain = VENUE.replace("language: it\nlanguages: [it, en]\n", "").replace(
        "{it: Caffè, en: Cafe}", "Cafe").replace("name: Negozio", "name: Shop")
    venue, problems, _ = parse_venue(plain)
    assert venue.language == "en" and venue.languages == () and venue.poi("cafe").name == "Cafe"
    assert venue.poi("cafe").i18n == (("description", "it", "Caffè e dolci."),)
    # a mapping without the venue's language: its first text is spoken, and the loader says so
    assert venue.poi("shop").description == "Libri."
    assert ("shop", "missing-translation") in _codes(problems)
    assert "language:" not in venue_to_yaml(venue)


def test_bad_language_codes_and_languages_are_errors_with_the_fix():
    venue, problems, _ = parse_venue(VENUE.replace("{it: Caffè, en: Cafe}", "{it: Caffè, english: Cafe}")
                                     .replace("languages: [it, en]", "languages: it"))
    errors = {p.code: p.message for p in problems if p.severity == "error"}
    assert "english" in errors["bad-language"] and "en, it, pt-BR" in errors["bad-language"]
    _, problems, _ = parse_venue(VENUE.replace("language: it", "language: Italian"))
    assert any(p.code == "bad-language" and "language: it" in p.message for p in problems)
    problems = check_text(VENUE.replace("languages: [it, en]", "languages: [it, en, fr]"))
    assert any(p.code == "unsupported-language" and "'fr'" in p.message for p in problems)


def test_two_pois_with_one_name_in_a_language_are_warned_about():
    problems = check_text(VENUE.replace("name: {it: Caffè, en: Cafe}", "name: {it: Caffè, en: Shop}")
                          .replace("name: Negozio", "name: {it: Negozio, en: shop}"))
    dup = [p for p in problems if p.code == "duplicate-name"]
    assert len(dup) == 1 and "'en' name 'shop'" in dup[0].message and dup[0].element == "shop"
