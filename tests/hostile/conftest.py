"""Fixtures of the attack suite (the harness itself is in :mod:`tests.hostile.hostile_helpers`)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.hostile.hostile_helpers import REPO


@pytest.fixture
def demo_copy(tmp_path: Path) -> Path:
    """A copy of the bundled demo venue in its own folder."""
    folder = tmp_path / "venue"
    folder.mkdir()
    (folder / "venue.yaml").write_bytes((REPO / "venues" / "demo-museum" / "venue.yaml").read_bytes())
    return folder
