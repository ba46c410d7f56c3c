"""The Calibrate card without a server: uploads at gauged pressures → fullcar.calibrate → the
table, the before/after traces, Use this car, the vehicle JSON; bad input said by name."""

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
