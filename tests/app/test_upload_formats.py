"""The drop zone takes what phone apps export: Excel workbooks and zip archives of CSVs,
read through the session's uploads as a dropped CSV is (the importer tells them apart)."""

import io
import zipfile

from app.views.uploads import ACCEPTED_FILETYPES, Uploads
from tests.recordings.test_exports import _PHYPHOX_HEADER, _phyphox_rows, _sensor_logger_csv, _xlsx


def test_the_drop_zone_accepts_xlsx_and_zip():
    for kind in (".csv", ".xlsx", ".zip", "application/zip"):
        assert kind in ACCEPTED_FILETYPES
    assert "XLSX" in Uploads().dropper.label and "ZIP" in Uploads().dropper.label


def test_a_sensor_logger_zip_and_a_phyphox_workbook_become_recordings():
    uploads = Uploads()
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("Accelerometer.csv", _sensor_logger_csv(gravity=False))
        zf.writestr("TotalAcceleration.csv", _sensor_logger_csv(gravity=True))
    rec = uploads.add("drive.zip", buf.getvalue())
    assert rec is not None and rec.name == "drive.zip/TotalAcceleration.csv"
    assert uploads.recording is rec and "danger" not in uploads.message_kind
    book = _xlsx({"Raw Data": [_PHYPHOX_HEADER, *_phyphox_rows()]})
    rec = uploads.add("Acceleration with g.xlsx", book)
    assert rec is not None and rec.fs > 50
