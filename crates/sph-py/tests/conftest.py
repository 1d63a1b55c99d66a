"""Shared fixtures: where the repository's case files are."""

from pathlib import Path

import pytest

CASES = Path(__file__).resolve().parents[3] / "cases"


@pytest.fixture(scope="session")
def cases() -> Path:
    """The repository's cases/ folder."""
    assert CASES.is_dir(), f"{CASES} is missing: run the tests from a clone of the repository"
    return CASES
