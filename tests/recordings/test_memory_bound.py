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
    # Lazy imports done first (scipy.signal's, for an irregular clock, is ~10 MB of modules:
    # a test run alone would count it): a small file with a jittery clock takes every path.
    rng = np.random.default_rng(0)
    warm = np.cumsum(0.01 * (1 + 0.3 * rng.uniform(-1, 1, 400)))
    read_recording(("t,a\n" + "".join(f"{x:.5f},1\n" for x in warm)).encode(),
                   name="warm.csv")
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


def _irregular_csv(rows: int) -> bytes:
    """Compact rows ("12.34567,3\n", ~11 bytes) on a clock whose intervals are 10 ms, and
    1.25 ms for 15 % of them: the fast stretches ask for a grid 8× finer than 100 Hz."""
    rng = np.random.default_rng(1)
    t = np.cumsum(np.where(rng.uniform(size=rows) < 0.15, 0.00125, 0.01))
    body = "".join(f"{x:.5f},{v}\n" for x, v in zip(t, rng.integers(0, 10, rows)))
    return ("t,a\n" + body).encode()


def test_an_irregular_clocks_fine_grid_stays_within_the_bound():
    # 1 M compact rows (12.9 MB): an 800 Hz fine grid of 0.87 M output samples took 200 MB
    # (the fine grid's times whole beside its interpolation) against the bound's 137 MB.
    # Now the grid's factor fits what the bound leaves (7×: 700 Hz), and the warning says so.
    data = _irregular_csv(1_000_000)
    outcome, peak = _peak(data, "irregular.csv")
    assert not isinstance(outcome, Exception), outcome
    assert peak <= K * len(data) + ALLOWANCE
    said = " ".join(outcome.warnings)
    assert "interpolated onto a 700 Hz grid" in said
    assert "needed a 800 Hz grid" in said and "may alias" in said


def test_a_small_irregular_file_gets_its_full_fine_grid():
    data = _irregular_csv(20_000)   # within the allowance: nothing cut
    outcome, _ = _peak(data, "small-irregular.csv")
    said = " ".join(outcome.warnings)
    assert "interpolated onto a 800 Hz grid" in said and "may alias" not in said


def test_the_blocked_interpolation_equals_the_whole_one():
    from fullcar.recordings.importer import timebase
    rng = np.random.default_rng(0)
    t0 = np.cumsum(rng.uniform(0.001, 0.01, 30_000))
    t0 -= t0[0]
    c = rng.normal(size=t0.size)
    n_fine = int(t0[-1] * 800) + 1
    whole = np.interp(np.arange(n_fine) / 800.0, t0, c)
    assert n_fine > 2 * timebase.INTERP_BLOCK   # several blocks and a partial one
    np.testing.assert_array_equal(timebase._interp_fine(n_fine, 800.0, t0, c), whole)
