"""Shared test fixtures.

Tests read their data from ``tests/data`` (:func:`test_data`), which is part of the repository. Only
what is on the paper's maps, which may not be redistributed, is read from ``../shared``
(:func:`shared_dir`), and those tests skip when it is absent (a user's fresh clone).
"""

import os
from pathlib import Path

import pytest

from repo_paths import REPO, SHARED, TEST_DATA  # noqa: F401 (REPO for the tests that ask conftest)

PAPER_MAP_FIXTURES = frozenset({"paper-example-T100R10-ovs"})
"""``mrtpp-problem/1`` fixtures built on the paper's example instance and large map: in ``../shared`` only."""


@pytest.fixture
def test_data() -> Path:
    """``tests/data``: the fixtures that ship with the repository (see ``tests/data/README.md``)."""
    return TEST_DATA


@pytest.fixture
def shared_dir() -> Path:
    """The ``../shared`` folder, or skip.

    Only for tests that need the paper's maps, which may not be redistributed: ``data/paper-large-map.json``,
    ``data/paper-medium-map.json``, ``data/paper-small-map.json``, the example instance
    ``data/paper-example-T100R10.json`` and the fixtures on them (``fixtures/ovs/paper-large-300-seed0.json``,
    ``fixtures/auction/paper-example-T100R10-ovs.json``), and the Neural A* authors' checkpoint under
    ``models/neural-astar``. Everything else a test reads is in ``tests/data``.
    """
    if not SHARED.is_dir():
        pytest.skip("needs the paper's maps or the Neural A* checkpoint from ../shared (not redistributable); "
                    "../shared is absent")
    return SHARED


@pytest.fixture
def auction_fixture(test_data):
    """``auction_fixture(name)``: the path of the ``mrtpp-problem/1`` fixture ``name``.

    From ``tests/data/auction``; a fixture on the paper's map (:data:`PAPER_MAP_FIXTURES`) comes from
    ``../shared/fixtures/auction`` and skips the test without it.
    """
    def path(name: str) -> Path:
        if name in PAPER_MAP_FIXTURES:
            if not SHARED.is_dir():
                pytest.skip(f"{name} is on the paper's example instance and large map (not redistributable); "
                            "../shared is absent")
            return SHARED / "fixtures" / "auction" / f"{name}.json"
        return test_data / "auction" / f"{name}.json"

    return path


@pytest.fixture(autouse=True, scope="session")
def best_known_registry(tmp_path_factory) -> Path:
    """The best-known registry of this test session: a fresh file, never the committed ``results/best-known.json``.

    Set as ``MRTPP_BEST_KNOWN`` for the whole session (before any fixture of narrower scope runs a grid), so
    every command a test runs, in this process or a child, offers its draws here.
    """
    path = tmp_path_factory.mktemp("registry") / "best-known.json"
    before = os.environ.get("MRTPP_BEST_KNOWN")
    os.environ["MRTPP_BEST_KNOWN"] = str(path)
    yield path
    if before is None:
        os.environ.pop("MRTPP_BEST_KNOWN", None)
    else:
        os.environ["MRTPP_BEST_KNOWN"] = before
