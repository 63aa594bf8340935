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
