"""Paths to the real public logs in ../shared/data, read in place (never copied)."""

from __future__ import annotations

from pathlib import Path

import pytest

SHARED_DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"


def shared(relative: str) -> Path:
    """Return a shared log, or skip the test when it is not beside this clone."""
    path = SHARED_DATA / relative
    if not path.exists():
        pytest.skip(f"{path} is absent: the shared real logs are not beside this clone")
    return path
