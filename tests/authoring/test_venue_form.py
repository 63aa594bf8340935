"""The venue-properties form keeps what it does not show: the tape colours calibrated at the site."""

from __future__ import annotations

import shutil
from dataclasses import replace

from tests.conftest import REPO_ROOT

from authoring.model.session import open_session
from authoring.screens.element_forms import venue_form
from runtime.venue.loader import load_venue
from runtime.venue.model import ColorCalibration

CAL = ColorCalibration("blue", ((100, 130, 60, 255, 30, 200),), "site survey")


def test_ok_on_the_venue_form_keeps_the_calibrated_colours(tmp_path):
    folder = tmp_path / "museum"
    shutil.copytree(REPO_ROOT / "venues" / "demo-museum", folder)
    s = open_session(folder)
    s.apply("calibrate", lambda v: replace(v, tape=replace(v.tape, color_models=(CAL,))))
    s.save()
    _, fields, _, apply = venue_form(s.venue)
    values = {f.name: f.value for f in fields}
    values["band"] = "0.04"  # one field changed, as an installer would
    apply(s, values)
    assert s.venue.tape.band_width_m == 0.04
    assert s.venue.tape.color_models == (CAL,), "OK on the venue form dropped the calibrated colours"
    s.save()
    assert load_venue(folder).tape.color_models == (CAL,)
