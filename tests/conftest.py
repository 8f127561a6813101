"""Shared test fixtures. Tests that read ``../shared`` skip when it is absent (a user's fresh clone)."""

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"


@pytest.fixture
def shared_dir() -> Path:
    """The ``../shared`` folder with the paper's maps and the reference fixtures, or skip."""
    if not SHARED.is_dir():
        pytest.skip("../shared is absent")
    return SHARED
