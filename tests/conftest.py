"""Shared test fixtures: where the repository, the bundled venues and ../shared/data are."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
VENUES_DIR = REPO_ROOT / "venues"
SHARED_DATA = REPO_ROOT.parent / "shared" / "data"


@pytest.fixture
def shared_data() -> Path:
    """``../shared/data`` beside the repository; skips the test when it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real third-party data not found at {SHARED_DATA} (a fresh clone has no ../shared)")
    return SHARED_DATA


@pytest.fixture(scope="session", autouse=True)
def _venue_check_cache(tmp_path_factory):
    """The venue validation cache (runtime/venue/checkcache.py) of this test session: a temporary
    folder, never the user's ~/.cache (commands run as subprocesses inherit it)."""
    saved = os.environ.get("ARIANNA_CACHE_DIR")
    os.environ["ARIANNA_CACHE_DIR"] = str(tmp_path_factory.mktemp("arianna-cache"))
    yield
    if saved is None:
        os.environ.pop("ARIANNA_CACHE_DIR", None)
    else:
        os.environ["ARIANNA_CACHE_DIR"] = saved
