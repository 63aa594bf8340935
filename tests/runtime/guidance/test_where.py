""""Where am I" (the live page's button): worded by the guidance, true, and never an id.

The hall venue (conftest): S "Start" (0,0) north to J "Hall" (0,10), right to E (10,10), an end
without a name; the cafe is on J-E, 10 m from Hall.
"""

from __future__ import annotations

import re

from guidance_helpers import run_walk

from runtime.guidance.engine import GuidanceEngine


def _ids(graph) -> set[str]:
    v = graph.venue
    return {n.id for n in v.nodes} | {e.id for e in v.edges}


def _words(text: str) -> set[str]:
    return set(re.findall(r"[A-Za-z_]+", text))


def test_before_a_turn_it_names_the_tape_the_turn_and_the_distance(hall):
    text = run_walk(hall, "cafe", [(0, 0), (0, 6)]).where_text()
    assert text == "You are on the tape between Start and Hall. Next, in 4 metres, turn right at Hall. 14 metres to Cafe."


def test_a_tape_end_without_a_name_is_left_out_not_spoken_as_its_id(hall):
    text = run_walk(hall, "cafe", [(0, 0), (0, 10), (5, 10)]).where_text()
    assert text == "No more turns before Cafe. 5 metres to Cafe."
    assert not _words(text) & _ids(hall)


def test_an_unsure_position_gives_no_tape_and_no_turn_and_about_distances(hall):
    text = run_walk(hall, "cafe", [(0, 0), (0, 6)], sigma=lambda t_s: 6.0).where_text()
    assert text == "Position uncertain, walk on to the next marker. About 14 metres to Cafe."


def test_the_rule_is_the_turn_prompts_own(hall):
    """A sigma that still lets the turn prompt be given lets "where" name the turn, with "about"."""
    text = run_walk(hall, "cafe", [(0, 0), (0, 6)], sigma=lambda t_s: 0.8).where_text()
    assert "Next, in about 4 metres, turn right at Hall." in text and text.endswith("About 14 metres to Cafe.")


def test_before_the_first_match_and_after_arrival(hall):
    assert GuidanceEngine(hall, "cafe").where_text() == "Your position is not known yet. Keep following the tape."
    eng = run_walk(hall, "cafe", [(0, 0), (0, 10), (10, 10)])
    assert eng.arrived and eng.where_text() == "You have arrived at Cafe."


def test_standing_at_the_turn_says_so(hall):
    """At the junction (sure to be within a metre, not of which side): the turn, not 'uncertain'."""
    text = run_walk(hall, "cafe", [(0, 0), (0, 9.9)], sigma=lambda t_s: 0.6).where_text()
    assert text.startswith("You are at Hall: turn right.")


def test_unsure_with_no_marker_ahead_it_does_not_send_the_walker_to_one(hall, zigzag):
    """Past the route's last marker, or on a venue without markers, "walk on to the next marker"
    would send a blind walker looking for a marker that is not there: "keep following the tape"."""
    past = run_walk(hall, "cafe", [(0, 0), (0, 10), (4, 10)], sigma=lambda t_s: 6.0).where_text()
    assert past.startswith("Position uncertain, keep following the tape.") and "marker" not in past
    none = run_walk(zigzag, "top", [(0, 0), (0, 5)], sigma=lambda t_s: 6.0).where_text()
    assert none.startswith("Position uncertain, keep following the tape.") and "marker" not in none
    ahead = run_walk(hall, "cafe", [(0, 0), (0, 6)], sigma=lambda t_s: 6.0).where_text()
    assert ahead.startswith("Position uncertain, walk on to the next marker.")  # m_j at (0, 9.5) is ahead


def test_it_says_first_whether_the_camera_sees_the_tape(hall):
    """The camera's evidence leads; without the tape in view the walker is "near" its piece, not "on" it."""
    eng = run_walk(hall, "cafe", [(0, 0), (0, 6)])
    assert eng.where_text(tape_visible=True) == ("The camera sees the tape. You are on the tape between Start and Hall. "
                                                 "Next, in 4 metres, turn right at Hall. 14 metres to Cafe.")
    assert eng.where_text(tape_visible=False) == ("The camera does not see the tape now. You are near the tape between "
                                                  "Start and Hall. Next, in 4 metres, turn right at Hall. 14 metres to Cafe.")
    assert "camera" not in eng.where_text(tape_visible=None)  # no camera evidence: nothing is claimed


def test_the_tape_state_is_said_even_before_the_position_is_known_but_not_after_arrival(hall):
    assert GuidanceEngine(hall, "cafe").where_text(tape_visible=False) == (
        "The camera does not see the tape now. Your position is not known yet. Keep following the tape.")
    eng = run_walk(hall, "cafe", [(0, 0), (0, 10), (10, 10)])
    assert eng.where_text(tape_visible=True) == "You have arrived at Cafe."


def test_the_tape_state_in_italian(hall):
    eng = GuidanceEngine(hall, "cafe", language="it")
    assert eng.where_text(tape_visible=True).startswith("La fotocamera vede il nastro. ")
    assert eng.where_text(tape_visible=False).startswith("Ora la fotocamera non vede il nastro. ")
    eng = run_walk(hall, "cafe", [(0, 0), (0, 6)])
    eng.language = "it"
    assert "Sei vicino al nastro tra Start e Hall." in eng.where_text(tape_visible=False)
