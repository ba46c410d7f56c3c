"""The Calibrate card without a server: uploads at gauged pressures → fullcar.calibrate → the
table, the before/after traces, Use this car, the vehicle JSON; bad input said by name; Save
to library as … and the library's cars with their own Use this car."""

import hashlib
import json

import numpy as np
import pytest

import fullcar
from app.dashboard import Dashboard
from app.views.calibrate import calibration_markdown, parse_pressures
from app.views.text import md_text
from tests.estimation.test_calibration import LABS_CAR, _drive

SPEEDS = (10.0, 15.0, 22.0)
PRESSURES = ((2.3, 2.3, 2.3, 2.3), (1.7, 2.3, 2.3, 2.3), (2.3, 2.3, 2.3, 2.3))


def _csv(rec: fullcar.Recording) -> bytes:
    return ("time (s),acc_z (m/s^2)\n" + "".join(f"{a:.4f},{b:.6f}\n"
                                                  for a, b in zip(rec.t, rec.acc))).encode()


@pytest.fixture(scope="module")
def calibrated():
    dash = Dashboard()
    dash.session.settings.param.update(speed_kmh=14.0, bump_height=0.03)
    names = []
    for seed, (v, p) in enumerate(zip(SPEEDS, PRESSURES)):
        name = f"<b>drive {seed}</b>.csv"   # user text: shown as text, never as markup
        assert dash.uploads.add(name, _csv(_drive(LABS_CAR, v, seed, pressures=p)))
        names.append(name)
    view = dash.calibrate_view
    view.recordings.value = names
    for name, p in zip(names, PRESSURES):
        view._pressures[name].value = " ".join(map(str, p))
    view.run()
    return dash, view


def test_the_card_calibrates_the_chosen_drives_and_shows_the_result(calibrated):
    dash, view = calibrated
    cal = view.calibration
    assert cal is not None and not dash.session.error
    assert cal.parameters["kf"].value == pytest.approx(LABS_CAR.kf, rel=0.03)
    text = view.pane.object
    assert "| kf |" in text and "95 % interval" in text
    assert "<b>" not in text and "&lt;b&gt;" in text
    data = view.source.data
    assert len(data["t"]) == len(data["measured"]) == len(data["after"]) > 100
    # The calibrated car explains the first crossing better than the base car did.
    after = np.sqrt(np.mean((np.asarray(data["after"]) - data["measured"]) ** 2))
    before = np.sqrt(np.mean((np.asarray(data["before"]) - data["measured"]) ** 2))
    assert after < 0.5 * before
    assert not view.use.disabled


def test_use_this_car_and_the_vehicle_json(calibrated):
    dash, view = calibrated
    saved = json.loads(view._json().getvalue())
    assert saved["calibration"]["crossings"] == 3
    assert fullcar.Vehicle.from_dict(saved) == view.calibration.vehicle
    view.use_car()
    assert dash.session.vehicle_settings.vehicle() == view.calibration.vehicle
    assert dash.session.result.scenarios["current"].vehicle == view.calibration.vehicle


def test_bad_pressures_and_no_choice_are_refused_by_name():
    dash = Dashboard()
    dash.calibrate_view.run()
    assert "choose the recordings" in dash.session.error
    with pytest.raises(ValueError, match=r"a\.csv: the gauged pressures must be four numbers"):
        parse_pressures("2.3 2.3", "a.csv")
    assert parse_pressures("2.3, 1.7; 2.3 2.3", "a.csv") == (2.3, 1.7, 2.3, 2.3)


def test_the_markdown_says_what_stays_undetermined():
    cal = fullcar.calibrate([_drive(LABS_CAR, v, s) for s, v in enumerate(SPEEDS)],
                            fullcar.Scenario(speed_kmh=14.0, road=fullcar.Bump(height=0.03)))
    assert md_text("Ir (roll inertia): these drives do not determine it") in \
        calibration_markdown(cal)


@pytest.fixture
def small_fit():
    """One drive, two parameters: a fit of a few seconds, enough for the library's part."""
    dash = Dashboard()
    dash.session.settings.param.update(speed_kmh=14.0, bump_height=0.03)
    data = _csv(_drive(LABS_CAR, 15.0, 0))
    assert dash.uploads.add("drive 0.csv", data)
    view = dash.calibrate_view
    view.widgets()   # the card opened: the library's list read (empty)
    assert view.cars.options == {} and view.use_library.disabled and view.keep.disabled
    view.recordings.value = ["drive 0.csv"]
    view.fit.value = ["kf", "cf"]
    view.run()
    assert view.calibration is not None and not dash.session.error
    return dash, view, hashlib.sha256(data).hexdigest()


def test_save_to_library_then_use_the_library_car(small_fit):
    dash, view, sha = small_fit
    cal = view.calibration
    view.car_name.value = "lab <b>Polo</b>"
    view.save_to_library()
    assert not dash.session.error, dash.session.error
    store = fullcar.CarStore()
    car = store.car("lab <b>Polo</b>")
    assert car.vehicle == cal.vehicle and car.vehicle.kf != fullcar.Vehicle().kf
    assert car.origin["recordings"] == [{"name": "drive 0.csv", "sha256": sha}]
    assert car.origin["crossings"] == 1 and car.added_by == "anonymous"
    assert "&lt;b&gt;" in view.library_note.object and "<b>" not in view.library_note.object
    # Listed and chosen; a second save under the name is refused naming the car.
    assert view.cars.value == "lab <b>Polo</b>" and not view.use_library.disabled
    assert "calibrated on drive 0.csv (1 crossing)" in next(iter(view.cars.options))
    view.save_to_library()
    assert "a car named 'lab <b>Polo</b>' is in the library already" in dash.session.error
    assert len(store.list()) == 1
    # Use it: the session's car is the library's, as the card's own Use this car does.
    dash.session.vehicle_settings.load(fullcar.Vehicle())
    assert dash.session.vehicle_settings.vehicle() == fullcar.Vehicle()
    view.use_library_car()
    assert dash.session.vehicle_settings.vehicle() == car.vehicle
    assert dash.session.result.scenarios["current"].vehicle == car.vehicle
    # An estimate now names the library's car.
    from fullcar.estimation.estimate import car_words
    assert car_words(dash.session.vehicle_settings.vehicle()) == car.words
    # Deleted meanwhile (another session, the shell): said, the session's car kept.
    store.delete("lab <b>Polo</b>")
    view.use_library_car()
    assert "no car named" in dash.session.error
    assert dash.session.vehicle_settings.vehicle() == car.vehicle


def test_a_library_car_moved_to_the_trash_from_the_card_can_be_restored(small_fit):
    dash, view, _sha = small_fit
    view.car_name.value = "old <i>van</i>"
    view.save_to_library()
    assert view.cars.value == "old <i>van</i>" and not view.trash_library.disabled
    view.trash_library_car()
    assert not dash.session.error, dash.session.error
    store = fullcar.CarStore()
    assert store.find("old <i>van</i>") is None and view.cars.options == {}
    assert view.trash_library.disabled and view.use_library.disabled
    assert "&lt;i&gt;" in view.library_note.object and "car-restore" in view.library_note.object
    (car, _when, who), = store.trash()
    assert car.name == "old <i>van</i>" and who == "anonymous"
    assert store.restore("old <i>van</i>").vehicle == view.calibration.vehicle
    # Trashed meanwhile elsewhere: the card says so instead of failing.
    view.refresh_cars()
    store.delete("old <i>van</i>")
    view.trash_library_car()
    assert "no car named" in dash.session.error
