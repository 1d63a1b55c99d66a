"""Shared fixtures: where the repository's case files are."""

from pathlib import Path

import pytest

CASES = Path(__file__).resolve().parents[3] / "cases"


def channel_length(flow: str, length: float) -> dict:
    """Overrides that make the channel of cases/<flow>.toml `length` long (along x)."""
    walls = {"couette": ["lower_plate", "upper_plate"], "poiseuille": ["plates"]}[flow]
    box = [length, 1.0]
    return {"domain.max": box, "blocks.fluid.max": box, **{f"boundaries.{w}.max": box for w in walls}}


@pytest.fixture(scope="session")
def cases() -> Path:
    """The repository's cases/ folder."""
    assert CASES.is_dir(), f"{CASES} is missing: run the tests from a clone of the repository"
    return CASES
