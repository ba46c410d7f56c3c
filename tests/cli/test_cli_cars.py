"""The library's named cars from the shell: fullcar calibrate --save-as NAME, then fullcar
estimate --vehicle NAME names the car (its recordings and crossings); library cars,
car-export, car-delete, car-restore; a taken name refused before the fit."""

import hashlib
import json

import pytest

import fullcar
from fullcar.cli import main
from tests.estimation.test_calibration import LABS_CAR, _drive


def _write(path, rec):
    path.write_text("time (s),acc_z (m/s^2)\n" + "".join(
        f"{a:.4f},{b:.6f}\n" for a, b in zip(rec.t, rec.acc)), encoding="utf-8")
    return str(path)


@pytest.fixture
def drives(tmp_path):
    """One calibration drive (a small fit: kf and cf only) and a later drive."""
    drive = _write(tmp_path / "drive 0.csv", _drive(LABS_CAR, 15.0, 0))
    later = _write(tmp_path / "later.csv", _drive(LABS_CAR, 12.0, 11,
                                                  pressures=(1.8, 2.3, 2.3, 2.3)))
    return drive, later


CALIBRATE = ["--fit", "kf", "cf", "--speed-kmh", "14", "--bump-height", "0.03"]
ESTIMATE = ["--speed-kmh", "13", "--bump-height", "0.03"]


def test_calibrate_save_as_then_estimate_with_the_library_car(drives, tmp_path, capsys):
    drive, later = drives
    assert main(["calibrate", drive, *CALIBRATE, "--save-as", "lab Polo"]) == 0
    out = capsys.readouterr().out
    assert "→ the library's car 'lab Polo', calibrated on drive 0.csv (1 crossing)" in out
    store = fullcar.CarStore()
    car = store.car("lab Polo")
    fitted = float(out.split("kf: ")[1].split(" ")[0])   # as the calibration printed it
    assert car.vehicle.kf == pytest.approx(fitted, rel=1e-5) and fitted != fullcar.Vehicle().kf
    sha = hashlib.sha256(open(drive, "rb").read()).hexdigest()
    assert car.origin["recordings"] == [{"name": "drive 0.csv", "sha256": sha}]
    assert car.added_by.endswith("(shell)")

    assert main(["estimate", later, "--vehicle", "lab Polo", *ESTIMATE]) == 0
    out = capsys.readouterr().out
    assert "car: the library's car 'lab Polo', calibrated on drive 0.csv (1 crossing)" in out

    # Listed; exported as vehicle JSON that names it the same way; the file wins over a name.
    assert main(["library", "cars"]) == 0
    assert "lab Polo\tthe library's car 'lab Polo'" in capsys.readouterr().out
    exported = tmp_path / "mycar.json"
    assert main(["library", "car-export", "lab Polo", "-o", str(exported)]) == 0
    assert fullcar.Vehicle.load(exported) == car.vehicle
    assert main(["library", "car-export", "lab Polo", "-o", str(exported)]) == 2   # kept
    assert "exists already" in capsys.readouterr().err
    assert main(["estimate", later, "--vehicle", str(exported), *ESTIMATE]) == 0
    assert "car: the library's car 'lab Polo', calibrated on drive 0.csv" in \
        capsys.readouterr().out

    # Trash and back.
    assert main(["library", "car-delete", "lab Polo"]) == 0
    assert main(["estimate", later, "--vehicle", "lab Polo", *ESTIMATE]) == 2
    assert "lab Polo: no such vehicle file, and no car of that name" in capsys.readouterr().err
    assert main(["library", "trash"]) == 0
    assert "car\tlab Polo\tdeleted" in capsys.readouterr().out
    assert main(["library", "car-restore", "lab Polo"]) == 0
    assert fullcar.CarStore().get("lab Polo") == car.vehicle


def test_a_taken_name_is_refused_before_the_fit_and_a_file_can_be_kept(drives, tmp_path,
                                                                       capsys):
    drive, _later = drives
    path = tmp_path / "car.json"
    path.write_text(json.dumps({"kf": 30000.0}), encoding="utf-8")
    assert main(["library", "car-add", "lab Polo", str(path)]) == 0
    assert "'lab Polo', loaded from car.json: added" in capsys.readouterr().out
    assert main(["library", "car-add", "lab Polo", str(path)]) == 2
    assert "a car named 'lab Polo' is in the library already" in capsys.readouterr().err
    assert main(["calibrate", drive, *CALIBRATE, "--save-as", "lab  Polo"]) == 2
    err = capsys.readouterr().err
    assert "a car named 'lab Polo' is in the library already" in err and "--replace" in err
    assert fullcar.CarStore().get("lab Polo").kf == 30000.0
    path.write_text(json.dumps({"kf": -1.0}), encoding="utf-8")
    assert main(["library", "car-add", "bad", str(path)]) == 2
    assert "car 'bad'" in capsys.readouterr().err
    assert main(["simulate", "--vehicle", "lab Polo", "--duration", "0.5"]) == 0


def test_data_dir_names_the_library_for_save_as_and_vehicle(drives, tmp_path, capsys):
    # A second library (another lab's folder) beside $FULLCAR_DATA_DIR's: --data-dir on
    # calibrate, estimate and simulate reads and writes that one, and says so in --help.
    drive, later = drives
    other = str(tmp_path / "other library")
    assert main(["calibrate", drive, *CALIBRATE, "--save-as", "van", "--data-dir", other]) == 0
    capsys.readouterr()
    assert fullcar.CarStore(other).find("van") is not None
    assert fullcar.CarStore().find("van") is None
    assert main(["estimate", later, "--vehicle", "van", "--data-dir", other, *ESTIMATE]) == 0
    assert "car: the library's car 'van'" in capsys.readouterr().out
    assert main(["simulate", "--vehicle", "van", "--duration", "0.5", "--data-dir", other]) == 0
    assert main(["estimate", later, "--vehicle", "van", *ESTIMATE]) == 2   # not in the default
    capsys.readouterr()
    for command in ("calibrate", "estimate", "simulate"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert "the name of a car in the library" in text and "--data-dir" in text, command
