"""Opening a library entry fills the "Test metadata" form from what was stored with it
(issue 33: the form stayed blank, so saving the opened recording again lost sight of it)."""

from app.views.library import LibraryView
from app.views.uploads import Uploads
from fullcar.recordings.store import RecordingStore


def _csv(seed: int) -> bytes:
    return b"t,a\n" + b"".join(b"%.3f,%d\n" % (i / 100, (i * seed) % 7) for i in range(400))


META = {"date": "2026-12-01", "vehicle": "2003 VW Polo", "pressure_FL": 1.5,
        "pressure_FR": 2.3, "pressure_RL": 2.3, "pressure_RR": 2.2, "speed_kmh": 15.0,
        "bump": "campus bump, 0.45 × 0.05 m", "case": "B", "notes": "dry, two people"}


def _fill(view: LibraryView, meta: dict) -> None:
    view.date.value, view.vehicle.value = meta["date"], meta["vehicle"]
    for c, w in view.pressures.items():
        w.value = meta[f"pressure_{c}"]
    view.speed.value, view.bump.value = meta["speed_kmh"], meta["bump"]
    view.case.value, view.notes.value = meta["case"], meta["notes"]


def test_opening_an_entry_fills_the_metadata_form_with_its_stored_values(tmp_path):
    store = RecordingStore(tmp_path)
    saver = LibraryView(Uploads(max_bytes=10_000_000), store=store)
    saver.uploads.add("drive.csv", _csv(3))
    _fill(saver, META)
    saver.save_active()
    assert store.get(1).metadata == META
    # Another session (a fresh view, an empty form) opens it from the list.
    view = LibraryView(Uploads(max_bytes=10_000_000), store=store)
    view.entries.value = 1
    view.open_button.clicks += 1
    assert "Opened #1" in view.message.object
    assert view.date.value == "2026-12-01" and view.vehicle.value == "2003 VW Polo"
    assert {c: w.value for c, w in view.pressures.items()} == \
        {"FL": 1.5, "FR": 2.3, "RL": 2.3, "RR": 2.2}
    assert view.speed.value == 15.0 and view.bump.value == META["bump"]
    assert view.case.value == "B" and view.notes.value == "dry, two people"
    # What a save would store now is exactly what the entry holds.
    assert view.metadata() == META


def test_opening_an_entry_without_metadata_clears_the_previous_entrys(tmp_path):
    store = RecordingStore(tmp_path)
    view = LibraryView(Uploads(max_bytes=10_000_000), store=store)
    view.uploads.add("a.csv", _csv(1))
    _fill(view, META)
    view.save_active()
    store.add("b.csv", _csv(2))          # no metadata
    view.refresh()
    view.entries.value = 1
    view.open_selected()
    assert view.metadata() == META
    view.entries.value = 2
    view.open_selected()
    assert view.metadata() == {}
    assert view.case.value == "" and all(w.value is None for w in view.pressures.values())


def test_saving_an_opened_entry_after_editing_its_form_keeps_the_edit(tmp_path):
    # The same bytes are not stored twice; the form's edit must reach the entry all the same.
    store = RecordingStore(tmp_path)
    view = LibraryView(Uploads(max_bytes=10_000_000), store=store)
    view.uploads.add("drive.csv", _csv(5))
    _fill(view, META)
    view.save_active()
    view.entries.value = 1
    view.open_selected()
    view.notes.value = "wet, one person"
    view.save_active()
    assert "metadata updated" in view.message.object
    assert store.get(1).metadata == {**META, "notes": "wet, one person"}
    assert len(store.list()) == 1
    view.save_active()   # nothing changed: nothing said about metadata
    assert "metadata updated" not in view.message.object
