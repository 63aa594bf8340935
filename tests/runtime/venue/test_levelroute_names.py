"""A place named by a name that places on several levels share is refused, not guessed (review).

The civic library calls both lift doors "Lift door": `route --from "Lift door"` silently started on
the ground floor, whatever floor the person was on."""

from __future__ import annotations

from pathlib import Path

import pytest

from runtime.cli import main
from runtime.errors import UsageError
from runtime.venue.levelroute import LevelRouter
from runtime.venue.loader import load_venue

VENUE = Path(__file__).resolve().parents[3] / "venues" / "civic-library"


def test_a_name_on_two_levels_is_refused_with_the_ids_to_give() -> None:
    router = LevelRouter(load_venue(VENUE))
    with pytest.raises(UsageError, match="several levels") as err:
        router.level_of("lift door")
    assert "lift_0" in str(err.value) and "lift_1" in str(err.value)
    assert router.level_of("lift_1") == "1" and router.level_of("Map room") == "1"  # ids and unique names still work


def test_route_from_a_shared_name_exits_2(capsys) -> None:
    rc = main(["route", str(VENUE), "--from", "Lift door", "--to", "map_room"])
    assert rc == 2 and "several levels" in capsys.readouterr().err


@pytest.mark.parametrize("steps, warned", [(18, False), (1000, True), (100000, True)])
def test_too_many_steps_for_the_rise_is_a_warning(tmp_path, steps, warned) -> None:
    """18 steps for 3 m is 0.17 m a step; 1000 would be 3 mm and be spoken as "1000 steps up" (a typo)."""
    from runtime.venue.loader import check_venue

    text = (VENUE / "venue.yaml").read_text(encoding="utf-8").replace("steps: 18", f"steps: {steps}")
    (tmp_path / "venue.yaml").write_text(text, encoding="utf-8")
    rises = [p for p in check_venue(tmp_path)[1] if p.code == "step-rise"]
    assert bool(rises) == warned and all(p.severity == "warning" and "a step" in p.message for p in rises)
