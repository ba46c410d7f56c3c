"""The importer's sample cap follows the bytes (issue 32): an import takes at most
MEMORY_MULTIPLE (8) times the table's bytes plus MEMORY_ALLOWANCE (32 MiB), and a file whose
rows are too short for that is refused before any row is parsed, by name and with the limit.

The bound is the docstring's promise, so it is written here as numbers, not read from the
constants: raising the cap (K, the allowance, or a lower bytes-per-sample estimate) lets the
pathological files below import, at ~17× their size, and the peak check fails."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from fullcar.recordings.recording import (
    MEMORY_ALLOWANCE,
    MEMORY_MULTIPLE,
    RecordingError,
    read_recording,
)

K, ALLOWANCE = 8, 32 * 1024 * 1024   # read_recording's docstring


def _peak(data: bytes, name: str):
    """(Recording or the RecordingError, tracemalloc's peak in bytes) of importing ``data``
    (the bytes themselves made before tracing, as the dashboard holds them)."""
    read_recording(b"t,a\n0,1\n0.01,2\n0.02,3\n", name="warm.csv")   # lazy imports done
    tracemalloc.start()
    try:
        outcome: object = read_recording(data, name=name)
    except RecordingError as exc:
        outcome = exc
    finally:
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    return outcome, peak


def _phone_csv(rows: int) -> bytes:
    """A phone's export: time and 3 axes, ~40 bytes a row, a jittery 100 Hz clock."""
    rng = np.random.default_rng(3)
    t = np.cumsum(0.01 * (1 + 0.2 * rng.uniform(-1, 1, rows)))
    a = rng.normal(0.0, 0.3, (rows, 3)) + np.array([0.1, 0.2, 9.81])
    body = "".join(f"{x:.5f},{p:.6f},{q:.6f},{r:.6f}\n" for x, (p, q, r) in zip(t, a))
    return ("time,ax,ay,az\n" + body).encode()


def test_the_documented_bound_is_the_one_enforced():
    assert (MEMORY_MULTIPLE, MEMORY_ALLOWANCE) == (K, ALLOWANCE)


def test_a_file_of_one_number_rows_is_refused_by_name_before_parsing():
    # 6 MB of "1\n": 3 M rows, 16 bytes of samples a row at the end, ~33 at the peak.
    data = b"a\n" + b"1\n" * 3_000_000
    outcome, peak = _peak(data, "dense.csv")
    assert peak <= K * len(data) + ALLOWANCE
    assert isinstance(outcome, RecordingError), "imported a file of 2-byte rows"
    msg = str(outcome)
    assert msg.startswith("dense.csv: 3,000,001 rows of 1 column in 6.0 MB")
    assert f"the limit of {K}× the file plus 32 MiB" in msg and "Split the recording" in msg
    assert peak < 10_000_000   # refused from the line count: nothing parsed (measured 2 MB)


def test_a_dense_file_within_the_allowance_imports_within_the_bound():
    # 0.5 M one-number rows (1 MB) fit in the allowance and import; the peak stays under it.
    data = b"a\n" + b"1\n2\n3\n4\n" * 125_000
    outcome, peak = _peak(data, "small-dense.csv")
    assert not isinstance(outcome, Exception), outcome
    assert outcome.t.size == 500_000
    assert peak <= K * len(data) + ALLOWANCE


def test_a_phone_csv_imports_within_a_few_times_its_size():
    data = _phone_csv(100_000)   # ~3.9 MB
    outcome, peak = _peak(data, "phone.csv")
    assert not isinstance(outcome, Exception), outcome
    assert outcome.t.size > 90_000 and outcome.fs == pytest.approx(100.0, rel=0.01)
    assert peak <= K * len(data) + ALLOWANCE
    assert peak <= 8 * len(data)   # measured 3.2×: far inside the cap, no allowance needed


def test_line_ends_of_every_kind_are_counted(tmp_path):
    from fullcar.recordings.importer.source import table_size
    assert table_size(b"a\n1\n2") == (3, 5)
    assert table_size(b"a\r1\r2\r") == (3, 6)          # an old Mac's CR alone
    assert table_size(b"a\r\n1\r\n") == (2, 6)
    path = tmp_path / "big.csv"
    path.write_bytes(b"a\n" + b"1\n" * 600_000)     # read in 1 MiB blocks
    assert table_size(path) == (600_001, 1_200_002)
