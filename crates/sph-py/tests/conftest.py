"""Shared fixtures: where the repository's case files are."""

from pathlib import Path

import pytest

CASES = Path(__file__).resolve().parents[3] / "cases"


def channel_length(flow: str, length: float, dimension: int = 2) -> dict:
    """Overrides that make the channel of cases/<flow>.toml `length` long (along x, and as deep
    along z in 3D)."""
    walls = {"couette": ["lower_plate", "upper_plate"], "poiseuille": ["plates"]}[flow]
    lo, hi = ([0.0, 0.0], [length, 1.0]) if dimension == 2 else ([0.0, 0.0, 0.0], [length, 1.0, length])
    o = {"dimension": dimension}
    for table in ["domain", "blocks.fluid", *[f"boundaries.{w}" for w in walls]]:
        o[f"{table}.min"], o[f"{table}.max"] = lo, hi
    if dimension == 3:
        o["domain.periodic"] = [True, False, True]
        if flow == "couette":
            o["boundaries.upper_plate.motion"] = {"kind": "translate", "velocity": [1.0, 0.0, 0.0]}
    return o


@pytest.fixture(scope="session")
def cases() -> Path:
    """The repository's cases/ folder."""
    assert CASES.is_dir(), f"{CASES} is missing: run the tests from a clone of the repository"
    return CASES
