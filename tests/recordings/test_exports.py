"""Issue 28: exports as real apps and loggers write them, generated with their header shapes
and quirks (looked up in public files and the apps' documentation), each read right or
refused for the real reason — never a wrong channel or a wrong clock in silence."""

import io
import zipfile

import numpy as np
import pytest

from fullcar import GRAVITY, RecordingError, read_recording

RNG = np.random.default_rng(28)


def _ride(t, level=GRAVITY):
    """Gravity (or 0) plus a 1.4 Hz body motion and a little sensor noise (m/s²)."""
    return level + 0.6 * np.sin(2 * np.pi * 1.4 * t) + RNG.normal(0, 0.05, t.size)


# -- Sensor Logger (iOS/Android): nanosecond epoch `time` beside `seconds_elapsed`, a zip --------

def _sensor_logger_csv(gravity: bool, n=1500, fs=100.0) -> bytes:
    # Accelerometer.csv / TotalAcceleration.csv: "time,seconds_elapsed,z,y,x", time in ns since
    # 1970 (awesome-sensor-logger UNITS.md), jittery; m/s² with no unit in the header.
    el = np.arange(n) / fs + RNG.normal(0, 2e-4, n)
    t_ns = (1_698_765_432_000_000_000 + np.round(el * 1e9)).astype(np.int64)
    z = _ride(el, GRAVITY if gravity else 0.0)
    rows = "".join(f"{a},{b:.6f},{c:.6f},{0.05 * np.sin(b):.6f},{0.1 + 0.02 * np.cos(b):.6f}\n"
                   for a, b, c in zip(t_ns, el - el[0], z))
    return ("time,seconds_elapsed,z,y,x\n" + rows).encode()


def test_sensor_logger_nanosecond_epoch_beside_seconds_elapsed():
    rec = read_recording(_sensor_logger_csv(gravity=False), name="Accelerometer.csv")
    assert rec.metadata["time_column"] == "seconds_elapsed"       # preferred to `time`
    assert rec.fs == pytest.approx(100.0, rel=1e-3)
    # `time` alone: nanoseconds by magnitude (not ms: a rate 10⁶× too low).
    only_time = b"\n".join(line.split(b",", 2)[0] + b"," + line.split(b",", 2)[2]
                           for line in _sensor_logger_csv(True).splitlines())
    rec = read_recording(only_time, name="only_time.csv")
    assert rec.metadata["time_unit"] == "ns (epoch)" and rec.fs == pytest.approx(100.0, rel=1e-3)


def test_sensor_logger_zip_reads_the_accelerometer_with_gravity_and_says_so():
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("Metadata.csv", "version,device name,recording epoch time\n1.30,iPhone,1\n")
        zf.writestr("Gyroscope.csv", "time,seconds_elapsed,z,y,x\n1,0.0,0.1,0.2,0.3\n")
        zf.writestr("Location.csv", "time,seconds_elapsed,altitude,speed,latitude\n1,0,3,4,5\n")
        zf.writestr("Accelerometer.csv", _sensor_logger_csv(gravity=False))
        zf.writestr("TotalAcceleration.csv", _sensor_logger_csv(gravity=True))
    rec = read_recording(buf.getvalue(), name="2023-10-31_14-17-12.zip")
    assert rec.name == "2023-10-31_14-17-12.zip/TotalAcceleration.csv"
    assert any(w.startswith("Zip archive: read 'TotalAcceleration.csv' (the accelerometer, "
                            "gravity included)") for w in rec.warnings), rec.warnings
    assert np.mean(rec.acc) == pytest.approx(GRAVITY, rel=0.02)
    assert rec.fs == pytest.approx(100.0, rel=1e-3)


def test_a_zip_without_an_accelerometer_is_refused_naming_its_files():
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("Gyroscope.csv", "time,seconds_elapsed,z,y,x\n1,0.0,0.1,0.2,0.3\n")
        zf.writestr("Location.csv", "time,seconds_elapsed,altitude\n1,0,3\n")
    with pytest.raises(RecordingError, match=r"^rec.zip: no accelerometer's file in this zip "
                                             r"archive; it holds 'Gyroscope', 'Location'"):
        read_recording(buf.getvalue(), name="rec.zip")


# -- phyphox: the .xlsx default export and its zip of CSVs -------------------------------------

_PHYPHOX_HEADER = ["Time (s)", "Acceleration x (m/s^2)", "Acceleration y (m/s^2)",
                   "Acceleration z (m/s^2)", "Absolute acceleration (m/s^2)"]


def _phyphox_rows(n=1000, fs=100.0):
    t = np.arange(n) / fs + 0.0123
    z = _ride(t)
    x, y = 0.2 + RNG.normal(0, 0.05, n), -0.4 + RNG.normal(0, 0.05, n)
    return [[a, b, c, d, float(np.sqrt(b * b + c * c + d * d))]
            for a, b, c, d in zip(t, x, y, z)]


def _xlsx(sheets: dict[str, list[list]]) -> bytes:
    """A workbook as Excel and phyphox write one: shared strings for the text cells, cell
    references on every cell, one sheet per entry (phyphox: 'Raw Data', 'Metadata Device',
    'Metadata Time')."""
    ns = 'xmlns="http://schemas.openxmlformats.org/spreadsheetml/2006/main"'
    rns = 'xmlns:r="http://schemas.openxmlformats.org/officeDocument/2006/relationships"'
    strings: list[str] = []
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        book, rels = [], []
        for k, (name, rows) in enumerate(sheets.items(), start=1):
            xml_rows = []
            for r, row in enumerate(rows, start=1):
                cells = []
                for c, v in enumerate(row):
                    ref = f"{chr(65 + c)}{r}"
                    if isinstance(v, str):
                        strings.append(v)
                        cells.append(f'<c r="{ref}" t="s"><v>{len(strings) - 1}</v></c>')
                    else:
                        cells.append(f'<c r="{ref}"><v>{float(v)!r}</v></c>')
                xml_rows.append(f'<row r="{r}">{"".join(cells)}</row>')
            zf.writestr(f"xl/worksheets/sheet{k}.xml",
                        f'<?xml version="1.0"?><worksheet {ns}><sheetData>'
                        f'{"".join(xml_rows)}</sheetData></worksheet>')
            book.append(f'<sheet name="{name}" sheetId="{k}" r:id="rId{k}"/>')
            rels.append(f'<Relationship Id="rId{k}" Target="worksheets/sheet{k}.xml" Type="x"/>')
        zf.writestr("xl/workbook.xml", f'<?xml version="1.0"?><workbook {ns} {rns}><sheets>'
                                       f'{"".join(book)}</sheets></workbook>')
        zf.writestr("xl/_rels/workbook.xml.rels",
                    '<?xml version="1.0"?><Relationships xmlns="http://schemas.openxmlformats'
                    f'.org/package/2006/relationships">{"".join(rels)}</Relationships>')
        sst = "".join(f"<si><t>{s}</t></si>" for s in strings)
        zf.writestr("xl/sharedStrings.xml", f'<?xml version="1.0"?><sst {ns}>{sst}</sst>')
        zf.writestr("[Content_Types].xml", '<?xml version="1.0"?><Types/>')
    return buf.getvalue()


def test_phyphox_xlsx_export_reads_its_raw_data_sheet():
    rows = _phyphox_rows()
    data = _xlsx({"Raw Data": [_PHYPHOX_HEADER, *rows],
                  "Metadata Device": [["property", "value"], ["model", "iPhone12,1"]],
                  "Metadata Time": [["event", "experiment time"], ["START", 0.0]]})
    rec = read_recording(data, name="Acceleration with g 2023-05-02 10-12-31.xlsx")
    assert any(w.startswith("Excel workbook: read sheet 'Raw Data' (phyphox's raw data)")
               for w in rec.warnings), rec.warnings
    assert rec.metadata["time_column"] == "Time (s)" and rec.fs == pytest.approx(100.0)
    assert rec.acc_column.startswith("vertical (projection of Acceleration x (m/s^2)")
    assert np.mean(rec.acc) == pytest.approx(np.mean([np.linalg.norm(r[1:4]) for r in rows]),
                                             rel=1e-3)


def test_phyphox_zip_of_csvs_reads_raw_data():
    rows = _phyphox_rows()
    text = ",".join(f'"{h}"' for h in _PHYPHOX_HEADER) + "\n" + "".join(
        ",".join(f"{v:.9E}" for v in r) + "\n" for r in rows)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("meta/device.csv", '"property","value"\n"model","Pixel 6"\n')
        zf.writestr("meta/time.csv", '"event","experiment time"\n"START",0\n')
        zf.writestr("Raw Data.csv", text)
    rec = read_recording(buf.getvalue(), name="phyphox.zip")
    assert rec.name == "phyphox.zip/Raw Data.csv" and rec.fs == pytest.approx(100.0)


def test_an_archive_member_larger_than_the_limit_is_refused_before_unpacking():
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("Accelerometer.csv", b"0" * 5_000_000)      # a 5 kB zip of 5 MB
    with pytest.raises(RecordingError, match=r"unpacks to 5\.0 MB, larger than the limit"):
        read_recording(buf.getvalue(), name="bomb.zip", max_bytes=1_000_000)


# -- Physics Toolbox: unpadded clock fields, milliseconds after a colon ------------------------

def test_physics_toolbox_unpadded_clock_with_milliseconds_after_a_colon():
    # "13:28:0:169": hh:m:s:ms, no field padded. Read as a fraction (0:5 → 0.5 s) it steps
    # backward at every carry: 45 % of the rows were dropped.
    n = 3000
    t = 13 * 3600 + 28 * 60 + np.cumsum(RNG.choice([0.004, 0.005, 0.006], n))
    ms = np.round(t * 1000).astype(int)
    stamps = [f"{m // 3600000}:{m // 60000 % 60}:{m // 1000 % 60}:{m % 1000}" for m in ms]
    z = _ride(t) / GRAVITY
    rows = "".join(f"{s};{0.01:.4f};{-0.02:.4f};{v:.4f};{abs(v):.4f}\n".replace(".", ",")
                   for s, v in zip(stamps, z))
    rec = read_recording(("time;gFx;gFy;gFz;TgF\n" + rows).encode(), name="ptss.csv")
    assert not any("backward" in w for w in rec.warnings), rec.warnings
    assert rec.fs == pytest.approx(200.0, rel=0.01)
    assert rec.duration == pytest.approx(ms[-1] / 1000 - ms[0] / 1000, abs=0.01)


# -- Torque (OBD): "-" for no value, two text clocks, G(x) G(y) G(z) in g ----------------------

_TORQUE_HEADER = ("GPS Time, Device Time, Longitude, Latitude,GPS Speed (Meters/second), "
                  "Horizontal Dilution of Precision, Altitude, Bearing, G(x), G(y), G(z), "
                  "G(calibrated),Engine RPM(rpm),Speed (OBD)(km/h)")


def test_torque_track_log_with_dashes_and_java_dates():
    # Torque's trackLog.csv: GPS Time as Java's Date.toString (1 s), Device Time with ms,
    # '-' where a PID had no reading; 2,662 rows at 10 Hz ("found no table of numbers").
    import datetime as dt
    n, lines = 2662, [_TORQUE_HEADER]
    t0 = dt.datetime(2022, 2, 23, 6, 34, 27, 403000)
    for k in range(n):
        d = t0 + dt.timedelta(milliseconds=100 * k + int(RNG.integers(-3, 4)))
        gps = (d + dt.timedelta(hours=8)).strftime("%a %b %d %H:%M:%S GMT+08:00 %Y")
        dev = d.strftime("%d-%b-%Y %H:%M:%S.") + f"{d.microsecond // 1000:03d}"
        gz = 1.0 + 0.06 * np.sin(2 * np.pi * 1.4 * k / 10) + RNG.normal(0, 0.01)
        rpm = "-" if k % 7 else f"{800 + k % 50}"
        alt = "-" if k < 30 else f"{35 + 0.01 * k:.1f}"
        lines.append(f"{gps},{dev},113.9{k % 10},22.3{k % 10},{8 + k % 3},0.8,{alt},181.0,"
                     f"{0.02:.3f},{-0.05:.3f},{gz:.3f},{gz - 1:.3f},{rpm},{30 + k % 4}")
    rec = read_recording(("\n".join(lines) + "\n").encode(), name="trackLog.csv")
    assert rec.metadata["time_column"] == "Device Time" and rec.fs == pytest.approx(10, rel=0.01)
    assert rec.acc_column.startswith("vertical (projection of G(x), G(y), G(z)")
    assert np.mean(rec.acc) == pytest.approx(GRAVITY, rel=0.01)      # read in g
    assert "Altitude" in rec.channels                                 # read, never the vertical
    assert any("wheel hop (7–10 Hz)" in w for w in rec.warnings)      # 10 Hz: said


# -- a GPS time of day hhmmss.ss, 1 s resolution, 7–8 rows per value ----------------------------

def test_a_gps_time_of_day_with_rows_per_second_gives_the_rate_from_the_rows():
    rows, second, k = [], 13 * 3600 + 45 * 60 + 50, 0
    while len(rows) < 730:
        for _ in range(7 if second % 10 in (1, 4, 8) else 8 if second % 10 else 7):
            hh, mm, ss = second // 3600, second // 60 % 60, second % 60
            z = 9.81 + 0.5 * np.sin(2 * np.pi * 1.2 * len(rows) / 7.3) + RNG.normal(0, 0.05)
            rows.append(f"{hh:02d}{mm:02d}{ss:02d}.00,4729.1234,01903.5678,{z:.3f},0.12,0.30")
            k += 1
        second += 1
    data = ("UTC,Lat,Lon,AccZ,AccX,AccY\n" + "\n".join(rows) + "\n").encode()
    rec = read_recording(data, name="gps_imu.csv")
    assert rec.metadata["time_unit"] == "hhmmss time of day"
    inner = 730 / (second - (13 * 3600 + 45 * 60 + 50))
    assert rec.fs == pytest.approx(inner, rel=0.03) and 7.0 < rec.fs < 7.7   # not 100 Hz
    assert any("rows per tick" in w and "spread evenly" in w for w in rec.warnings)


# -- a sample counter and a preamble's (misspelt) rate ------------------------------------------

def _counter_file(preamble: str) -> bytes:
    n = 2000
    k = np.arange(1, n + 1)
    z = _ride(k / 500.0) / GRAVITY
    rows = "".join(f"{i},{0.01:.4f},{0.02:.4f},{v:.5f}\n" for i, v in zip(k, z))
    return (preamble + "Sample,AccX (g),AccY (g),AccZ (g)\n" + rows).encode()


def test_a_sample_counter_takes_the_rate_of_the_preamble():
    rec = read_recording(_counter_file("Logger: DL-3\nSampling freqeuncy: 500 Hz\nRange: 4 g\n"),
                         name="dl3.csv")
    assert rec.fs == pytest.approx(500.0) and rec.duration == pytest.approx(1999 / 500)
    assert rec.metadata["time_column"] == "Sample"
    assert any("counts the samples" in w and "stated in the file" in w for w in rec.warnings)


def test_a_time_column_that_disagrees_with_the_stated_rate_is_said():
    t = np.arange(1000) / 400.0
    rows = "".join(f"{a:.5f},{b:.4f}\n" for a, b in zip(t, _ride(t)))
    rec = read_recording(("# Sample rate: 500 Hz\nt (s),az (m/s^2)\n" + rows).encode(),
                         name="conflict.csv")
    assert rec.fs == pytest.approx(400.0)
    assert any("states a rate of 500 Hz" in w and "400 Hz" in w for w in rec.warnings)


# -- channels that are not accelerations -------------------------------------------------------

def test_a_suspension_travel_in_mm_is_never_the_vertical():
    # A data logger's export (MoTeC-like): header, then a units row; the travels first.
    t = np.arange(2000) / 200.0
    travel = 45 + 8 * np.sin(2 * np.pi * 1.4 * t) + RNG.normal(0, 0.3, t.size)
    rows = "".join(f"{a:.3f},{b:.2f},{b + 1:.2f},{c / GRAVITY:.4f}\n"
                   for a, b, c in zip(t, travel, _ride(t)))
    head = '"Time","Susp Pos FL","Susp Pos FR","G Force Vert"\n"s","mm","mm","G"\n'
    rec = read_recording((head + rows).encode(), name="motec.csv")
    assert rec.acc_column == "G Force Vert (G)" and rec.metadata["acc_unit"] == "g"
    # The same file without its units row and without the acceleration: refused, the
    # columns named with what they are.
    bare = "Time,SuspTravelFL,SuspTravelFR\n" + "".join(
        f"{a:.3f},{b:.2f},{b + 1:.2f}\n" for a, b in zip(t, travel))
    with pytest.raises(RecordingError, match=r"^travel.csv: no vertical acceleration in this "
                                             r"file; its columns are the time 'Time' and "
                                             r"'SuspTravelFL' \(a suspension travel, by "
                                             r"its name\)"):
        read_recording(bare.encode(), name="travel.csv")


def test_an_altitude_is_never_the_vertical_and_a_gps_log_is_refused():
    # GPSLogger for Android's CSV: ISO times at 1 Hz, elevation in m, no acceleration at all.
    rows = "".join(f"2023-06-01T10:{k // 60:02d}:{k % 60:02d}.000Z,47.{k:04d},19.{k:04d},"
                   f"{120 + 3 * np.sin(k / 20):.1f},4.0,181.0,{12 + k % 3},9,gps\n"
                   for k in range(600))
    data = "time,lat,lon,elevation,accuracy,bearing,speed,satellites,provider\n" + rows
    with pytest.raises(RecordingError, match=r"no vertical acceleration in this file; .*"
                                             r"'elevation' \(an altitude, by its name\)"):
        read_recording(data.encode(), name="gpslogger.csv")


def test_a_headerless_projection_uses_only_the_acceleration_triplet():
    # No header: epoch ms, latitude, longitude, altitude, then x, y, z of a tilted phone.
    n = 3000
    t = 1_650_000_000_000 + np.arange(n) * 10
    up = _ride(np.arange(n) / 100.0)
    rows = "".join(f"{a},{47.5 + 1e-6 * k:.7f},{19.05 + 1e-6 * k:.7f},{130 + 0.001 * k:.3f},"
                   f"{0.5 * u:.4f},{0.1:.4f},{0.866 * u:.4f}\n"
                   for k, (a, u) in enumerate(zip(t, up)))
    rec = read_recording(rows.encode(), name="headerless.csv")
    assert rec.acc_column == "vertical (projection of column 5, column 6, column 7 on gravity)"
    assert np.mean(rec.acc) == pytest.approx(np.mean(np.hypot(0.5 * up, 0.866 * up)), rel=0.01)


# -- tables as loggers write them: a units row and a source row (RaceChrono) ---------------------

def test_racechrono_csv_v3_units_and_source_rows_and_repeated_names():
    pre = ["This file is created using RaceChrono v8.0.6 ( http://racechrono.com/ ).",
           "Format,3", 'Session title,"Hungaroring 2023-06-01"', "Session type,Lap timing",
           'Track name,"Hungaroring"', "Driver name,", "Created,01/06/2023,10:12", "Note,", ""]
    names = ("timestamp,fragment_id,lap_number,elapsed_time,distance_traveled,accuracy,"
             "altitude,bearing,device_update_rate,speed,device_update_rate,x_acc,y_acc,z_acc,"
             "speed")
    units = "unix time,,,s,m,m,m,deg,Hz,m/s,Hz,G,G,G,m/s"
    source = ",,,,,100: gps,100: gps,100: gps,100: gps,100: gps,101: acc,101: acc,101: acc," \
             "101: acc,200: calc"
    rows = []
    for k in range(2500):
        el = k / 50.0
        z = 1.0 + 0.05 * np.sin(2 * np.pi * 1.4 * el) + RNG.normal(0, 0.005)
        gps = (f"1.2,{140 + 0.01 * k:.2f},90.0,25,{30 + k % 2}" if k % 2 == 0 else ",,,,")
        rows.append(f"{1685613120 + el:.3f},0,1,{el:.3f},{k * 0.6:.1f},{gps},50,0.01,-0.02,"
                    f"{z:.4f},{30 + k % 2}")
    text = "\n".join([*pre, names, units, source, *rows]) + "\n"
    rec = read_recording(text.encode(), name="session_20230601_101200.csv")
    assert rec.metadata["time_column"] == "elapsed_time (s)"
    assert rec.fs == pytest.approx(50.0)
    assert rec.acc_column.startswith("vertical (projection of x_acc (G), y_acc (G), z_acc (G)")
    assert np.mean(rec.acc) == pytest.approx(GRAVITY, rel=0.01)
    assert "speed #2 (m/s)" in rec.channels and "altitude (m)" in rec.channels
    assert any("Line 11, under the header, holds the columns' units" in w for w in rec.warnings)
    assert any(w.startswith("Line 12, under the header, is not data") for w in rec.warnings)


def test_a_hundred_columns_mostly_text_and_missing_markers():
    # A wide export: 120 columns, 100 of them text (labels, ids), 'NaN'/'N/A'/'-' in the rest.
    n = 600
    t = np.arange(n) / 100.0
    z = _ride(t)
    head = ["t (s)"] + [f"label{j}" for j in range(100)] + ["az (m/s^2)"] + \
        [f"v{j}" for j in range(18)]
    lines = [",".join(head)]
    for k in range(n):
        marks = ["NaN", "N/A", "-", ""][k % 4]
        az = marks if k % 50 == 7 else f"{z[k]:.4f}"
        lines.append(",".join([f"{t[k]:.2f}"] + [f"text{j}" for j in range(100)] + [az] +
                              [f"{j}" for j in range(18)]))
    rec = read_recording(("\n".join(lines) + "\n").encode(), name="wide.csv")
    assert rec.acc_column == "az (m/s^2)" and rec.t.size == n
    assert any("'az (m/s^2)': 12 empty or invalid fields were filled" in w for w in rec.warnings)


# -- plausibility said in numbers ----------------------------------------------------------------

def test_a_level_of_1_8_g_in_a_file_that_says_g_is_a_scale_error():
    t = np.arange(1000) / 100.0
    rows = "".join(f"{a:.2f},{1.8 * b / GRAVITY:.5f}\n" for a, b in zip(t, _ride(t)))
    rec = read_recording(("t (s),az (g)\n" + rows).encode(), name="scale.csv")
    said = [w for w in rec.warnings if "scale error" in w]
    assert said and "1.80 g" in said[0] and "count_scale=0.55" in said[0] and "unit='g'" in said[0]
    ok = read_recording(("t (s),az (g)\n" + "".join(
        f"{a:.2f},{b / GRAVITY:.5f}\n" for a, b in zip(t, _ride(t)))).encode(), name="ok.csv")
    assert not any("scale error" in w for w in ok.warnings)


def test_a_rate_too_low_for_the_ride_is_read_with_the_bands_it_cannot_show():
    t = np.arange(120.0)                                                  # 1 Hz, 2 minutes
    rows = "".join(f"{a:.0f},{b:.3f}\n" for a, b in zip(t, _ride(t)))
    rec = read_recording(("time (s),acc_z (m/s^2)\n" + rows).encode(), name="slow.csv")
    assert rec.fs == pytest.approx(1.0)
    assert any("up to 0.5 Hz only: it cannot show the body modes (1–2.5 Hz) or wheel hop "
               "(7–10 Hz)" in w for w in rec.warnings), rec.warnings
