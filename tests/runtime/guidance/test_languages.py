"""The navigator in Italian: gettext catalogues complete, every sentence translated, the venue's own
texts per language, the route and a walk of the demo museum heard in Italian (issue 20)."""

from __future__ import annotations

import math
import re

import pytest

from runtime.guidance import i18n, phrases, wording
from runtime.guidance.engine import GuidanceEngine
from runtime.venue.graph import VenueGraph
from runtime.venue.loader import load_venue
from tests.synthetic_poses import pose_at, walk

MUSEUM = "venues/demo-museum"
#: English words that no Italian sentence of the navigator may hold
ENGLISH = re.compile(r"\b(the|you|your|turn|left|right|metres?|centimetres?|tape|walk|ahead|arrived|straight|now|"
                     r"then|route|behind|passing|near|keep|position|marker|sweep|phone|bear|sharp)\b", re.I)


@pytest.fixture(scope="module")
def museum() -> VenueGraph:
    return VenueGraph(load_venue(MUSEUM))


def test_the_catalogues_hold_every_sentence_translated_and_compiled():
    pytest.importorskip("babel", reason="Babel (the test extra) extracts the messages from the code")
    from runtime.guidance import catalogs

    assert catalogs.problems() == []


def _every_sentence(lang: str) -> list[str]:
    """Every sentence the phrase functions can build, across sides, turn classes and distances."""
    turns = [wording.turn_phrase(math.radians(a), lang) for a in (0, 40, -40, 90, -90, 150, -150)]
    out = [phrases.say(m, lang) for m in (phrases.BACK_ON_TAPE, phrases.UNCERTAIN, phrases.HOLD_UPRIGHT)]
    for d in (0.05, 0.43, 1.0, 6.4):
        out += [phrases.off_tape_text(side, d, lang) for side in ("left", "right", "ahead", "behind")]
    out += [phrases.tape_lost_text(side, lang) for side in ("", "left", "right")]
    for t in turns:
        out += [phrases.turn_far_text(6.0, t, "Atrio", turns[1], lang=lang),
                phrases.turn_far_text(1.0, t, "", "", about=True, lang=lang),
                phrases.turn_near_text(t, "Atrio", turns[4], 3.0, lang=lang), phrases.turn_near_text(t, lang=lang),
                phrases.straight_text(t, "Atrio", lang=lang)]
    for side in ("left", "right", "ahead", "behind", ""):
        out += [phrases.poi_text("Biglietteria", side, "Audioguide qui.", lang), phrases.arrival_text("Caffè", side, lang)]
    out += [phrases.at_poi_text("Biglietteria", lang=lang), phrases.progress_text(24, "Caffè", lang=lang),
            phrases.progress_text(1, "Caffè", about=True, lang=lang), phrases.near_goal_text(1.4, "Caffè", lang),
            phrases.start_text(35, "Caffè", lang=lang), phrases.start_text(1, "Caffè", phrases.turn_around_text(lang), lang),
            phrases.reroute_text(18, "Caffè", True, lang), phrases.wrong_way_text("Caffè", lang),
            wording.distance_phrase(0.2, lang), wording.distance_phrase(1, lang), wording.distance_phrase(12, lang),
            phrases.say(phrases.WHERE_UNKNOWN, lang), phrases.say(phrases.WHERE_OFF_ROUTE, lang),
            phrases.where_between_text("Atrio", "Corridoio est", lang), phrases.where_no_more_turns_text("Caffè", lang),
            phrases.where_planning_text("Caffè", lang),
            phrases.where_left_text(16, "Caffè", lang=lang), phrases.where_left_text(16, "Caffè", True, lang)]
    for t in turns[:4]:
        out += [phrases.where_next_text(6, t, "Atrio", about, straight, lang) for about in (False, True) for straight in (False, True)]
        out += [phrases.where_at_turn_text(t, place, straight, lang) for place in ("", "Atrio") for straight in (False, True)]
    return out


def test_every_italian_sentence_is_italian_and_english_is_unchanged():
    italian = _every_sentence("it")
    assert not [s for s in italian if ENGLISH.search(s)], "English words left in Italian sentences"
    english = _every_sentence("en")
    assert all(a != b for a, b in zip(english, italian) if not a.startswith(("Ora", "Tra"))), "an untranslated sentence"
    # what a blind Italian visitor hears, word for word
    assert phrases.turn_far_text(6, wording.turn_phrase(-math.pi / 2, "it"), lang="it") == "Tra 6 metri, gira a destra."
    assert phrases.turn_near_text(wording.turn_phrase(math.pi / 2, "it"), "Atrio", lang="it") == \
        "Ora gira a sinistra presso Atrio."
    assert phrases.off_tape_text("left", 1.0, "it") == "Il nastro è a un metro alla tua sinistra."
    assert phrases.off_tape_text("right", 0.43, "it") == "Il nastro è a 40 centimetri alla tua destra."
    assert wording.distance_phrase(1, "it") == "Tra un metro" and wording.distance_phrase(2, "it") == "Tra 2 metri"
    assert phrases.arrival_text("Caffè", "left", "it") == "Sei a destinazione: Caffè, alla tua sinistra."
    # English stays exactly what it was
    assert phrases.turn_far_text(6, "turn right", "Hall", "bear left") == "In 6 metres, turn right at Hall, then bear left."
    assert phrases.distance_words(1.0) == "1 metre" and phrases.off_tape_text("left", 0.4) == \
        "The tape is 40 centimetres to your left."


def test_a_language_is_checked_and_region_tags_fall_back_to_it():
    from runtime.errors import UsageError

    assert i18n.check_language("it-IT") == "it" and i18n.check_language("en_GB") == "en"
    assert i18n.voice("it") == "it" and i18n.voice("en") == "en"
    with pytest.raises(UsageError, match="does not speak 'fr'"):
        i18n.check_language("fr")
    with pytest.raises(UsageError, match="not a language code"):
        i18n.check_language("../../etc")


def test_route_instructions_of_the_museum_in_italian(museum):
    route = museum.route("entrance", "gallery")
    texts = [i.text for i in wording.route_instructions(museum, route, goal_ref="gallery", lang="it")]
    assert texts[0] == "Segui il nastro per 10 metri."
    assert "Tra 10 metri, gira a destra presso Atrio." in texts
    assert "Davanti a te la pinacoteca. Il percorso fa il giro della sala." in texts  # the venue's own Italian
    assert texts[-1] == "Sei a destinazione: Pinacoteca, davanti a te."
    assert not [t for t in texts if ENGLISH.search(t)]
    english = [i.text for i in wording.route_instructions(museum, route, goal_ref="gallery")]
    assert english[-1] == "You have arrived at Painting gallery, straight ahead."  # the venue's default: English


def test_a_walk_of_the_museum_is_guided_in_italian(museum):
    from runtime.mapmatch import MapMatcher

    route = museum.route("entrance", "shop")
    points = list(museum.route_polyline(route).coords)
    engine, matcher = GuidanceEngine(museum, "shop", language="it"), MapMatcher(museum)
    for t_s, x, y, h in walk(points, rate_hz=5.0):
        pose = pose_at(t_s, x, y, h, 0.2)
        engine.update(pose, matcher.update(pose, True), True)
    spoken = [e.text for e in engine.events if e.text]
    assert engine.arrived and spoken[-1].startswith("Sei a destinazione: Negozio del museo")
    assert spoken[0].startswith("Destinazione Negozio del museo: ")
    assert any(s.startswith("Tra 6 metri, gira a destra presso Atrio") for s in spoken)
    assert not [s for s in spoken if ENGLISH.search(s)], spoken
    assert GuidanceEngine(museum, "Negozio del museo", language="it").destination.id == "shop"  # chosen by its Italian name


def test_italian_is_spoken_with_the_italian_voice(tmp_path):
    from runtime.guidance import speech

    if not speech.available():
        pytest.skip("espeak-ng is not installed")
    import wave

    text = "Tra 6 metri, gira a destra."
    it_wav = speech.synthesize(text, tmp_path / "it.wav", voice=i18n.voice("it"))
    en_wav = speech.synthesize(text, tmp_path / "en.wav", voice=i18n.voice("en"))
    frames = []
    for p in (it_wav, en_wav):
        with wave.open(str(p)) as w:
            frames.append(w.readframes(w.getnframes()))
    assert frames[0] and frames[0] != frames[1]  # espeak's Italian voice, not English reading Italian
