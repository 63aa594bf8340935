"""The command line as an installer meets it (issue 21 bugs 9 and 10, ``--version``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from authoring.commands.author import venue_folder
from runtime import __version__
from runtime.cli import main

VENUES_DIR = Path(__file__).resolve().parents[2] / "venues"


def test_markers_export_and_author_take_a_bundled_id_from_any_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["markers", "demo-museum", "--out", str(tmp_path / "m.pdf")]) == 0
    assert main(["export", "demo-museum", "--geojson", str(tmp_path / "m.geojson")]) == 0
    assert (tmp_path / "m.pdf").stat().st_size > 1000 and (tmp_path / "m.geojson").stat().st_size > 1000
    assert venue_folder("demo-museum").resolve() == (VENUES_DIR / "demo-museum").resolve()
    assert venue_folder("brand-new") == Path("brand-new")  # no such venue: a new one here
    (tmp_path / "demo-museum").mkdir()  # a folder of that name here wins over the bundled one
    assert venue_folder("demo-museum") == Path("demo-museum")
    assert main(["markers", "no-such-venue", "--out", str(tmp_path / "x.pdf")]) == 2
    assert "no venue 'no-such-venue'" in capsys.readouterr().err


def test_validate_exits_2_on_broken_yaml_and_names_the_line_not_a_placeholder(tmp_path, capsys):
    (tmp_path / "venue.yaml").write_text("format: arianna-venue/1\nnodes: [\n  - {id: a\n", encoding="utf-8")
    assert main(["validate", str(tmp_path)]) == 2
    out = capsys.readouterr().out
    assert "[(file)]" not in out and "venue.yaml:" in out and "yaml-syntax" in out
    (tmp_path / "venue.yaml").write_bytes(b"\xff\xfe\x00garbage")
    assert main(["validate", str(tmp_path)]) == 2


def test_version(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0 and capsys.readouterr().out.strip() == f"arianna {__version__}"
