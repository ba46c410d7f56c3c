"""Shared fixtures: the seed's car, its Table 3 cases, and the real recordings folder."""

from pathlib import Path

import pytest

import fullcar

RECORDINGS = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "recordings"


@pytest.fixture
def table1() -> fullcar.Vehicle:
    return fullcar.Vehicle()


@pytest.fixture
def recordings_dir() -> Path:
    if not RECORDINGS.is_dir():
        pytest.skip(f"real drive recordings not found at {RECORDINGS} (shared/data is absent)")
    return RECORDINGS
