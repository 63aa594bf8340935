"""The web page in Italian, in a real headless Chromium (issue 20, languages), short: no walk.

A phone set to Italian (``Accept-Language: it-IT``) opens civic-library (spoken in English and
Italian) from the lobby, to the map room, lift only. The page is Italian from the first screen:
``<html lang="it">``, its heading and buttons, what it says by itself ("Guida in pausa. Tocca
Riprendi la guida per continuare.", spoken with an Italian voice) and the server's guidance
("Destinazione Sala delle mappe, al livello 1, Primo piano: prima l'ascensore, ...") and the
floor shown ("Piano terra"). The walk screen is audited with axe-core. About 10-15 s.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import REPO_ROOT
from tests.runtime.serve.web.browser_walk import CHROMIUM, launch_no_camera, upright_phone_page, visit_served
from tests.runtime.serve.web.test_browser_levels import _audit

pytestmark = pytest.mark.skipif(not CHROMIUM.exists(), reason=f"no Chromium at {CHROMIUM} (apt-get install chromium)")
pytest.importorskip("playwright", reason="Python playwright is not installed (pip install -e '.[test]')")


async def _visit(base: str, shots: Path) -> dict:
    from playwright.async_api import async_playwright

    out: dict = {"axe": {}}
    async with async_playwright() as p:
        browser = await launch_no_camera(p)
        try:
            _, page = await upright_phone_page(browser, locale="it-IT")
            await page.goto(f"{base}/v/civic-library?from=lobby&to=map_room&needs=lift-only")
            out["lang_start"] = await page.evaluate("document.documentElement.lang")
            out["start_heading"] = await page.text_content("#start-title")
            await page.get_by_role("button", name="Avvia", exact=True).click()
            await page.get_by_role("heading", name="Guida verso Sala delle mappe").wait_for(timeout=30_000)
            await page.wait_for_function("window.__spy.speech.some((u) => u.text.startsWith('Destinazione Sala delle mappe'))",
                                         timeout=30_000)
            await page.get_by_role("button", name="Metti in pausa la guida").click()
            await page.get_by_role("button", name="Riprendi la guida").wait_for()
            out["lang"] = await page.evaluate("document.documentElement.lang")
            out["title"] = await page.title()
            out["buttons"] = await page.eval_on_selector_all("#screen-walk button", "bs => bs.map(b => b.textContent)")
            out["labels"] = await page.eval_on_selector_all("#screen-walk dt:not([hidden])", "ds => ds.map(d => d.textContent)")
            out["status"] = await page.text_content("#st-conn")
            await page.wait_for_function("document.getElementById('st-level').textContent !== 'non ancora noto'",
                                         timeout=10_000)
            out["floor"] = await page.text_content("#st-level")
            out["notes"] = await page.eval_on_selector_all("#notes-list li", "ls => ls.map(l => l.textContent)")
            await _audit(page, "italian-walk", shots, out["axe"])
            out["speech"] = await page.evaluate("window.__spy.speech.map((u) => [u.text, u.lang])")
            await page.get_by_role("button", name="Termina la guida").click()
            out["end"] = await page.text_content("#end-title")
        finally:
            await browser.close()
    return out


def test_the_page_in_italian_shows_and_speaks_italian(tmp_path):
    out = visit_served([str(REPO_ROOT / "venues" / "civic-library")], tmp_path, _visit)
    print("heard", *out["speech"], sep="\n  ")
    assert out["lang_start"] == "it" and out["start_heading"] == "Guidami lungo il nastro"
    assert out["lang"] == "it" and out["title"] == "Guida ARIANNA: Biblioteca civica"
    assert out["buttons"] == ["Ripeti l'ultima indicazione", "Dove sono?", "Riprendi la guida", "Cambia destinazione",
                              "Termina la guida"]
    assert out["labels"] == ["Nastro", "Distanza rimanente", "Piano", "Connessione"] and out["status"] == "attiva"
    assert out["floor"] == "Piano terra"  # the server's state names the floor in the session's language
    assert any("barometro" in n for n in out["notes"]), out["notes"]
    heard = dict(out["speech"])
    assert heard.get("Guida in pausa. Tocca Riprendi la guida per continuare.") == "it"
    assert any(t.startswith("Destinazione Sala delle mappe, al livello 1, Primo piano: prima l'ascensore")
               and lang == "it" for t, lang in out["speech"])
    assert all(lang == "it" for _, lang in out["speech"]), out["speech"]  # nothing in another language
    for english in ("Guidance", "Connection", "the lift", "Press", "Route to"):
        assert not any(english in t for t, _ in out["speech"]), english
    assert out["end"] == "Guida terminata"
    assert out["axe"] and not any(out["axe"].values()), out["axe"]
