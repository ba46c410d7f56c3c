"""The `fullcar` command as a user runs it."""

import csv
import subprocess
import sys

import numpy as np
import pytest

import fullcar


def run(*args):
    return subprocess.run([sys.executable, "-m", "fullcar", *args], capture_output=True,
                          text=True, timeout=120)


def test_version_and_help_on_every_command():
    done = run("--version")
    assert done.returncode == 0 and done.stdout.strip() == f"fullcar {fullcar.__version__}"
    for cmd in ("serve", "simulate", "sweep", "library", "reproduce", "events", "estimate"):
        done = run(cmd, "--help")
        assert done.returncode == 0 and "usage: fullcar" in done.stdout, cmd


def test_simulate_prints_the_energy_table_and_writes_signals(tmp_path):
    out = tmp_path / "signals.csv"
    done = run("simulate", "--pressures", "1.5", "2.3", "2.3", "2.3", "--speed-kmh", "12",
               "--bump-height", "0.03", "--duration", "3", "--signal", "body_acc_FL",
               "--signal", "heave", "-o", str(out))
    assert done.returncode == 0, done.stderr
    assert "baseline (all standard)" in done.stdout and "1.5/2.3/2.3/2.3 bar" in done.stdout
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["t (s)", "body_acc_FL baseline", "body_acc_FL case", "heave baseline",
                       "heave case"]
    assert len(rows) == 3001 + 1
    # The printed delta is the library's own energy change for the same runs.
    base = fullcar.Scenario(speed_kmh=12, road=fullcar.Bump(height=0.03))
    r = fullcar.simulate([base, base.with_(pressures=(1.5, 2.3, 2.3, 2.3))], duration=3.0,
                         outputs=["body_acc_FL"])
    e = fullcar.signal_energy(r["body_acc_FL"], r.fs)
    assert f"{100 * (e[1] / e[0] - 1):+.2f}" in done.stdout


@pytest.mark.parametrize("args, words", [
    (("simulate", "--pressures", "0", "2", "2", "2"), "tyre pressure must be > 0"),
    (("simulate", "--bump-height", "-1"), "Bump.height"),
    (("simulate", "--vehicle", "/nonexistent/car.json"), "car.json"),
])
def test_bad_parameters_are_one_clear_line(args, words):
    done = run(*args)
    assert done.returncode == 2 and words in done.stderr and "Traceback" not in done.stderr


def test_reproduce_prints_the_seed_beside_the_model():
    done = run("reproduce", "--speeds-kmh", "10", "20")
    assert done.returncode == 0, done.stderr
    assert "+30.5 %" in done.stdout and "+27.0 %" in done.stdout and "+28.2 %" in done.stdout
    assert "| 10 |" in done.stdout and "| 20 |" in done.stdout


def test_reproduce_numbers_against_an_independent_integrator():
    # Golden values by other means: solve_ivp (DOP853) on the scalar equations with the
    # max(0, ·) tyre over the continuous bump, energies over the report's own duration.
    # Measured agreement: 1.25e-4 of each energy, 4e-4 points on each delta.
    from fullcar.seed.cases import table3_cases
    from fullcar.seed.reproduce import table3_report
    from tests.reference import reference_body_acc_fl
    rows = table3_report()
    scen = [fullcar.Scenario(pressures=c.pressures) for c in table3_cases()]
    duration = max(s.default_duration() for s in scen)
    t = np.arange(round(duration * 1000) + 1) / 1000
    golden = [float(np.sum(reference_body_acc_fl(s, t) ** 2) / 1000) for s in scen]
    for row, e in zip(rows, golden):
        assert row["energy"] == pytest.approx(e, rel=4e-4), row["case"]
        assert row["delta_pct"] == pytest.approx(100 * (e / golden[0] - 1), abs=1.5e-3)
    out = subprocess.run([sys.executable, "-m", "fullcar", "reproduce", "--speeds-kmh", "15"],
                         capture_output=True, text=True, check=True).stdout
    printed = [float(line.split("|")[3]) for line in out.splitlines()
               if line.startswith(("| A ", "| B ", "| C ", "| D "))][:4]
    for p, e in zip(printed, golden):   # printed to 4 significant digits
        assert abs(p - e) <= 5e-4 * e + 0.5 * 10 ** (np.floor(np.log10(e)) - 3)
    assert "| B passenger wheel (FL) at 1.5 bar | 1.5/2.3/2.3/2.3 |" in out


def test_contact_setting_reaches_simulate_and_sweep_configs(tmp_path):
    uni = run("simulate", "--pressures", "2.3", "2.3", "2.3", "2.3")
    lin = run("simulate", "--pressures", "2.3", "2.3", "2.3", "2.3", "--contact", "linear")
    assert uni.returncode == 0 and lin.returncode == 0
    assert "unilateral tyre contact" in uni.stdout and "linear tyre contact" in lin.stdout
    # MODEL.md: case A at 15 km/h, ≈ 12.0 (unilateral) and ≈ 13.95 (m/s²)²·s (linear).
    assert " 12.03" in uni.stdout.splitlines()[2] and " 13.948" in lin.stdout.splitlines()[2]
    assert "FL airborne for" in uni.stdout and "linear tyre pulls" in lin.stdout
    bad = run("simulate", "--contact", "sticky")
    assert bad.returncode == 2 and "invalid choice" in bad.stderr
    from fullcar.analysis.sweep import sweep_config
    base, _, _ = sweep_config({"base": {"contact": "linear"}, "grid": {"pressure_FL": [2.0]}})
    assert base.contact == "linear"
    with pytest.raises(ValueError, match="contact"):
        sweep_config({"base": {"contact": "sticky"}, "grid": {"pressure_FL": [2.0]}})


def test_events_and_estimate_from_the_command_line(tmp_path, capsys):
    from fullcar.cli.commands import main
    from tests.drives import drive, phone_csv
    t, acc = drive((10.0, 15.0, 20.0), (12.0, 31.0, 47.0), fs=100.0)
    path = tmp_path / "drive.csv"
    path.write_bytes(phone_csv(t, acc, tilt_deg=25.0))
    out_csv = tmp_path / "events.csv"
    assert main(["events", str(path), "-o", str(out_csv)]) == 0
    text = capsys.readouterr().out
    assert "3 crossing(s)" in text and "projection of ax" in text
    rows = list(csv.DictReader(out_csv.open()))
    assert [round(float(r["t_s"])) for r in rows] == [12, 31, 47]
    assert float(rows[1]["speed_kmh"]) == pytest.approx(15.0, rel=0.1)
    assert main(["estimate", str(path), "--speed-kmh", "14", "--bump-height", "0.02",
                 "--all-crossings"]) == 0
    text = capsys.readouterr().out
    assert "fitted on 3 crossing(s)" in text and "speed #3" in text
    fl = float(text.split("FL: ")[1].split(" bar")[0])
    assert fl == pytest.approx(2.3, abs=0.03)             # the drive's tyres are standard
    assert "detectable drop in FL" in text and "FMVSS 138" in text
    assert main(["estimate", str(path), "--fs", "-1"]) == 2   # a bad option, one clear line
    assert "fs must be" in capsys.readouterr().err
