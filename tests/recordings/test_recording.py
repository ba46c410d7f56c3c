"""The importer on real recordings and on generated files with every quirk real files have."""

import io
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fullcar import GRAVITY, RecordingError, read_recording

FS = 200.0
N = 400
T = np.arange(N) / FS
ACC = 9.81 + 0.8 * np.sin(2 * np.pi * 3.0 * T)  # gravity plus a 3 Hz ride


def _csv(rows, sep=",", header=None, eol="\n", decimal=".", preamble=(), trailing=False):
    lines = list(preamble)
    if header:
        lines.append(sep.join(header) + (sep if trailing else ""))
    for row in rows:
        cells = [repr(float(v)) if isinstance(v, float) else str(v) for v in row]
        if decimal == ",":
            cells = [c.replace(".", ",") for c in cells]
        lines.append(sep.join(cells) + (sep if trailing else ""))
    return (eol.join(lines) + eol).encode("utf-8")


def _check_basic(rec, fs=FS, n=N, acc=ACC):
    assert rec.fs == pytest.approx(fs, rel=1e-6)
    assert rec.t.size == n and rec.t[0] == 0
    np.testing.assert_allclose(rec.acc, acc, rtol=1e-6, atol=1e-6)


# -- real recordings ------------------------------------------------------------------

def test_phyphox_accelerometer_real(recordings_dir):
    path = recordings_dir / "phyphox-iphone-car" / "Accelerometer.csv"
    rec = read_recording(path, vertical="axis")
    assert rec.name == "Accelerometer.csv"
    assert rec.fs == pytest.approx(99.6, abs=0.2)
    assert rec.duration == pytest.approx(108, abs=2)
    assert rec.acc_column == "Z (m/s^2)" and rec.acc.mean() == pytest.approx(9.7, abs=0.3)
    assert set(rec.channels) == {"X (m/s^2)", "Y (m/s^2)", "Z (m/s^2)"}
    assert any("carries gravity" in w for w in rec.warnings)
    auto = read_recording(path)                        # by default: X, Y, Z on gravity
    assert auto.acc_column == "vertical (projection of X (m/s^2), Y (m/s^2), Z (m/s^2) on gravity)"
    assert auto.acc.mean() == pytest.approx(9.8, abs=0.1)   # |g| (Z alone: 9.7, tilted)


def test_accelerometer_analyzer_real_sums_its_interval_column(recordings_dir):
    # x y z dt, no header, CRLF; the author's metadata.json: 200 Hz, 11:37:31–11:42:24.
    rec = read_recording(recordings_dir / "accelanalyzer-tram" / "03_L4_CKD_T3M.csv",
                         vertical="axis")
    assert rec.metadata["time_column"] == "column 4"
    assert rec.fs == pytest.approx(200.0, rel=1e-4)
    assert rec.duration == pytest.approx(293.0, abs=1.5)
    assert rec.acc_column == "column 3" and rec.acc.mean() == pytest.approx(9.5, abs=0.3)
    assert not any("clipped" in w for w in rec.warnings)   # held readings, 8 g range


def test_phyphox_linear_accelerometer_real_file_name_with_space(recordings_dir):
    rec = read_recording(recordings_dir / "phyphox-iphone-car" / "Linear Accelerometer.csv")
    assert abs(rec.acc.mean()) < 0.5  # gravity removed by the phone
    assert rec.metadata["time_unit"] == "s"


def test_phyphox_gyroscope_and_location_are_refused_clearly(recordings_dir):
    for f in ("Gyroscope.csv", "Location.csv"):
        with pytest.raises(RecordingError,
                           match=f"{f}: no vertical acceleration in this file; its columns"):
            read_recording(recordings_dir / "phyphox-iphone-car" / f)


def test_sensorlog_real_reads_beside_its_text_columns(recordings_dir):
    # Refused before ("found no table of numbers": text cells rejected every row).
    path = recordings_dir / "sensorlog-iphonex-car" / "dataset1_phone.csv"
    rec = read_recording(path, vertical="axis")
    assert rec.metadata["time_column"] == "accelerometerTimestamp_sinceReboot(s)"
    assert rec.fs == pytest.approx(10.0, rel=0.02)               # not the 1 Hz GPS clock
    assert rec.acc_column == "accelerometerAccelerationX(G)"     # landscape: gravity on X
    auto = read_recording(path)   # the raw accelerometer's X, Y, Z, not the gravity estimate
    assert auto.acc_column.startswith("vertical (projection of accelerometerAccelerationX(G),")
    assert abs(np.mean(rec.acc)) == pytest.approx(GRAVITY, rel=0.05)
    assert rec.duration == pytest.approx(342, rel=0.02)


def test_labview_lvm_real_finds_its_table_after_the_header_blocks(recordings_dir):
    # Refused before: every row starts with an empty field. Its header block gives each
    # channel's Delta_X: the accelerometers every 0.586 ms (12375 samples), the excitation
    # channels every 0.606 ms, a user's 'time' channel by sample; the header line ends with
    # LabVIEW's Comment column. Read with only its unit (volts) given.
    rec = read_recording(recordings_dir / "labview-lvm-shaker" / "vibration_0.4.lvm", unit="V")
    assert rec.fs == pytest.approx(1 / 0.000586, rel=1e-6)
    assert rec.t.size == 12375 and rec.duration == pytest.approx(12374 * 0.000586, rel=1e-6)
    assert rec.acc_column == "accelerometer_base"
    assert set(rec.channels) == {"excitation_composite", "accelerometer_base",
                                 "accelerometer_board"}


def test_physics_toolbox_real_reads_its_clock_and_says_its_phone_is_tilted(recordings_dir):
    # Refused before (the clock-time text column): now its clock (hh:mm:ss:ffff) is the
    # time base (~200 Hz, 306 s, irregular); gravity is split between gFx and gFz, which is
    # said rather than hidden, and gives the axes' unit (g, though no header says so).
    path = recordings_dir / "physics-toolbox-citroen-c1" / "2023-03-0119.00.24.csv"
    rec = read_recording(path, vertical="axis")
    assert rec.metadata["time_column"] == "time"
    assert rec.fs == pytest.approx(200.0, rel=0.02)
    assert rec.duration == pytest.approx(306.0, rel=0.01)
    assert rec.acc_column != "TgF"                                # the magnitude, never an axis
    assert rec.metadata["acc_unit"] == "g"
    assert any("sensor is tilted" in w for w in rec.warnings)
    # By default the axes are projected on gravity, the tilt said once, by the projection.
    auto = read_recording(path)
    assert auto.acc_column == "vertical (projection of gFx, gFy, gFz on gravity)"
    assert any("the mount is tilted" in w for w in auto.warnings)
    assert not any("sensor is tilted" in w for w in auto.warnings)


def test_smartphone_bumps_real(recordings_dir):
    files = sorted((recordings_dir / "smartphone-bumps-50hz").glob("*.csv"))
    assert files
    for f in files:
        rec = read_recording(f, fs=50.0)
        assert rec.fs == 50.0 and rec.acc_column == "acc_z"
        assert 1.0 <= rec.duration <= 8.0
        assert 8.0 < rec.acc.mean() < 12.0
    rec = read_recording(files[0])
    assert any("No time column" in w for w in rec.warnings)


# -- generated quirks -----------------------------------------------------------------

@pytest.mark.parametrize("sep", [",", ";", "\t", " "])
def test_separators(sep):
    data = _csv(zip(T, ACC), sep=sep, header=["time_s", "acc_z"])
    rec = read_recording(data, name="sep.csv")
    _check_basic(rec)
    assert rec.metadata["time_column"] == "time_s"


def test_no_header_names_by_position_and_says_so():
    rec = read_recording(_csv(zip(T, ACC)))
    _check_basic(rec)
    assert any("No header" in w for w in rec.warnings)


def test_quoted_headers_with_units_and_g():
    data = _csv(zip(T, ACC / 9.80665, 0.1 * np.ones(N)),
                header=['"Time (s)"', '"Acc Z (g)"', '"Acc X (g)"'])
    rec = read_recording(data, vertical="axis")
    _check_basic(rec)
    assert rec.units["Acc X"] if False else rec.units["Acc X (g)"] == "m/s²"


def test_preamble_lines_before_the_table_become_metadata():
    pre = ["DAQ export v2.1", "Sample rate: 200 Hz", "Channel: front left shock top", ""]
    rec = read_recording(_csv(zip(T, ACC), header=["Time [s]", "Accel [m/s^2]"], preamble=pre))
    _check_basic(rec)
    assert rec.metadata["Sample rate"] == "200 Hz"


def test_decimal_commas_with_semicolons():
    rec = read_recording(_csv(zip(T, ACC), sep=";", decimal=",", header=["t (s)", "az (m/s²)"]))
    _check_basic(rec)
    assert rec.metadata["decimal"] == ","


def test_trailing_separators_crlf_bom_and_utf8_header():
    data = codecs_bom() + _csv(zip(T, ACC), header=["Zeit (s)", "Beschleunigung Z (m/s²) °"],
                               eol="\r\n", trailing=True)
    rec = read_recording(data)
    _check_basic(rec)


def codecs_bom():
    import codecs
    return codecs.BOM_UTF8


@pytest.mark.parametrize("unit, scale, t0", [("ms", 1e3, 0.0), ("us", 1e6, 0.0),
                                             ("epoch_s", 1.0, 1.7e9), ("epoch_ms", 1e3, 1.7e12)])
def test_time_units(unit, scale, t0):
    t = t0 + T * scale
    name = {"ms": "time_ms", "us": "time_us", "epoch_s": "timestamp", "epoch_ms": "timestamp"}
    rows = [(f"{a:.3f}", f"{b:.9f}") for a, b in zip(t, ACC)]
    rec = read_recording(_csv(rows, header=[name[unit], "acc_z"]))
    _check_basic(rec)


def test_no_time_column_with_stated_rate():
    rec = read_recording(_csv([(f"{a:.9f}",) for a in ACC], header=["acc_z"]), fs=FS)
    _check_basic(rec)


def test_irregular_duplicated_and_backward_timestamps():
    rng = np.random.default_rng(2)
    t = T + rng.uniform(-0.2, 0.2, N) / FS  # 20 % jitter
    t[100] = t[99]             # a duplicate
    t[200] = t[198] - 0.001    # a step backward
    acc = 9.81 + 0.8 * np.sin(2 * np.pi * 3.0 * t)
    rec = read_recording(_csv([(f"{a:.6f}", f"{b:.9f}") for a, b in zip(t, acc)],
                              header=["time (s)", "acc_z (m/s^2)"]))
    assert any("duplicated" in w and w.startswith("1 ") for w in rec.warnings)
    assert any("backward" in w and w.startswith("1 ") for w in rec.warnings)
    assert any("interpolated" in w for w in rec.warnings)
    np.testing.assert_allclose(np.diff(rec.t), 1 / rec.fs)
    truth = 9.81 + 0.8 * np.sin(2 * np.pi * 3.0 * (rec.t + t[0]))
    assert np.abs(rec.acc - truth).max() < 0.05


@pytest.mark.parametrize("unit, factor, kwargs", [
    ("g", 1 / 9.80665, {}), ("mg", 1000 / 9.80665, {}),
    ("mV", 4.986, {}), ("V", 4.986e-3, {}), ("mV", 10.0, {"sensitivity": 10.0}),
])
def test_units_from_header(unit, factor, kwargs):
    rec = read_recording(_csv([(f"{a:.6f}", f"{b * factor:.9f}") for a, b in zip(T, ACC)],
                              header=["t (s)", f"a ({unit})"]), **kwargs)
    _check_basic(rec)


def test_unit_hint_and_unlabelled_mg_guess():
    rows = [(f"{a:.6f}", f"{b * 1000 / 9.80665:.6f}") for a, b in zip(T, ACC)]
    rec = read_recording(_csv(rows, header=["t (s)", "acc_z"]))
    _check_basic(rec)
    assert any("read as mg" in w for w in rec.warnings)
    rec2 = read_recording(_csv(rows, header=["t (s)", "acc_z"]), unit="mg")
    _check_basic(rec2)


def test_milli_g_labelled_g_is_warned():
    rows = [(f"{a:.6f}", f"{b * 1000 / 9.80665:.6f}") for a, b in zip(T, ACC)]
    rec = read_recording(_csv(rows, header=["t (s)", "acc_z (g)"]))
    assert any("look like milli-g" in w for w in rec.warnings)


def test_vertical_channel_by_gravity_and_by_hint():
    rows = zip(T, 0.3 * np.sin(T), ACC, 0.1 * np.cos(T))
    data = _csv(rows, header=["t (s)", "ax (m/s^2)", "ay (m/s^2)", "az (m/s^2)"])
    rec = read_recording(data, vertical="axis")
    assert rec.acc_column == "ay (m/s^2)"  # the phone lies on its side: gravity is on y
    assert read_recording(data, column="az (m/s^2)").acc_column == "az (m/s^2)"
    assert read_recording(data, column=3).acc_column == "az (m/s^2)"
    with pytest.raises(RecordingError, match="no acceleration column named 'nope'"):
        read_recording(data, column="nope")


def test_clipped_samples_counted():
    # A ±2 g sensor on a rough road: the vertical (gravity in it) pins at +2 g.
    acc = np.clip(9.81 + 12.0 * np.sin(2 * np.pi * 3.0 * T), None, 2 * 9.80665)
    rec = read_recording(_csv(zip(T, acc), header=["t (s)", "acc_z (m/s^2)"]))
    n = int(np.sum(acc == 2 * 9.80665))
    assert n >= 3
    assert any(w.startswith(f"{n} samples sit at the extreme") for w in rec.warnings)


def test_repeated_readings_far_inside_the_range_are_not_clipping():
    # A phone's sensor quantised to 0.01 g touches its smooth ride's extremes many times;
    # 1.05 g is far inside any accelerometer's full scale (issue 11).
    acc_g = np.round(1.0 + 0.05 * np.sin(2 * np.pi * 3.0 * T), 2)
    assert np.sum(acc_g == acc_g.max()) >= 3
    rec = read_recording(_csv(zip(T, acc_g), header=["t (s)", "acc_z (g)"]))
    assert not any("clipped" in w for w in rec.warnings), rec.warnings


def test_empty_fields_and_a_bad_cell_are_missing_values_named_by_line():
    # A cell that is not a number no longer drops its row (issue 11: one text cell used to
    # reject every row): it is missing, said with its line, and filled like an empty one.
    rows = [(f"{a:.6f}", f"{b:.9f}") for a, b in zip(T, ACC)]
    rows[10] = (rows[10][0], "")
    rows[20] = (rows[20][0], "9.8x1")
    rec = read_recording(_csv(rows, header=["t (s)", "acc_z"]), name="gaps.csv")
    assert rec.t.size == N
    assert any("Column 2: 1 field not a number" in w and "line 22" in w for w in rec.warnings)
    assert any("2 empty or invalid fields were filled" in w for w in rec.warnings)


def test_text_columns_beside_the_numbers_are_skipped():
    # SensorLog-like: a date-time text column first, an activity label, two clocks (GPS at
    # 1 Hz with repeats, the sensor's own at 10 Hz), accelerations in g with gravity on X.
    n = 300
    t = np.arange(n) / 10.0
    lines = ["loggingTime(txt),locationTimestamp_since1970(s),accelerometerTimestamp_"
             "sinceReboot(s),accelerometerAccelerationX(G),accelerometerAccelerationZ(G),"
             "activity(txt)"]
    for k in range(n):
        lines.append(f"2018-04-08 10:31:{k % 60:02d}.097,{1523201497 + k // 10},"
                     f"{5000.0 + t[k]:.3f},{1.0 + 0.1 * np.sin(2 * np.pi * 1.2 * t[k]):.5f},"
                     f"{0.01 * np.cos(t[k]):.5f},automotive")
    rec = read_recording("\n".join(lines).encode(), name="sensorlog.csv", vertical="axis")
    assert rec.metadata["time_column"] == "accelerometerTimestamp_sinceReboot(s)"
    assert rec.fs == pytest.approx(10.0, rel=1e-6)
    assert rec.acc_column == "accelerometerAccelerationX(G)"
    assert np.mean(rec.acc) == pytest.approx(GRAVITY, rel=0.01)     # read in g
    assert any("Column 1 holds dates and times" in w for w in rec.warnings)
    assert any("Column 6 holds text" in w and "skipped" in w for w in rec.warnings)


def test_a_header_block_of_labels_and_numbers_is_not_the_table():
    # LabVIEW-like: a header of "label<TAB>number…" lines, then the table, every row starting
    # with an empty field.
    head = ["LabVIEW Measurement", "Writer_Version\t2", "***End_of_Header***",
            "Channels\t2\t2", "Samples\t400\t400", "Delta_X\t0.001\t0.001",
            "***End_of_Header***", "X_Value\tUntitled\tUntitled 1\tComment"]
    body = [f"\t{k / 1000:.3f}\t{np.sin(k / 20):.5f}\t{np.cos(k / 20):.5f}"
            for k in range(400)]
    rec = read_recording("\n".join(head + body).encode(), name="shaker.lvm", unit="V",
                         sensitivity=1000.0)
    assert rec.t.size == 400 and rec.fs == pytest.approx(1000.0, rel=1e-6)
    assert rec.t[0] == pytest.approx(0.0)


def test_an_lvm_files_channels_keep_their_own_delta_x():
    # Like the real shaker file: a 'time' channel written by the user (Delta_X 1), an
    # excitation at 2 kHz (600 samples) and two accelerometers at 1.6 kHz (400 samples,
    # empty tail fields), the header ending with Comment.
    head = ["LabVIEW Measurement,", "Separator,Comma", "***End_of_Header***,", ",",
            "Channels,4,,,,", "Samples,600,600,400,400,", "Delta_X,1.000000,0.000500,"
            "0.000625,0.000625,", "***End_of_Header***,,,,,",
            "X_Value,time,excitation,accelerometer_a,accelerometer_b,Comment"]
    body = []
    for k in range(600):
        acc = (f"{np.sin(2 * np.pi * 50 * k * 0.000625):.6f},{0.5:.6f}" if k < 400 else ",")
        body.append(f",{k * 0.0005:.6f},{np.cos(k / 9):.6f},{acc}")
    rec = read_recording("\n".join(head + body).encode(), name="mixed.lvm", unit="V")
    assert rec.fs == pytest.approx(1600.0) and rec.t.size == 400
    assert rec.acc_column == "accelerometer_a" and set(rec.channels) == {"accelerometer_a",
                                                                          "accelerometer_b"}
    k = np.arange(400)
    np.testing.assert_allclose(rec.acc, np.round(np.sin(2 * np.pi * 50 * k * 0.000625), 6)
                               * 1000 / 4.986, rtol=1e-9)
    assert any("'time', 'excitation' at other intervals left out" in w for w in rec.warnings)
    # With the file's own time column asked for, it sets the time.
    by_column = read_recording("\n".join(head + body).encode(), name="mixed.lvm", unit="V",
                               time_column="time", column="excitation")
    assert by_column.fs == pytest.approx(2000.0)


def test_file_object_and_text_object_and_path(tmp_path):
    data = _csv(zip(T, ACC), header=["t (s)", "acc_z"])
    _check_basic(read_recording(io.BytesIO(data)))
    _check_basic(read_recording(io.StringIO(data.decode())))
    p = tmp_path / "drive one.csv"
    p.write_bytes(data)
    rec = read_recording(p)
    assert rec.name == "drive one.csv"
    _check_basic(rec)


def test_dynamic_acceleration_removes_gravity():
    t = np.arange(0, 20, 1 / FS)
    ride = 0.8 * np.sin(2 * np.pi * 3.0 * t)
    rec = read_recording(_csv(zip(t, 9.81 + ride), header=["t (s)", "acc_z"]))
    middle = slice(400, -400)  # away from the filter's edges
    assert np.abs(rec.acc_dynamic()[middle] - ride[middle]).max() < 0.02


@pytest.mark.parametrize("data, words", [
    (b"", "empty"),
    (b"\x00\x01\x02binary\x00", "not a text file"),
    (b"hello\nworld\n", "no table of numbers"),
    (b"t,acc\n0.0,1.0\n", "only 1 row"),
    (b"a,b\nx,y\nz,w\n", "no table of numbers"),
])
def test_unreadable_inputs_name_the_file(data, words):
    with pytest.raises(RecordingError, match=words) as info:
        read_recording(data, name="bad.csv")
    assert str(info.value).startswith("bad.csv")


def test_size_limit():
    with pytest.raises(RecordingError, match="limit"):
        read_recording(b"0,1\n" * 100, max_bytes=50, name="big.csv")


def test_recording_error_is_value_error():
    assert issubclass(RecordingError, ValueError)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.binary(max_size=600))
def test_any_bytes_give_a_recording_or_a_recording_error(data):
    # Only RecordingError is documented: any other exception is an importer bug, which
    # read_recording lets through with its type (it is not dressed up as the file's fault),
    # and which fails this test.
    try:
        rec = read_recording(data, name="fuzz.csv")
    except RecordingError as exc:
        assert str(exc).startswith("fuzz.csv")
    else:
        assert rec.t.size == rec.acc.size and rec.fs > 0
        assert np.all(np.isfinite(rec.t))


_CELLS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=32).map(repr),
    st.integers(-10**12, 10**12).map(str),
    st.sampled_from(["", "null", "NaN", "-9999", "t (s)", "acc_z (m/s^2)", "time", "g", "mV",
                     "19:00:25:0160", "2023-03-16T13:54:33+01:00", "1,5", "x", '"a"',
                     "acc (mg)", "Time (ms)"]))
TABLE_FUZZ = {"read": 0, "refused": 0}


@settings(max_examples=200, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.lists(st.lists(_CELLS, min_size=1, max_size=6), min_size=1, max_size=60),
       st.sampled_from([",", ";", "\t", " "]), st.sampled_from(["\n", "\r\n"]))
def test_tables_of_real_looking_cells_read_or_are_refused(rows, sep, newline):
    # Headers, units, sentinels, clock times and numbers mixed as real exports mix them.
    data = newline.join(sep.join(r) for r in rows).encode()
    try:
        rec = read_recording(data, name="cells.csv")
    except RecordingError as exc:
        assert str(exc).startswith("cells.csv")
        TABLE_FUZZ["refused"] += 1
    else:
        assert rec.t.size == rec.acc.size and np.all(np.isfinite(rec.t))
        TABLE_FUZZ["read"] += 1


def test_the_table_fuzz_reads_some_tables():
    # Runs after the fuzz (file order): it must not only exercise refusals.
    print("table fuzz:", TABLE_FUZZ)
    assert TABLE_FUZZ["read"] >= 5, TABLE_FUZZ


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.floats(allow_nan=True, allow_infinity=True, width=32),
                          st.floats(allow_nan=True, allow_infinity=True, width=32)),
                max_size=40),
       st.sampled_from([",", ";", "\t", " "]))
def test_numeric_tables_with_odd_values(rows, sep):
    data = _csv(rows, sep=sep, header=["t (s)", "acc_z"])
    try:
        rec = read_recording(data, name="odd.csv")
    except RecordingError:
        return
    assert rec.acc.size == rec.t.size


def test_a_time_jump_is_a_gap_not_a_grid_to_fill():
    # 34 bytes whose time column jumps once (issue: 100 M samples and 2.5 GB before).
    import time
    import tracemalloc
    data = b"t,a\n0,1\n0.001,2\n0.002,3\n100000,4\n"
    read_recording(b"t,a\n0,1\n0.001,2\n0.002,3\n0.003,4\n", name="warm.csv")  # imports
    tracemalloc.start()
    t0 = time.perf_counter()
    with pytest.raises(RecordingError,
                       match=r"jump.csv: the time column jumps from 0.002 s to 100000 s after "
                             r"data row 3 .* not interpolated across"):
        read_recording(data, name="jump.csv")
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 1_000_000 and time.perf_counter() - t0 < 5.0   # measured: 38 kB
    # A pause of 2 s inside a 100 Hz drive is a gap too; 0.3 s of jitter is not.
    t = [i / 100 for i in range(500)] + [7.0 + i / 100 for i in range(500)]
    rows = "".join(f"{x:.2f},{9.81 + (i % 5) / 10:.2f}\n" for i, x in enumerate(t))
    with pytest.raises(RecordingError, match=r"gap of 2\.01 s"):
        read_recording(("time,acc\n" + rows).encode(), name="pause.csv")
    t = [i / 100 for i in range(500)] + [5.3 + i / 100 for i in range(500)]
    rows = "".join(f"{x:.2f},{9.81 + (i % 5) / 10:.2f}\n" for i, x in enumerate(t))
    rec = read_recording(("time,acc\n" + rows).encode(), name="short.csv")
    assert rec.fs == pytest.approx(100.0)


def _android_headerless(gravity: bool) -> bytes:
    """An Android sensor export as real ones come (issue 11): no header; sensor id, epoch
    time in ms (jittery, ~200 Hz), a constant, x, y, z; tab separated, a trailing tab."""
    rng = np.random.default_rng(7)
    n = 3000
    t_ms = 1_600_000_000_000 + np.cumsum(rng.normal(5.0, 0.3, n)).round().astype(np.int64)
    x, y = rng.normal(0, 0.3, n), rng.normal(0, 0.3, n)
    z = (GRAVITY if gravity else 0.0) + np.sin(2 * np.pi * 1.5 * (t_ms - t_ms[0]) / 1000)
    return "".join(f"4\t{t}\t3\t{a:.4f}\t{b:.4f}\t{c:.4f}\t\n"
                   for t, a, b, c in zip(t_ms, x, y, z)).encode()


def test_a_headerless_android_export_finds_its_clock_and_its_vertical_axis():
    rec = read_recording(_android_headerless(gravity=True), name="android.tsv",
                         vertical="axis")
    assert rec.metadata["time_column"] == "column 2"           # not the sensor id before it
    assert rec.fs == pytest.approx(200.0, rel=0.01)             # was an assumed 100 Hz
    assert rec.acc_column == "column 6"                         # the axis carrying gravity
    assert np.mean(rec.acc) == pytest.approx(GRAVITY, abs=0.05)


def test_a_column_that_never_changes_is_never_the_signal():
    rec = read_recording(_android_headerless(gravity=False), name="linear.tsv")
    assert rec.acc_column != "column 3"                          # the constant 3
    assert np.ptp(rec.acc) > 0


@pytest.mark.parametrize("stamp", [
    lambda k: f"{19 + k // 360000:02d}:{(k // 6000) % 60:02d}:{(k // 100) % 60:02d}:"
              f"{(k % 100) * 100:04d}",                                  # Physics Toolbox
    lambda k: f"16-Mar-2023 13:{54 + k // 6000:02d}:{(k // 100) % 60:02d}."
              f"{(k % 100) * 10:03d}",                                   # MATLAB Mobile
    lambda k: f"2023-03-16T13:{54 + k // 6000:02d}:{(k // 100) % 60:02d}."
              f"{(k % 100) * 10:03d}+01:00",                             # ISO 8601 with a zone
])
def test_time_written_as_text_is_the_time_base(stamp):
    n = 1000   # 10 s at 100 Hz
    rows = [f"{stamp(k)};{0.1 * np.sin(k / 10):.5f};{9.81 + 0.2 * np.cos(k / 7):.5f}"
            for k in range(n)]
    data = ("time;accX (m/s^2);accZ (m/s^2)\n" + "\n".join(rows)).encode()
    rec = read_recording(data, name="stamped.csv", vertical="axis")
    assert rec.metadata["time_column"] == "time"
    assert rec.fs == pytest.approx(100.0, rel=1e-6)
    assert rec.duration == pytest.approx((n - 1) / 100, rel=1e-6)
    assert rec.acc_column == "accZ (m/s^2)"


def _tilted_three_axes(tilt_deg: float, n: int = 6000, fs: float = 100.0) -> tuple[bytes,
                                                                                   np.ndarray]:
    """x, y, z of a sensor tilted by ``tilt_deg`` about its y axis, in a car moving
    vertically (1.5 Hz) and fore–aft (0.9 Hz); returns the CSV and the true vertical."""
    t = np.arange(n) / fs
    up = GRAVITY + np.sin(2 * np.pi * 1.5 * t)
    fore = 0.5 * np.sin(2 * np.pi * 0.9 * t + 1.0)
    th = np.radians(tilt_deg)
    z = np.cos(th) * up + np.sin(th) * fore
    x = np.cos(th) * fore - np.sin(th) * up
    y = 0.05 * np.sin(2 * np.pi * 3.0 * t)
    rows = "".join(f"{t[k]:.3f},{x[k]:.6f},{y[k]:.6f},{z[k]:.6f}\n" for k in range(n))
    return ("t (s),ax (m/s^2),ay (m/s^2),az (m/s^2)\n" + rows).encode(), up


def test_the_vertical_of_a_tilted_mount_is_its_projection_on_gravity():
    # Issue 11: 25° of tilt cost one axis about 9 % of the vertical signal.
    data, up = _tilted_three_axes(25.0)
    one_axis = read_recording(data, name="tilted.csv", vertical="axis")
    proj = read_recording(data, name="tilted.csv", vertical="gravity")
    auto = read_recording(data, name="tilted.csv")              # the default projects
    np.testing.assert_array_equal(auto.acc, proj.acc)
    mid = slice(1000, -1000)   # away from the low-pass's ends
    amp = np.std(up[mid])
    assert np.std(one_axis.acc[mid]) / amp == pytest.approx(0.93, abs=0.02)   # cos 25° + mix
    assert np.std(proj.acc[mid]) / amp == pytest.approx(1.0, abs=0.005)
    assert np.max(np.abs(proj.acc[mid] - up[mid])) < 0.01 * GRAVITY
    assert any("tilted 25.0° from 'az (m/s^2)'" in w for w in proj.warnings)


@pytest.mark.parametrize("tilt_deg", [10.0, 30.0, 45.0])
def test_tilts_up_to_45_degrees_are_recovered_within_3_percent(tilt_deg):
    data, up = _tilted_three_axes(tilt_deg, n=3000)
    rec = read_recording(data, name="tilted.csv")                  # the default: projected
    mid = slice(500, -500)
    dyn_true, dyn = up[mid] - up[mid].mean(), rec.acc[mid] - rec.acc[mid].mean()
    assert np.std(dyn) / np.std(dyn_true) == pytest.approx(1.0, abs=0.03)
    said = [float(m.group(1)) for w in rec.warnings
            for m in [re.search(r"the mount is tilted (\d+\.\d)°", w)] if m]
    assert said and said[0] == pytest.approx(tilt_deg, abs=1.0)


def test_projection_needs_gravity_and_excludes_a_chosen_column():
    data, _ = _tilted_three_axes(10.0, n=500)
    with pytest.raises(RecordingError, match="give one of them"):
        read_recording(data, name="t.csv", vertical="gravity", column="az (m/s^2)")
    linear = _csv([(k / 100, 0.1 * np.sin(k / 5), 0.1 * np.cos(k / 7)) for k in range(500)],
                  header=["t (s)", "ax (m/s^2)", "az (m/s^2)"])
    with pytest.raises(RecordingError, match="no steady gravity"):
        read_recording(linear, name="linear.csv", vertical="gravity")


def test_a_sentinel_is_a_missing_value_not_a_reading():
    rows = [(f"{a:.6f}", f"{b:.9f}") for a, b in zip(T, ACC)]
    rows[50] = (rows[50][0], "-9999")
    rec = read_recording(_csv(rows, header=["t (s)", "acc_z (m/s^2)"]), name="sentinel.csv")
    assert np.min(rec.acc) > -100                       # no −9999 m/s² spike
    assert any("1 values -9999 taken as missing" in w for w in rec.warnings)
    # A column that really reaches such values keeps them.
    big = [(f"{a:.6f}", f"{-12000 + 100 * k:.1f}") for k, a in enumerate(T)]
    big[5] = (big[5][0], "-9999")
    rec = read_recording(_csv(big, header=["t (s)", "acc_z (mg)"]), name="big.csv")
    assert not any("sentinel" in w for w in rec.warnings)
