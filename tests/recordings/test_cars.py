"""The library's named cars: a stored car comes back equal, a taken name is refused by name,
a delete goes to the trash and comes back, every change has its who and when."""

import hashlib
import json

import numpy as np
import pytest

import fullcar
from fullcar.recordings.cars import (
    MAX_CAR_JSON_BYTES,
    CarStore,
    calibrated_origin,
    file_origin,
)
from fullcar.recordings.store import RecordingStore

# Every field off Table 1, both damper slopes set: a field the store drops or mixes up shows.
CAR = fullcar.Vehicle(ms=1250.0, mf=58.0, mr=61.0, Ir=410.0, Ip=2500.0, kf=31000.0,
                      kr=22000.0, cf=4100.0, cr=2800.0, ktf=170000.0, ktr=190000.0,
                      cf_rebound=9500.0, cr_rebound=7000.0)


def _calibration(recordings=("a.csv", "b.csv"), crossings=3) -> fullcar.Calibration:
    return fullcar.Calibration(CAR, {}, np.zeros((0, 0)), ["Ir: not determined"], [], None,
                               name="the car calibrated on a.csv, b.csv (3 crossings)",
                               recordings=list(recordings), crossings=crossings)


def test_a_stored_car_comes_back_equal_with_where_it_came_from(tmp_path):
    store = CarStore(tmp_path)
    sha = [hashlib.sha256(b"a").hexdigest(), hashlib.sha256(b"b").hexdigest()]
    kept = store.add("lab Polo", CAR, origin=calibrated_origin(_calibration(), sha), who="ann")
    again = CarStore(tmp_path)   # another process's view of the same file
    assert again.get("lab Polo") == CAR
    assert again.get("lab Polo").to_dict() == CAR.to_dict()
    car = again.car("lab Polo")
    assert car.id == kept.id and car.added_by == "ann" and car.added_at
    assert [r["sha256"] for r in car.origin["recordings"]] == sha
    assert car.origin["crossings"] == 3 and car.origin["undetermined"] == ["Ir: not determined"]
    assert car.words == "the library's car 'lab Polo', calibrated on a.csv, b.csv (3 crossings)"
    # It lives in the recordings library's own file, which stays sound.
    assert again.path == RecordingStore(tmp_path).path and RecordingStore(tmp_path).check() == "ok"
    # As a vehicle file: what Vehicle.load reads, and what fullcar estimate names it by.
    text = again.vehicle_file("lab Polo")
    assert fullcar.Vehicle.from_json(text) == CAR
    assert json.loads(text)["calibration"]["name"] == car.words
    # An estimate with the stored car names it (dashboard: Use this car, then Estimate).
    from fullcar.estimation.estimate import car_words
    vehicle = again.get("lab Polo")
    assert car_words(vehicle) == car.words


def test_a_taken_name_is_refused_by_name_unless_replacing(tmp_path):
    store = CarStore(tmp_path)
    store.add("lab Polo", CAR, who="ann")
    with pytest.raises(fullcar.FullCarInputError, match="a car named 'lab Polo' is in the "
                       "library already"):
        store.add(" lab   Polo ", fullcar.Vehicle(), who="bo")   # spaces folded: the same name
    assert store.get("lab Polo") == CAR
    store.add("lab Polo", fullcar.Vehicle(), who="bo", replace=True)
    assert store.get("lab Polo") == fullcar.Vehicle() and len(store.list()) == 1
    (old, _at, by), = store.trash()   # the replaced one is kept, in the trash
    assert old.vehicle == CAR and by == "bo"


def test_delete_goes_to_the_trash_and_restore_brings_it_back(tmp_path):
    store = CarStore(tmp_path)
    store.add("lab Polo", CAR, who="ann")
    store.add("other", fullcar.Vehicle(), who="ann")
    store.delete("lab Polo", who="bo")
    assert [c.name for c in store.list()] == ["other"]
    with pytest.raises(KeyError, match="no car named 'lab Polo' in the library; the library "
                       "has other"):
        store.get("lab Polo")
    (car, at, by), = store.trash()
    assert car.name == "lab Polo" and by == "bo" and at
    # A new car took the name meanwhile: restoring is refused, naming it; nothing changes.
    store.add("lab Polo", fullcar.Vehicle(kf=40000.0))
    with pytest.raises(fullcar.FullCarInputError, match="'lab Polo' is in the library already"):
        store.restore("lab Polo", who="bo")
    store.delete("lab Polo")
    restored = store.restore("lab Polo", who="cy")   # the newest deletion comes back
    assert restored.vehicle.kf == 40000.0
    actions = [(who, action) for _at, who, action, _id, name in store.history()
               if name == "lab Polo"]
    assert actions == [("ann", "added"), ("bo", "moved to the trash"), ("?", "added"),
                       ("?", "moved to the trash"), ("cy", "restored")]
    # The recordings' history is their own: no car in it.
    assert RecordingStore(tmp_path).history() == []
    # After the trash's days the car is gone for good, and the purge is in the history.
    import datetime as dt
    assert store.purge_trash(now=dt.datetime.now(dt.UTC) + dt.timedelta(days=31)) == 1
    with pytest.raises(KeyError, match="in the trash"):
        store.restore("lab Polo")
    assert store.history()[-1][2] == "purged"


def test_values_are_checked_and_the_size_bounded_on_the_way_in(tmp_path):
    store = CarStore(tmp_path)
    with pytest.raises(fullcar.FullCarInputError, match=r"car 'x': .*kf must be"):
        store.add("x", '{"kf": -5}')
    with pytest.raises(fullcar.FullCarInputError, match="car 'x': unknown vehicle parameter"):
        store.add("x", '{"spring": 1}')
    with pytest.raises(fullcar.FullCarInputError, match="at most 64 kB"):
        store.add("x", b"{" + b" " * MAX_CAR_JSON_BYTES + b"}")
    with pytest.raises(fullcar.FullCarInputError, match="at most 64 kB"):
        store.add("x", CAR, origin={"kind": "calibrated",
                                    "undetermined": ["w" * 1999] * 40})
    with pytest.raises(fullcar.FullCarInputError, match="needs a name"):
        store.add("  ", CAR)
    with pytest.raises(fullcar.FullCarInputError, match="control"):
        store.add("a\u202eb", CAR)
    with pytest.raises(fullcar.FullCarInputError, match="sha256"):
        store.add("x", CAR, origin={"kind": "calibrated",
                                    "recordings": [{"name": "a", "sha256": "zz"}]})
    assert store.list() == [] and store.history() == []
    # A vehicle file's bytes, its calibration note skipped, its origin the file.
    data = json.dumps({**CAR.to_dict(), "calibration": {"name": "old"}}).encode()
    car = store.add("from file", data, origin=file_origin("/tmp/dir/mycar.json", data))
    assert car.vehicle == CAR and car.words == "the library's car 'from file', loaded from " \
        "mycar.json"


def test_recover_brings_a_set_aside_librarys_cars_back(tmp_path):
    # `fullcar library recover` used to bring back the recordings only: a lab's calibrated
    # cars in a damaged library were lost with it.
    import shutil
    import sqlite3

    old = tmp_path / "old"
    store = CarStore(old)
    kept = store.add("lab Polo", fullcar.Vehicle(kf=31000.0), who="ana",
                     origin={"kind": "calibrated",
                             "recordings": [{"name": "drive 0.csv", "sha256": "ab" * 32}],
                             "crossings": 2})
    store.add("gone", fullcar.Vehicle(kf=29000.0))
    store.delete("gone")                                   # the trash is not recovered
    copy = tmp_path / "set-aside.sqlite"
    shutil.copy(store.path, copy)
    with sqlite3.connect(copy) as db:                      # one row unreadable as a car
        db.execute("INSERT INTO cars (name, vehicle, origin, added_by, added_at) VALUES "
                   "('broken', '{\"kf\": -1}', '{}', 'bob', '2026-01-01')")
    new = CarStore(tmp_path / "new")
    new.add("lab Polo", fullcar.Vehicle(kf=40000.0))       # a name this library has already
    assert new.recover(copy, who="admin") == (0, 2)
    new.delete("lab Polo")
    assert new.recover(copy, who="admin") == (1, 1)
    car = new.car("lab Polo")
    assert car.vehicle == kept.vehicle and car.origin == kept.origin
    assert car.added_by == "admin (recovered; added by ana)"
    assert new.find("gone") is None and new.find("broken") is None
    # A library file from before named cars has no such table: nothing to recover, no error.
    bare = tmp_path / "bare.sqlite"
    sqlite3.connect(bare).close()
    assert new.recover(bare) == (0, 0)
