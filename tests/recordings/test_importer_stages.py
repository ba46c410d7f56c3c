"""The importer's stages alone and what issue 11 added to them: options validated first
(one ReadOptions for the library, the store and the form), a time-since-previous-sample
column, irregular samples resampled with an anti-alias filter, raw sensor counts."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fullcar import GRAVITY, ReadOptions, RecordingError, read_recording, read_with_options
from fullcar.recordings.importer.layout import find_layout
from fullcar.recordings.store import RecordingStore

# -- options ---------------------------------------------------------------------------

@pytest.mark.parametrize("field, value, words", [
    ("fs", 0, "fs must be a number > 0"),
    ("fs", float("nan"), "fs must be"),
    ("fs", True, "fs must be"),
    ("sensitivity", -4.9, "sensitivity must be"),
    ("count_scale", float("inf"), "count_scale must be"),
    ("unit", "furlongs", "unit must be one of m/s², g, mg, mV, V"),
    ("time_unit", "g", "time_unit must be one of s, ms, µs, ns"),
    ("delimiter", "|", "delimiter must be one of"),
    ("decimal", ";", "decimal must be one of"),
    ("vertical", "up", "vertical must be 'auto', 'axis' or 'gravity'"),
    ("column", 1.5, "column must be a column's name or 0-based index"),
    ("max_bytes", 0, "max_bytes must be"),
])
def test_a_bad_option_is_refused_naming_its_field_before_reading(field, value, words):
    with pytest.raises(RecordingError, match=words):
        ReadOptions(**{field: value})
    # read_recording validates first: the file (not even a table here) is never looked at.
    with pytest.raises(RecordingError, match=f"^data.csv: {words}"):
        read_recording(b"\x00 not a table", name="data.csv", **{field: value})


def test_aliases_pass_and_the_store_keeps_only_what_was_given(tmp_path):
    opts = ReadOptions.from_mapping({"unit": "m/s^2", "time_unit": "msec", "fs": None})
    assert opts.given() == {"unit": "m/s^2", "time_unit": "msec"}
    with pytest.raises(RecordingError, match=r"unknown import option.*colum.*expected some of"):
        ReadOptions.from_mapping({"colum": "z"})
    store = RecordingStore(tmp_path)
    data = b"t (s),acc_z (g)\n" + b"".join(f"{k / 100},{1 + 0.01 * (k % 7)}\n".encode()
                                            for k in range(300))
    entry, _ = store.add("a.csv", data, options=ReadOptions(unit="g"))
    assert entry.options == {"unit": "g"}
    assert store.open(entry.id).metadata["acc_unit"] == "g"
    with pytest.raises(RecordingError, match="unit must be"):
        store.add("b.csv", data + b"\n", options={"unit": "furlongs"})
    assert len(store.list()) == 1                                # nothing stored


def test_the_layout_stage_alone():
    lines = ["# Sample rate: 500 Hz", "time;acc (g)", "0,0;1,01", "0,002;0,99", "0,004;1,00"]
    warnings: list[str] = []
    layout = find_layout(lines, None, None, "x.csv", warnings)
    assert (layout.delimiter, layout.decimal, layout.first, layout.n_cols) == (";", ",", 2, 2)
    assert layout.names == ["time", "acc (g)"] and layout.metadata["Sample rate"] == "500 Hz"
    assert warnings == []


# -- a time-since-previous-sample column ----------------------------------------------

def _accel_analyzer(n=2000, seed=0):
    """Accelerometer Analyzer's export: no header, 'x y z dt', CRLF, dt in whole ms since the
    previous sample (0 first), a tilted phone in m/s²; the app holds readings."""
    rng = np.random.default_rng(seed)
    dt = rng.choice([4, 5, 5, 5, 6], size=n)
    dt[0] = 0
    t = np.cumsum(dt) / 1000
    z = 8.6 + 0.5 * np.sin(2 * np.pi * 2.0 * t)
    rows = [f"{-0.2:.3f} {4.5:.3f} {zz:.3f} {d}" for zz, d in zip(z, dt)]
    return ("\r\n".join(rows) + "\r\n").encode(), t, z


def test_a_column_of_intervals_is_summed_into_the_time_base():
    data, t, z = _accel_analyzer()
    # By default the headerless x, y, z carrying gravity together are projected (issue 28);
    # the one axis is compared here.
    auto = read_recording(data, name="tram.csv")
    assert auto.acc_column == "vertical (projection of column 1, column 2, column 3 on gravity)"
    rec = read_recording(data, name="tram.csv", vertical="axis")
    assert rec.metadata["time_column"] == "column 4"
    assert "summed from the intervals" in rec.metadata["time_unit"]
    assert rec.fs == pytest.approx(200.0, rel=1e-6)               # the 5 ms median
    assert rec.duration == pytest.approx(t[-1] - t[0], abs=1 / 200)
    assert rec.acc_column == "column 3"
    # The 2 Hz ride on the sum of the intervals (interpolation error ~1e-3 m/s²).
    np.testing.assert_allclose(rec.acc, np.interp(rec.t, t - t[0], z), atol=5e-3)


def test_an_interval_column_named_dt_and_what_is_not_one():
    t_ms = np.arange(500) * 10
    z_mg = 1000 + np.round(50 * np.sin(2 * np.pi * t_ms / 400))
    named = "dt (ms),acc_z (mg)\n" + "".join(f"10,{v:.0f}\n" for v in z_mg)
    rec = read_recording(named.encode(), name="named.csv")
    assert rec.metadata["time_column"] == "dt (ms)" and rec.fs == pytest.approx(100.0)
    # Whole milli-g around 1000 beside a clock: the vertical, not intervals.
    rows = "".join(f"{k} {v:.0f}\n" for k, v in zip(t_ms, z_mg))
    rec = read_recording(rows.encode(), name="mg.txt")
    assert rec.metadata["time_column"] == "column 1" and rec.acc_column == "column 2"
    assert np.mean(rec.acc) == pytest.approx(GRAVITY, rel=0.01)


# -- irregular samples -------------------------------------------------------------------

def _project(x, t, f):
    """Amplitude of the f Hz component of x(t) (least squares on sin, cos)."""
    basis = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t),
                             np.ones_like(t)])
    coef = np.linalg.lstsq(basis, x, rcond=None)[0]
    return float(np.hypot(coef[0], coef[1]))


def test_irregular_samples_are_resampled_without_aliasing():
    # 200 Hz on average with ±40 % jitter, a 3 Hz ride and a 70 Hz buzz; read at fs=50 Hz the
    # buzz would fold to 20 Hz with plain interpolation (measured: ~0.3 m/s² of 0.5).
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.003, 0.007, 4000))
    acc = GRAVITY + 1.0 * np.sin(2 * np.pi * 3.0 * t) + 0.5 * np.sin(2 * np.pi * 70.0 * t)
    data = "t (s),acc_z (m/s^2)\n" + "".join(f"{a:.6f},{b:.6f}\n" for a, b in zip(t, acc))
    rec = read_recording(data.encode(), name="jitter.csv", fs=50.0)
    assert rec.fs == 50.0
    inner = slice(50, -50)                                       # away from the FIR's edges
    tt = rec.t[inner] + t[0]
    assert _project(rec.acc[inner], tt, 20.0) < 0.02             # no alias
    assert _project(rec.acc[inner], tt, 3.0) == pytest.approx(1.0, abs=0.01)
    said = " ".join(rec.warnings)
    assert "jitter" in said and "low-passed at 25 Hz" in said


# -- raw counts --------------------------------------------------------------------------

def _esp32_counts(per_g=16384):
    """An ESP32 with an MPU-6050 at ±2 g: 'timestamp,ax,ay,az' in millis and int16 counts."""
    k = np.arange(1000)
    az = np.round(per_g * (1 + 0.05 * np.sin(2 * np.pi * 2.0 * k / 100)))
    rows = "".join(f"{1200 + 10 * i},{-120 + i % 3},{35},{int(v)}\n" for i, v in zip(k, az))
    return ("timestamp,ax,ay,az\n" + rows).encode(), az / per_g


def test_raw_counts_are_said_and_scaled_by_count_scale():
    data, az_g = _esp32_counts()
    rec = read_recording(data, name="esp32.csv")
    assert any("count_scale=1/16384" in w for w in rec.warnings), rec.warnings
    rec = read_recording(data, name="esp32.csv", count_scale=1 / 16384, unit="g")
    np.testing.assert_allclose(rec.acc, az_g * GRAVITY, rtol=1e-12)
    assert rec.fs == pytest.approx(100.0)
    np.testing.assert_allclose(np.mean(rec.channels["ax"]), -119 / 16384 * GRAVITY, rtol=1e-3)


def test_read_with_options_is_read_recording():
    data, _ = _esp32_counts()
    a = read_recording(data, name="e.csv", count_scale=1 / 16384, unit="g")
    b = read_with_options(data, ReadOptions(count_scale=1 / 16384, unit="g"), name="e.csv")
    np.testing.assert_array_equal(a.acc, b.acc)
    assert a.warnings == b.warnings


# -- exports recognised by their headers (generated with the real files' headers) -----------

_ANDRO_HEADER = ("GPS LATITUDE (degrees), GPS LONGITUDE (degrees), GPS SPEED (Kmh), "
                 "GPS ORIENTATION (°), TIME SINCE START (ms), DATE (YYYY-MO-DD HH-MI-SS_SSS), "
                 "ACCELEROMETER X (m/s²), ACCELEROMETER Y (m/s²), ACCELEROMETER Z (m/s²), "
                 "GRAVITY X (m/s²), GRAVITY Y (m/s²), GRAVITY Z (m/s²), "
                 "LINEAR ACCELERATION X (m/s²), LINEAR ACCELERATION Y (m/s²), "
                 "LINEAR ACCELERATION Z (m/s²), GYROSCOPE Yaw (rad/s)")


@pytest.mark.parametrize("encoding, square", [("latin-1", "²"), ("utf-8", "\ufffd"),
                                              ("utf-8", "Â²")])
def test_androsensor_export(encoding, square):
    # AndroSensor (Android): ", " separated, a date written 'YYYY-MO-DD HH-MI-SS_SSS', time
    # since start in ms at 10 Hz, raw, gravity and linear acceleration sets in m/s² (the
    # square written in Latin-1, or mangled by a re-save), GPS and gyroscope beside them.
    rows = []
    for k in range(600):
        t_ms = 100 * k + (k % 3)                                # the app's jitter
        z = 9.7 + 0.3 * np.sin(2 * np.pi * 1.5 * k / 10)
        rows.append(f"47.49, 19.04, {30 + k % 5}, 181°, {t_ms}, 2021-05-03 10-22-"
                    f"{k // 10 % 60:02d}_{t_ms % 1000:03d}, 0.41, 1.95, {z:.4f}, 0.40, 1.93, "
                    f"9.60, 0.01, 0.02, {z - 9.6:.4f}, 0.003")
    text = _ANDRO_HEADER.replace("²", square) + "\n" + "\n".join(rows) + "\n"
    rec = read_recording(text.encode(encoding, errors="replace"), name="Sensor_record.csv")
    assert rec.metadata["time_column"].startswith("TIME SINCE START")
    assert rec.fs == pytest.approx(10.0, rel=1e-3)
    # The raw accelerometer's axes (the first set), not gravity's or the linear ones.
    assert rec.acc_column.startswith("vertical (projection of ACCELEROMETER X")
    assert np.mean(rec.acc) == pytest.approx(np.sqrt(0.41**2 + 1.95**2 + 9.7**2), rel=0.01)
    assert rec.units["GRAVITY Z (m/s²)".replace("²", square)] == "m/s²"


def test_endaq_export_reads_its_range_headers_as_g():
    # enDAQ's CSV: 'Time' in Unix seconds, axes headed by the sensor's range, values in g.
    t = 1_650_000_000.0 + np.arange(5000) / 5000 * 1.0
    z = 1.0 + 0.2 * np.sin(2 * np.pi * 12.0 * (t - t[0]))
    rows = "".join(f"{a:.6f},{0.01:.4f},{-0.02:.4f},{b:.5f}\n" for a, b in zip(t, z))
    rec = read_recording(("Time,X (100g),Y (100g),Z (100g)\n" + rows).encode(),
                         name="endaq.csv", vertical="axis")
    assert rec.acc_column == "Z (100g)" and rec.metadata["acc_unit"] == "g"
    assert rec.fs == pytest.approx(5000.0, rel=1e-3)
    np.testing.assert_allclose(rec.acc, z * GRAVITY, rtol=1e-5, atol=1e-4)


def test_matlab_mobile_export():
    # MATLAB Mobile's acceleration log written by writetable: 'Timestamp,X,Y,Z', date-times
    # '16-Mar-2023 13:54:33.309' at 100 Hz, m/s² without a unit in the header.
    rows = []
    for k in range(1500):
        ms = 33309 + 10 * k
        stamp = f"16-Mar-2023 13:{54 + ms // 60000:02d}:{ms // 1000 % 60:02d}.{ms % 1000:03d}"
        z = 9.81 + 0.5 * np.sin(2 * np.pi * 2.0 * k / 100)
        rows.append(f"{stamp},{0.12:.4f},{-0.30 + 0.01 * (k % 5):.4f},{z:.4f}")
    rec = read_recording(("Timestamp,X,Y,Z\n" + "\n".join(rows) + "\n").encode(),
                         name="accel.csv")
    assert rec.metadata["time_column"] == "Timestamp" and rec.fs == pytest.approx(100.0)
    assert rec.acc_column.startswith("vertical (projection of X, Y, Z")
    assert rec.metadata["acc_unit"] == "m/s²"
    assert rec.duration == pytest.approx(14.99, abs=1e-6)


# -- issue 28: each new rule in its stage, alone -------------------------------------------

def test_units_an_axis_in_brackets_is_not_a_unit_and_a_suffix_can_be_foreign():
    from fullcar.recordings.importer.units import split_header
    assert split_header("G(x)") == ("G(x)", None)                        # Torque's axes
    assert split_header("Acceleration Sensor(Z axis)(g)")[1] == "g"
    assert split_header("travel_mm") == ("travel_mm", "?mm")
    assert split_header("time_ms")[1] == "ms"


@pytest.mark.parametrize("name, unit, values, expected, why", [
    ("Altitude", None, 9.8 + np.sin(np.arange(400) / 9), False, "an altitude"),
    ("SuspTravelFL", None, np.sin(np.arange(400)), False, "a suspension travel"),
    ("GPS Speed (Meters/second)", None, np.sin(np.arange(400)), False, "a speed"),
    ("locationLatitude", None, 9.8 + np.sin(np.arange(400)), False, "a latitude"),
    ("horizontalAccuracy", None, np.sin(np.arange(400)), False, "an accuracy"),
    ("x", "?rad/s", np.sin(np.arange(400)), False, "its unit rad/s"),
    ("G(z)", None, 1 + 0 * np.arange(400.0), True, "named as an acceleration"),
    ("gFz", None, np.zeros(400), True, "named as an acceleration"),
    ("column 3", None, 9.8 + np.sin(np.arange(400)), True, "at gravity's level"),
    ("z", None, np.random.default_rng(0).normal(0, 0.3, 400), True, "near 0 and vibrating"),
    ("column 2", None, 3.0 + 0.001 * np.arange(400.0), False, "neither at gravity's level"),
    ("column 1", None, np.arange(1.0, 401.0), False, "a counter"),
])
def test_vertical_stage_which_columns_are_accelerations(name, unit, values, expected, why):
    from fullcar.recordings.importer.vertical import acceleration_kind
    is_acc, said = acceleration_kind(name, unit, values)
    assert is_acc is expected and why in said


def test_layout_stage_a_units_row_and_a_source_row_under_the_header():
    lines = ["Format,3", "", "timestamp,elapsed_time,speed,z_acc,speed",
             "unix time,s,m/s,G,km/h", ",,100: gps,101: acc,200: calc",
             "1685613120.0,0.0,3.1,1.01,11", "1685613120.1,0.1,3.2,0.99,12"]
    warnings: list[str] = []
    layout = find_layout(lines, None, None, "rc.csv", warnings)
    assert layout.names == ["timestamp (unix time)", "elapsed_time (s)", "speed (m/s)",
                            "z_acc (G)", "speed (km/h)"]
    assert layout.metadata["Format"] == "3" and layout.first == 5
    assert any("Line 5, under the header, is not data" in w for w in warnings)


def test_layout_stage_missing_markers_and_mostly_text_rows_are_table_rows():
    lines = ["time,a,b,c", "0.0,-,1.0,N/A", "0.1,NaN,-,2.0", "0.2,1.0,,null"]
    assert find_layout(lines, None, None, "m.csv", []).first == 1
    # 2 numbers among 8 text fields: a row of a wide export, not a header.
    wide = ["t," + ",".join(f"name{j}" for j in range(8)) + ",az"] + \
        [f"{k / 10},{','.join('txt' for _ in range(8))},{9.8 + k % 3}" for k in range(5)]
    layout = find_layout(wide, None, None, "w.csv", [])
    assert layout.first == 1 and layout.n_cols == 10 and layout.has_header


def test_layout_stage_rates_in_a_preamble_misspelt_or_inside_a_line():
    from fullcar.recordings.importer.layout import fs_from_metadata
    assert fs_from_metadata({"Sampling freqeuncy": "500 Hz"}) == 500.0
    assert fs_from_metadata({"fs": "1,6 kHz"}) == 1600.0
    assert fs_from_metadata({"ODR": "400 sps"}) == 400.0
    assert fs_from_metadata({"Config": "data_rate = 2000.0 Hz, filter = 488 Hz"}) == 2000.0
    assert fs_from_metadata({"Range": "4 g", "Filter": "488 Hz"}) is None


@pytest.mark.parametrize("clock", [lambda k: f"{k / 100}",                   # the C parser
                                   lambda k: f"10:00:{k // 100:02d}.{k % 100:02d}"])  # by line
def test_table_stage_dashes_are_missing_values_not_text(clock):
    data = b"t,acc_z,rpm\n" + b"".join(f"{clock(k)},{9.8 + k % 3 / 10},{'-' if k % 2 else 800}\n"
                                       .encode() for k in range(200))
    rec = read_recording(data, name="dash.csv")
    assert not any("holds text" in w or "not a number" in w for w in rec.warnings)
    assert any("'rpm': 100 empty or invalid fields were filled" in w for w in rec.warnings)


@pytest.mark.parametrize("text, seconds", [
    ("13:28:0:169", 13 * 3600 + 28 * 60 + 0.169),        # ms after a colon, unpadded
    ("13:28:00:5", 13 * 3600 + 28 * 60 + 0.005),
    ("19:00:25:0160", 19 * 3600 + 25 + 0.016),           # 4 digits: a fraction
    ("9:5:3.25", 9 * 3600 + 5 * 60 + 3.25),
    ("10:22:05_123", 10 * 3600 + 22 * 60 + 5.123),
])
def test_timebase_clock_times(text, seconds):
    from fullcar.recordings.importer.timebase import text_time_seconds
    value, kind = text_time_seconds(text)
    assert kind == "clock" and value == pytest.approx(seconds, abs=1e-9)


def test_timebase_date_times():
    import datetime as dt

    from fullcar.recordings.importer.timebase import text_time_seconds
    utc = dt.UTC
    java = text_time_seconds("Wed Feb 23 06:37:13 GMT+08:00 2022")
    assert java == (dt.datetime(2022, 2, 22, 22, 37, 13, tzinfo=utc).timestamp(), "date")
    assert text_time_seconds("23-Feb-2022 06:34:27.403")[0] == pytest.approx(
        dt.datetime(2022, 2, 23, 6, 34, 27, 403000, tzinfo=utc).timestamp())
    assert text_time_seconds("2021-05-03 10-22-05_123")[0] == pytest.approx(
        dt.datetime(2021, 5, 3, 10, 22, 5, 123000, tzinfo=utc).timestamp())
    assert text_time_seconds("Wed Fbb 23 06:37:13 GMT 2022") is None


def test_timecolumn_stage_epoch_units_by_magnitude_and_step():
    from fullcar.recordings.importer.timecolumn import _time_unit_guess
    t = np.arange(100) * 0.01
    for scale, unit in ((1e9, "ns"), (1e6, "µs"), (1e3, "ms"), (1.0, "s")):
        factor, desc = _time_unit_guess(1.7e9 * scale + t * scale, None, "t", [])
        assert desc == f"{unit} (epoch)" and factor == pytest.approx(1 / scale)
    # Nanoseconds since boot (5 × 10¹²) have an epoch-ms magnitude: the 10⁷ step says ns.
    factor, desc = _time_unit_guess(5e12 + t * 1e9, None, "t", [])
    assert desc == "ns (epoch)" and factor == 1e-9


def test_timecolumn_stage_time_of_day_counter_and_repeats():
    from fullcar.recordings.importer.timecolumn import (
        hhmmss_seconds,
        is_counter,
        is_time_of_day,
        spread_repeats,
    )
    tod = np.repeat([134558.0, 134559.0, 134600.0, 134601.0], 5)
    assert is_time_of_day(tod, "col") and not is_time_of_day(np.arange(100.0, 200.0), "t")
    assert is_time_of_day(np.array([101010.5, 101011.0, 101011.5]), "UTC")
    np.testing.assert_array_equal(hhmmss_seconds(np.array([134600.25])), [13 * 3600 + 46 * 60
                                                                         + 0.25])
    assert is_counter("Sample", np.array([3.0, 7.0, 9.0])) and is_counter("x", np.arange(9.0))
    assert not is_counter("t", np.arange(9.0) * 0.5)
    warnings: list[str] = []
    t = np.repeat(np.arange(10.0), 8)[3:]                 # 8 rows a second, cut at the start
    spread, rate = spread_repeats(t, "UTC", warnings)
    assert rate == pytest.approx(8.0) and np.all(np.diff(spread) > 0)
    np.testing.assert_allclose(np.diff(spread), 0.125, atol=1e-12)
    assert spread_repeats(np.arange(20.0), "t", [])[1] is None


def test_timebase_stage_a_rate_too_low_names_the_bands():
    from fullcar.recordings.importer.timebase import check_rate
    w: list[str] = []
    check_rate(10.0, w)
    assert len(w) == 1 and "wheel hop (7–10 Hz)" in w[0] and "body modes" not in w[0]
    w = []
    check_rate(100.0, w)
    assert w == []


def test_acceleration_stage_static_level_above_gravity():
    from fullcar.recordings.importer.acceleration import check_static_level
    w: list[str] = []
    check_static_level(np.full(100, 1.8 * GRAVITY), "az", "g", w)
    assert "1.80 g" in w[0] and "count_scale=0.5556 with unit='g'" in w[0]
    w = []
    check_static_level(np.full(100, 2.0 * GRAVITY), "ch1", "mV", w)
    assert "sensitivity=" in w[0]
    w = []
    check_static_level(np.full(100, 1.05 * GRAVITY), "az", "g", w)
    assert w == []


def test_archive_stage_choice_and_refusals():
    import io
    import zipfile

    from fullcar.recordings.importer.archive import unpack

    def zipped(**members):
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as zf:
            for name, text in members.items():
                zf.writestr(name.replace("_", " ") + ".csv", text)
        return buf.getvalue()

    w: list[str] = []
    body, member = unpack(zipped(Gyroscope="g", Linear_Accelerometer="l", Accelerometer="a"),
                          "p.zip", 10**6, w)
    assert (body, member) == (b"a", "Accelerometer.csv") and "left aside" in w[0]
    assert unpack(zipped(drive="d"), "d.zip", 10**6, [])[1] == "drive.csv"    # the only one
    with pytest.raises(RecordingError, match=r"^bad\.zip: starts like a zip archive but cannot"):
        unpack(b"PK\x03\x04 not really", "bad.zip", 10**6, [])
    with pytest.raises(RecordingError, match="without a CSV or TXT file"):
        unpack(zipped(), "empty.zip", 10**6, [])


@settings(max_examples=80, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.binary(max_size=400))
def test_archive_stage_any_bytes_after_a_zip_signature(data):
    # Only RecordingError may escape the zip and xlsx readers.
    try:
        read_recording(b"PK\x03\x04" + data, name="fuzz.zip")
    except RecordingError as exc:
        assert str(exc).startswith("fuzz.zip")


def test_timebase_stage_a_rate_too_fine_for_the_span_is_refused_not_allocated():
    # A rate (given, or from a counter or a coarse clock) over a span the rows cannot fill:
    # 3 rows over 10⁶ s at 100 Hz would be 10⁸ grid points (found by a fuzz: 1.7 × 10⁹).
    import tracemalloc
    data = b"t (s),acc_z\n0,9.8\n1,9.9\n1000000,9.7\n"
    read_recording(b"t (s),acc_z\n0,9.8\n1,9.9\n2,9.7\n", name="warm.csv", fs=1.5)  # imports
    tracemalloc.start()
    with pytest.raises(RecordingError, match=r"would make a grid of 100,000,001 points"):
        read_recording(data, name="sparse.csv", fs=100.0)
    assert tracemalloc.get_traced_memory()[1] < 5_000_000
    tracemalloc.stop()
