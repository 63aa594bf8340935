"""One language heard and read (issue 20, languages): the visitor page's words, the errors a visitor
hears and the floors' sentences come from the gettext catalogues, Italian complete.

An Italian visitor must not hear "Guidance paused" in the middle of Italian guidance: the page's
words are the catalogue's (runtime/serve/page_text.py), the page is rendered in the visitor's
language with ``<html lang>`` set, and no English sentence of the page is left in its scripts.
"""

from __future__ import annotations

import asyncio
import dataclasses
import json
import re
from pathlib import Path

import aiohttp
import pytest
from babel.messages.pofile import read_po

from runtime.guidance.catalogs import po_path
from runtime.guidance.floors import connector_texts, level_route_instructions, no_route_text
from runtime.serve.app import Server
from runtime.serve.page_text import PAGE_MESSAGES, page_language, page_messages, render_page
from runtime.serve.protocol import Limits, ProtocolError, parse_text
from runtime.serve.venues import load_served
from runtime.venue.i18n import localize
from runtime.venue.levelroute import LevelRouter, NoRoute
from runtime.venue.loader import load_venue

from tests.runtime.serve.serve_helpers import running

ROOT = Path(__file__).resolve().parents[3]
WEB = ROOT / "runtime" / "serve" / "web"
LIBRARY = ROOT / "venues" / "civic-library"
_FIELD = re.compile(r"\{(\w+)\}")


def _page_keys_used() -> set[str]:
    html = (WEB / "index.html").read_text(encoding="utf-8")
    used = set(re.findall(r'data-msg="([\w.]+)"', html))
    for js in (WEB / "js").glob("*.js"):
        src = js.read_text(encoding="utf-8")
        used |= set(re.findall(r'\bt\("([\w.]+)"', src))
        used |= set(re.findall(r'setMsg\([^,\n]+, "([\w.]+)"', src))
        for a, b in re.findall(r'setMsg\([^,\n]+, [^?\n]+\? "([\w.]+)" : "([\w.]+)"', src):
            used |= {a, b}
    return used


def test_every_page_message_is_used_and_every_one_used_exists():
    used = _page_keys_used()
    assert used - set(PAGE_MESSAGES) == set(), "the page names messages the catalogue does not have"
    assert set(PAGE_MESSAGES) - used == set(), "messages no part of the page uses"


def test_every_page_message_has_its_italian_translation():
    cat = read_po(po_path("it").open("rb"))
    for key, msgid in PAGE_MESSAGES.items():
        msg = cat.get(msgid)
        assert msg is not None and msg.string.strip() and not msg.fuzzy, f"{key}: {msgid!r} has no Italian"
        assert set(_FIELD.findall(msg.string)) == set(_FIELD.findall(msgid)), key
    it, en = page_messages("it"), page_messages("en")
    assert en == PAGE_MESSAGES
    same = {k for k in PAGE_MESSAGES if it[k] == en[k]}
    assert same == {"dest.place_level"}, same  # ("{name}, {level}" reads the same in Italian)
    assert it["say.paused"] == "Guida in pausa. Tocca Riprendi la guida per continuare."
    assert it["walk.resume"] in it["say.paused"] and it["start.button"] in it["start.permissions"]


def test_no_english_sentence_of_the_page_is_kept_in_its_files():
    """One source of truth: the page's words live in the catalogue, not in a second JS dictionary."""
    files = [WEB / "index.html", *sorted((WEB / "js").glob("*.js"))]
    text = "\n".join(f.read_text(encoding="utf-8") for f in files)
    text = re.sub(r"<!--.*?-->", "", text, flags=re.S)  # (comments may quote what a screen reader says)
    text = "\n".join(line for line in text.splitlines() if not line.lstrip().startswith(("//", "*", "/**")))
    kept = [m for m in PAGE_MESSAGES.values() if len(m) > 14 and m.split("{")[0] in text and len(m.split("{")[0]) > 14]
    assert kept == []


def test_the_page_is_rendered_in_italian_with_its_lang_and_table():
    page = render_page((WEB / "index.html").read_text(encoding="utf-8"), "it")
    assert '<html lang="it">' in page
    assert '<button id="btn-pause" class="big" type="button" data-msg="walk.pause">Metti in pausa la guida</button>' in page
    assert re.search(r'data-msg="[\w.]+"[^>]*></', page) is None  # no element left empty
    table = json.loads(re.search(r'<script id="page-messages" type="application/json">(.*?)</script>', page).group(1))
    assert table["lang"] == "it" and table["messages"]["say.lost"] == "Connessione persa, non muoverti."
    english = render_page((WEB / "index.html").read_text(encoding="utf-8"), "en")
    assert '<html lang="en">' in english and '>Pause guidance</button>' in english


@pytest.mark.parametrize("accept, offered, want", [
    ("it-IT,it;q=0.9,en;q=0.8", ("en", "it"), "it"),
    ("en;q=0.5, it;q=0.8", ("en", "it"), "it"),
    ("fr-FR,de;q=0.9", ("en", "it"), "en"),
    ("it", ("en",), "en"),  # the venue is not spoken in Italian: its own language
    ("", ("it", "en"), "it"),
    ("*, it;q=0", ("en", "it"), "en"),
])
def test_the_page_language_is_the_browsers_when_the_venue_offers_it(accept, offered, want):
    assert page_language(accept, offered, offered[0]) == want


def test_fatal_errors_are_said_in_the_visitors_language_and_english_is_unchanged():
    err = ProtocolError("server_full", "all {n} places are taken; try again in a minute", fatal=True, fields={"n": 25})
    assert err.message == "all 25 places are taken; try again in a minute"
    assert err.to_message()["message"] == err.message == err.to_message("en")["message"]
    assert err.to_message("it")["message"] == "tutti i 25 posti sono occupati; riprova tra un minuto"
    with pytest.raises(ProtocolError) as exc:  # before any hello is understood: the page's own language
        parse_text(json.dumps({"type": "hello", "protocol": 99, "lang": "it-IT", "venue": "x"}), Limits())
    assert exc.value.fatal and exc.value.to_message()["message"].startswith("questo server usa il protocollo 1")
    assert exc.value.message.startswith("this server speaks protocol 1, the page sent 99")


@pytest.fixture(scope="module")
def library():
    return load_venue(LIBRARY)


def test_the_lift_route_in_italian_is_italian_throughout(library):
    router = LevelRouter(library)
    route = router.route("entrance", "reading_room", "lift-only")
    said = [i.text for i in level_route_instructions(router, route, "Reading room desks", lang="it")]
    assert "Tra 5 metri, l'ascensore. Il nastro finisce davanti alla porta." in said
    assert ("L'ascensore: sei davanti alla porta. Il pulsante di chiamata è a destra della porta, all'altezza della "
            "vita. Per chiamarlo, premi il pulsante con la freccia in su.") in said
    assert any(s.startswith("Dentro l'ascensore: I pulsanti dei piani") and s.endswith(
        "Premi il pulsante del livello 1, Primo piano.") for s in said)
    assert ("Quando le porte si aprono al livello 1, Primo piano, girati ed esci dalla porta alle tue spalle. Il nastro "
            "comincia dalla porta.") in said
    assert said[-1] == "Sei a destinazione: Tavoli della sala di lettura, alla tua sinistra."
    english = " ".join(i.text for i in level_route_instructions(router, route, "Reading room desks"))
    for word in (" the ", "lift", "Press", "level", "First floor"):
        assert word not in " ".join(said), word
        assert word in english


def test_the_stairs_and_no_route_in_italian(library):
    router = LevelRouter(library)
    down = router.route("maps_end", "entrance", "shortest")
    (leg,) = down.connectors
    first = connector_texts(localize(library, "it"), leg, lang="it")[0]  # (the venue's texts in Italian)
    assert first == ("Girati: le scale in discesa, alle tue spalle. Le scale per il livello 0, Piano terra: 18 gradini "
                     "in discesa, corrimano alla tua sinistra.")
    no_lift = dataclasses.replace(library, connectors=tuple(k for k in library.connectors if k.kind != "lift"))
    with pytest.raises(NoRoute) as exc:
        LevelRouter(no_lift).route("entrance", "map_room", "lift-only")
    said = no_route_text(localize(no_lift, "it"), exc.value, "Sala delle mappe", "lift-only", "it")
    assert said == ("Non c'è un percorso per Sala delle mappe adatto alle tue esigenze, Solo ascensore: Sala delle "
                    "mappe si trova al livello 1, Primo piano, e dal livello 0, Piano terra, si può salire solo "
                    "prendendo le scale o la scala mobile. Scegli altre esigenze di percorso o un'altra destinazione, "
                    "oppure chiedi aiuto al personale.")


def test_the_server_serves_the_page_and_its_words_in_the_visitors_language():
    async def go():
        server = Server(load_served([str(LIBRARY)]))
        async with running(server) as url, aiohttp.ClientSession() as http:
            base = url.replace("ws://", "http://").removesuffix("/ws")
            pages = {}
            for accept in ("it-IT,it;q=0.9,en;q=0.8", "en-GB", "fr"):
                async with http.get(f"{base}/v/civic-library", headers={"Accept-Language": accept}) as r:
                    pages[accept] = (r.headers["Content-Language"], await r.text())
            async with http.get(f"{base}/", headers={"Accept-Language": "it"}) as r:
                index = await r.text()
            async with http.get(f"{base}/api/messages/it") as r:
                msgs = await r.json()
            async with http.get(f"{base}/api/messages/xx") as r:
                missing = r.status
            async with http.get(f"{base}/api/venues/civic-library?lang=it") as r:
                summary = await r.json()
        return pages, msgs, missing, summary, index

    pages, msgs, missing, summary, index = asyncio.run(go())
    assert '<html lang="it">' in index and "<h1>Scegli un luogo</h1>" in index and ">Biblioteca civica</a>" in index
    lang, page = pages["it-IT,it;q=0.9,en;q=0.8"]
    assert lang == "it" and '<html lang="it">' in page and ">Dove vuoi andare?</h1>" in page
    assert pages["en-GB"][0] == "en" and ">Where do you want to go?</h1>" in pages["en-GB"][1]
    assert pages["fr"][0] == "en"  # the venue's own language
    assert msgs["lang"] == "it" and msgs["messages"] == page_messages("it") and missing == 404
    assert summary["language"] == "it" and [p["name"] for p in summary["profiles"]][-1] == "Solo ascensore"
    assert [d["level_name"] for d in summary["destinations"]] == ["Piano terra", "Piano terra", "Primo piano", "Primo piano"]
    assert summary["destinations"][-1]["name"] == "Sala delle mappe"
