"""A venue's spoken texts in several languages.

In ``venue.yaml`` every spoken text (a POI's ``name`` and ``description``, a node's ``name``, a
landmark's ``text``, an edge's ``messages``, a level's ``name``, a connector's ``name``, ``call``,
``buttons`` and ``text``, the venue's ``name`` and ``description``) is either
plain text, in the venue's ``language``, or a mapping of language code to text::

    language: it            # the default: plain texts are Italian, and it is spoken unless asked
    languages: [it, en]     # the languages the venue is spoken in (the validator checks each text)
    pois:
      - {id: cafe, name: {it: Caffè, en: Cafe}, description: {it: ..., en: ...}, ...}

In the model the field holds the default language's text (so everything that reads ``poi.name``
keeps working) and the element's ``i18n`` the others, as (field, language, text) triples, sorted.
:func:`localize` gives the venue as spoken in one language: each text in it where the venue has
it, else the default language's (the validator warns about each text missing in a declared
language: ``missing-translation``).

Example::

    >>> from runtime.venue.model import Poi, Venue
    >>> cafe = Poi("cafe", "Cafe", 1.0, 2.0, i18n=(("name", "it", "Caffè"),))
    >>> localize(Venue(id="v", name="V", pois=(cafe,)), "it").pois[0].name
    'Caffè'
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from runtime.venue.model import Connector, Edge, EdgeMessages, Landmark, Level, Node, Poi, Venue

__all__ = ["TEXT_FIELDS", "localize", "names_of", "text_in", "texts_of", "with_texts"]

#: the translatable fields of each kind of element
TEXT_FIELDS: dict[type, tuple[str, ...]] = {
    Poi: ("name", "description"), Node: ("name",), Landmark: ("text",), EdgeMessages: ("forward", "backward"),
    Level: ("name",), Connector: ("name", "call", "buttons", "text"), Venue: ("name", "description"),
}


def text_in(element: Any, field: str, lang: str, default_lang: str) -> str:
    """The text of ``field`` in ``lang``: its translation, else the default language's text."""
    if lang != default_lang:
        for f, code, text in element.i18n:
            if f == field and code == lang:
                return text
    return getattr(element, field)


def texts_of(element: Any, field: str, default_lang: str) -> dict[str, str]:
    """Every language's text of ``field``: {default language: the field, other: its translation}."""
    out = {default_lang: getattr(element, field)}
    out.update((code, text) for f, code, text in element.i18n if f == field and code != default_lang)
    return out


def with_texts(element: Any, field: str, texts: dict[str, str], default_lang: str) -> Any:
    """``element`` with the texts of ``field`` set from ``texts`` (language -> text); an empty
    text removes that language's translation; the default language's text is the field itself."""
    keep = tuple(t for t in element.i18n if t[0] != field)
    added = tuple((field, code, text) for code, text in texts.items() if code != default_lang and text.strip())
    changes = {"i18n": tuple(sorted(keep + added))}  # in a canonical order, as the loader builds it
    if default_lang in texts:
        changes[field] = texts[default_lang]
    return replace(element, **changes)


def names_of(poi: Poi) -> tuple[str, ...]:
    """A POI's name in every language it has one in (the default first)."""
    return (poi.name, *(text for f, _, text in poi.i18n if f == "name"))


def _localized(element: Any, lang: str) -> Any:
    if not element.i18n:
        return element
    changes = {f: text for f, code, text in element.i18n if code == lang and text}
    return replace(element, **changes) if changes else element


def _edge(edge: Edge, lang: str) -> Edge:
    messages = _localized(edge.messages, lang)
    return edge if messages is edge.messages else replace(edge, messages=messages)


def localize(venue: Venue, lang: str) -> Venue:
    """The venue with every text in ``lang`` where it has one (ids, geometry and ``i18n`` unchanged).

    ``lang`` the default language (or one the venue has no text in) gives ``venue`` itself.
    """
    if not lang or lang == venue.language:
        return venue
    has = any(code == lang for el in (venue, *venue.nodes, *venue.landmarks, *venue.pois, *venue.levels,
                                      *venue.connectors, *(e.messages for e in venue.edges)) for _, code, _ in el.i18n)
    if not has:
        return venue
    return replace(
        _localized(venue, lang),
        nodes=tuple(_localized(n, lang) for n in venue.nodes),
        edges=tuple(_edge(e, lang) for e in venue.edges),
        landmarks=tuple(_localized(lm, lang) for lm in venue.landmarks),
        pois=tuple(_localized(p, lang) for p in venue.pois),
        levels=tuple(_localized(lv, lang) for lv in venue.levels),
        connectors=tuple(_localized(k, lang) for k in venue.connectors),
        lines=venue.lines,
    )
