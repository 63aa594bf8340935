"""The smaller failures of issue 24 (F18): terminal escapes, hidden geo checks, odd options and headers."""

from __future__ import annotations

import json

from tests.hostile.hostile_helpers import make_recording, run_cli

EVIL = "Caf\x1b]0;pwned\x07e \u202eexit\x9b"


def test_f18_control_and_bidi_characters_in_names_are_escaped_on_the_terminal(demo_copy):
    path = demo_copy / "venue.yaml"
    text = path.read_text()
    cafe = "\n    name: {en: Cafe, it: Caffè}\n"  # the POI's names per language (issue 20)
    assert cafe in text
    path.write_text(text.replace(cafe, f'\n    name: "{EVIL.encode("unicode_escape").decode()}"\n', 1))
    for command in (["info"], ["route", "--from", "entrance", "--to", "cafe"]):
        r = run_cli(command[0], demo_copy, *command[1:])
        assert r.rc == 0, r.text[-2000:]
        assert not any(c in r.text for c in "\x1b\x07\u202e\x9b"), repr(r.text[-500:])
        assert "\\u001b]0;pwned\\u0007" in r.out and "\\u202eexit" in r.out
    r = run_cli("route", demo_copy, "--from", "entrance", "--to", "cafe", "--json")
    assert r.rc == 0 and "\x1b" not in r.out and "\u202e" not in r.out, r.text[-2000:]
    assert any(EVIL in json.loads(line).get("text", "") for line in r.out.splitlines())  # JSON's own escapes


def test_f18_validate_exits_2_on_unreadable_yaml(demo_copy):
    (demo_copy / "venue.yaml").write_text("nodes: [\n")
    run_cli("validate", demo_copy).assert_clean_error(2, "venue.yaml:")


def test_f18_a_wrong_type_lon_does_not_hide_the_other_geo_checks(demo_copy):
    path = demo_copy / "venue.yaml"
    path.write_text(path.read_text() + "geo: {lat_deg: 123.0, lon_deg: east, bearing_deg: 9999.0}\n")
    r = run_cli("validate", demo_copy)
    assert "Traceback" not in r.text and r.rc in (1, 2), r.text
    assert "`lon_deg` must be a number" in r.text
    assert "geo.lat_deg` is 123" in r.text and "geo.bearing_deg` is 9999" in r.text


def test_f18_vision_colors_of_one_colour_are_single_colour_tape_never_a_resolved_order(tmp_path):
    """Issue 18 supports single-colour tape (it was refused here while the stage reported it backwards as resolved)."""
    rec = make_recording(tmp_path / "rec", n_frames=1)
    r = run_cli("vision", rec, "--colors", "blue,blue", "--json")
    assert r.rc == 0 and "Traceback" not in r.text, r.text
    assert '"order_resolved": true' not in r.text
    run_cli("vision", rec, "--colors", "blue,purple").assert_clean_error(2, "--colors", "purple")


def test_f18_a_quoted_comma_in_a_header_keeps_every_row(tmp_path):
    src = tmp_path / "data.csv"
    rows = "".join(f"{k / 100},0,0,9.81,0,0,0\n" for k in range(100))
    src.write_text('"t_s","ax","ay","az","gx","gy","gz"\n' + rows)
    rec = make_recording(tmp_path / "rec")
    (rec / "imu.csv").write_text('"t_s","ax","ay","az","gx","gy","gz","note, with a comma"\n'
                                 + rows.replace("\n", ",x\n"))
    r = run_cli("steps", rec, "--json")
    assert r.rc == 0, r.text[-2000:]
    summary = json.loads(r.out.splitlines()[-1])
    assert summary["duration_s"] == 0.99 and not any("dropped" in p for p in summary["problems"]), summary


def test_f18_a_repeated_column_name_is_an_error(tmp_path):
    rec = make_recording(tmp_path / "rec")
    (rec / "imu.csv").write_text("t_s,ax,ay,az,gx,gy,gz,ax\n" + "".join(f"{k / 100},0,0,9.81,0,0,0,5\n" for k in range(50)))
    run_cli("steps", rec).assert_clean_error(2, "'ax' is given twice", "columns 2 and 8")


def test_f18_two_columns_read_as_one_sensor_axis_in_a_phone_export(tmp_path):
    export = tmp_path / "export"
    export.mkdir()
    rows = "".join(f"{k / 100:.2f},0.1,0.2,9.81,0.001\n" for k in range(200))
    (export / "Accelerometer.csv").write_text(
        '"Time (s)","Acceleration x (m/s^2)","Acceleration y (m/s^2)","Acceleration z (m/s^2)","Acceleration x (g)"\n'
        + rows)
    (export / "Gyroscope.csv").write_text('"Time (s)","Gyroscope x (rad/s)","Gyroscope y (rad/s)","Gyroscope z (rad/s)"\n'
                                          + "".join(f"{k / 100:.2f},0,0,0\n" for k in range(200)))
    r = run_cli("import", "phyphox", export, "--out", tmp_path / "rec", watch=tmp_path)
    r.assert_clean_error(2, "Acceleration x (m/s^2)", "Acceleration x (g)")
    assert not (tmp_path / "rec").exists()
