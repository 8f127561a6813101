"""Where the tests find the repository, their own data (``tests/data``) and ``../shared``."""

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
TEST_DATA = REPO / "tests" / "data"
