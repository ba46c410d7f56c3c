"""An upload's import stays within what the server reserved for it (app/session/upload_memory.py):
the reservation (:func:`import_estimate`) is measured against the import's peak, traced,
for a phone's jittery clock and for a compact file whose clock bursts 8× faster."""

from __future__ import annotations

import tracemalloc

import pytest

from app.session.upload_memory import fine_grid_bytes, import_estimate, read_upload
from fullcar.recordings.recording import ReadOptions
from tests.recordings.test_memory_bound import _irregular_csv, _peak, _phone_csv


def _traced_upload(data: bytes):
    """(the Recording, tracemalloc's peak in bytes) of the server's import of ``data``."""
    _peak(b"t,a\n0,1\n0.01,2\n", "warm.csv")   # its warm-up: every lazy import done
    tracemalloc.start()
    try:
        rec = read_upload(data, ReadOptions(), "upload.csv")
    finally:
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    return rec, peak


@pytest.mark.parametrize("make, rows", [(_phone_csv, 200_000), (_irregular_csv, 1_000_000)],
                         ids=["phone, 7.7 MB", "bursty clock, 12.9 MB"])
def test_an_uploads_import_peaks_within_its_reservation(make, rows):
    # Measured: the phone 23.7 MB of 32.6 MB reserved (its 200 Hz fine grid kept); the bursty
    # clock 55.5 MB of 86.6 MB (the 800 Hz grid it needs cut to linear interpolation at
    # 100 Hz, said), where the importer's own bound let it take 98.3 MB (a 700 Hz grid).
    data = make(rows)
    _, peak = _traced_upload(data)
    assert peak <= import_estimate(data), (peak, import_estimate(data))


def test_a_phone_clock_keeps_its_fine_grid_and_a_bursty_one_is_cut_and_says_so():
    rec, _ = _traced_upload(_phone_csv(200_000))
    said = " ".join(rec.warnings)
    assert "interpolated onto a 200 Hz grid" in said and "may alias" not in said
    data = _irregular_csv(1_000_000)
    assert fine_grid_bytes(data) == len(data)
    rec, _ = _traced_upload(data)
    said = " ".join(rec.warnings)
    assert "needed a 800 Hz grid" in said and "may alias" in said


def test_an_imports_reservation_is_released_when_its_session_ends_before_it_finishes(
        monkeypatch):
    # Served, the import's result comes back on the session's loop; a session destroyed
    # meanwhile never runs that part. The reservation is returned by the worker itself.
    from app.session.config import upload_memory
    from app.views import uploads as uploads_view

    ran = []

    def session_gone(work, then, doc):   # the worker runs; the session's part never does
        ran.append(work())
    monkeypatch.setattr(uploads_view, "off_loop", session_gone)
    budget = upload_memory()
    before = budget.held_bytes
    uploads_view.Uploads().add("drive.csv", _phone_csv(2_000))
    assert len(ran) == 1 and ran[0] is not None    # imported, never handed back
    assert budget.held_bytes == before
