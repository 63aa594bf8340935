"""The web client on a venue with floors, in a real headless Chromium (issue 22), short: no walk.

``arianna serve`` serves civic-library and a copy without its lift. The visitor taps Start; the
destination screen has the route needs as a radio group with a legend and the destinations
labelled by floor ("Map room, First floor"); the page shows (not says: it asks nothing of the
visitor) that the browser has no barometer. Choosing "Lift only" and Map room starts the walk by the lift (the first words say
so). In the copy, "No stairs" from the first floor to the information desk cannot be made (the
escalator only goes up): the page says why, shows the choice again, and "Quickest way" then starts
the walk by the stairs. A browser that has a pressure sensor (a stand-in ``PressureSensor`` in
the Generic Sensor API's shape: Chromium has none) sends its readings as ``pressure`` messages and
shows no note of a missing barometer. Each screen is audited with axe-core and photographed.
About 20-30 s.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from tests.conftest import REPO_ROOT
from tests.runtime.serve.web.browser_walk import AXE_JS, CHROMIUM, INIT_SCRIPT, launch_no_camera, upright_phone_page, visit_served

pytestmark = pytest.mark.skipif(not CHROMIUM.exists(), reason=f"no Chromium at {CHROMIUM} (apt-get install chromium)")
pytest.importorskip("playwright", reason="Python playwright is not installed (pip install -e '.[test]')")

NO_ROUTE = ("There is no route to Information desk that meets your route needs, No stairs: Information desk is on "
            "level 0, Ground floor, and from level 1, First floor, the only way down is by the stairs. Choose other "
            "route needs or another destination, or ask the staff for help.")


async def _audit(page, name, shots: Path, found: dict) -> None:
    await page.screenshot(path=str(shots / f"{name}.png"), full_page=True)
    if not await page.evaluate("typeof window.axe !== 'undefined'"):
        await page.add_script_tag(path=str(AXE_JS))
    found[name] = await page.evaluate(
        "async () => (await axe.run(document, { resultTypes: ['violations'] })).violations"
        ".filter(v => v.impact === 'serious' || v.impact === 'critical').map(v => v.id + ': ' + v.help)")


async def _visit(base: str, shots: Path) -> dict:
    from playwright.async_api import async_playwright

    out: dict = {"axe": {}}
    async with async_playwright() as p:
        browser = await launch_no_camera(p)
        try:
            ctx, page = await upright_phone_page(browser)
            # 1. civic-library from the lobby: lift only, to the map room
            await page.goto(f"{base}/v/civic-library?from=lobby")
            await page.get_by_role("button", name="Start", exact=True).click()
            await page.get_by_role("heading", name="Where do you want to go?").wait_for()
            group = page.get_by_role("group", name="Route needs between floors")
            out["radios"] = [await r.get_attribute("value") for r in await group.get_by_role("radio").all()]
            out["checked"] = await group.get_by_role("radio", checked=True).get_attribute("value")
            out["destinations"] = await page.eval_on_selector_all("#dest-list button", "bs => bs.map(b => b.textContent)")
            out["notes"] = await page.eval_on_selector_all("#notes-list li", "ls => ls.map(l => l.textContent)")
            await _audit(page, "levels-destination", shots, out["axe"])
            await page.get_by_label("Lift only").focus()  # by keyboard, as a screen reader user moves in a radio group
            await page.keyboard.press("Space")
            out["checked_after"] = await group.get_by_role("radio", checked=True).get_attribute("value")
            await page.get_by_role("button", name="Map room, First floor").click()
            await page.get_by_role("heading", name="Guiding you to Map room").wait_for()
            await page.wait_for_function("window.__spy.speech.some((u) => u.text.startsWith('Route to Map room'))",
                                         timeout=30_000)
            await _audit(page, "levels-walk", shots, out["axe"])
            out["floor_shown"] = await page.text_content("#st-level")
            out["lift_words"] = await page.evaluate("window.__spy.speech.map((u) => u.text).filter((t) => t.startsWith('Route to'))")
            await page.get_by_role("button", name="Stop guidance").click()
            out["speech1"] = await page.evaluate("window.__spy.speech.map((u) => u.text)")
            # 2. the copy without a lift, from the first floor: no stairs cannot go down
            await page.goto(f"{base}/v/library-no-lift?from=maps_end")
            await page.get_by_role("button", name="Start", exact=True).click()
            await page.get_by_label("No stairs").check()
            await page.get_by_role("button", name="Information desk, Ground floor").click()
            alert = page.locator("#dest-error")
            await alert.wait_for(state="visible", timeout=30_000)
            out["no_route"] = await alert.text_content()
            out["no_route_screen"] = await page.evaluate("document.body.dataset.screen")
            out["no_route_spoken"] = await page.evaluate(
                "(t) => window.__spy.speech.some((u) => u.text === t)", NO_ROUTE)
            await _audit(page, "levels-no-route", shots, out["axe"])
            await page.get_by_label("Quickest way: any lift, stairs or escalator").check()
            await page.get_by_role("button", name="Information desk, Ground floor").click()
            await page.get_by_role("heading", name="Guiding you to Information desk").wait_for(timeout=30_000)
            await page.wait_for_function("window.__spy.speech.some((u) => u.text.startsWith('Route to Information desk'))",
                                         timeout=30_000)
            out["stairs_words"] = await page.evaluate(
                "window.__spy.speech.map((u) => u.text).filter((t) => t.startsWith('Route to Information'))")
            await page.get_by_role("button", name="Stop guidance").click()
            out["speech2"] = await page.evaluate("window.__spy.speech.map((u) => u.text)")
            await ctx.close()
            # 3. a browser with a barometer: its readings reach the server
            ctx, page = await upright_phone_page(browser, init_script=INIT_SCRIPT + FAKE_BAROMETER)
            await page.goto(f"{base}/v/civic-library?from=lobby&to=map_room&needs=lift-only")
            await page.get_by_role("button", name="Start", exact=True).click()
            await page.get_by_role("heading", name="Guiding you to Map room").wait_for(timeout=30_000)
            await page.wait_for_function("window.__spy.received.some((r) => r.msg.type === 'state' && r.msg.pressure"
                                         " && r.msg.pressure.received >= 5)", timeout=30_000)
            out["baro"] = await page.evaluate("""() => ({
                notes: [...document.querySelectorAll('#notes-list li')].map((li) => li.textContent),
                state: window.__spy.received.filter((r) => r.msg.type === 'state').pop().msg,
                spoken: window.__spy.speech.map((u) => u.text) })""")
            await page.get_by_role("button", name="Stop guidance").click()
        finally:
            await browser.close()
    return out


#: a stand-in barometer in the Generic Sensor API's shape (no shipping browser has one)
FAKE_BAROMETER = r"""
window.PressureSensor = class extends EventTarget {
  constructor(opts) { super(); this.period = 1000 / ((opts && opts.frequency) || 10); this.pressure = null; this.timestamp = null; }
  start() {
    this.timer = setInterval(() => {
      this.timestamp = performance.now();
      this.pressure = 1013.25;
      this.dispatchEvent(new Event("reading"));
    }, this.period);
  }
  stop() { clearInterval(this.timer); }
};
"""


def test_route_needs_floors_and_no_route_on_the_page(tmp_path):
    src = yaml.safe_load((REPO_ROOT / "venues" / "civic-library" / "venue.yaml").read_text(encoding="utf-8"))
    src["id"], src["name"] = "library-no-lift", "Library without a lift"
    src["connectors"] = [k for k in src["connectors"] if k["kind"] != "lift"]
    (tmp_path / "no-lift").mkdir()
    (tmp_path / "no-lift" / "venue.yaml").write_text(yaml.safe_dump(src, sort_keys=False), encoding="utf-8")
    out = visit_served([str(REPO_ROOT / "venues" / "civic-library"), str(tmp_path / "no-lift")], tmp_path, _visit)
    for key in ("speech1", "speech2"):  # what the visitor heard, for a person to read
        print(key, *out.get(key, []), sep="\n  ")
    assert out["radios"] == ["shortest", "avoid-stairs", "avoid-escalators", "lift-only"] and out["checked"] == "shortest"
    assert out["checked_after"] == "lift-only"
    assert out["destinations"] == ["Information desk, Ground floor", "Toilets, Ground floor",
                                   "Reading room desks, First floor", "Map room, First floor"]
    assert any("no barometer" in n and "marker" in n for n in out["notes"]), out["notes"]
    # shown, not spoken: it asks nothing of the visitor (the guidance says when the floor is not confirmed)
    assert not any("barometer" in t for t in out["speech1"]), out["speech1"]
    assert out["lift_words"][0].startswith("Route to Map room, on level 1, First floor: first the lift")
    assert out["floor_shown"] in ("Ground floor", "not known yet")
    assert out["no_route"] == NO_ROUTE and out["no_route_screen"] == "destination" and out["no_route_spoken"]
    assert out["stairs_words"][0].startswith("Route to Information desk, on level 0, Ground floor: first the stairs")
    assert out["axe"] and not any(out["axe"].values()), out["axe"]
    baro = out["baro"]
    assert not any("barometer" in n for n in baro["notes"]), baro["notes"]
    assert baro["state"]["pressure"]["received"] >= 5 and baro["state"]["pressure"]["dropped_late"] == 0
    assert baro["state"]["profile"] == "lift-only"
    assert any(t.startswith("Route to Map room, on level 1, First floor: first the lift") for t in baro["spoken"])
