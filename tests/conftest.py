"""Shared fixtures: the seed's car, its Table 3 cases, and the real recordings folder."""

from pathlib import Path

import pytest

import fullcar

RECORDINGS = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "recordings"


@pytest.fixture(autouse=True)
def _private_data_dir(tmp_path, monkeypatch):
    """Each test gets its own recordings library, never the user's."""
    monkeypatch.setenv("FULLCAR_DATA_DIR", str(tmp_path / "fullcar-data"))


@pytest.fixture
def table1() -> fullcar.Vehicle:
    return fullcar.Vehicle()


@pytest.fixture
def recordings_dir() -> Path:
    if not RECORDINGS.is_dir():
        pytest.skip(f"real drive recordings not found at {RECORDINGS} (shared/data is absent)")
    return RECORDINGS
