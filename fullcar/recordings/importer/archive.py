"""Stage 1b, archives: an Excel workbook (.xlsx, phyphox's default export) or a zip of CSV
files (Sensor Logger, phyphox) turned into the one table the later stages read.

Both are zip files. An .xlsx is a zip of XML (ECMA-376 / ISO/IEC 29500): ``xl/workbook.xml``
lists the sheets, ``xl/_rels/workbook.xml.rels`` where each is, ``xl/sharedStrings.xml`` the
text cells; each sheet's rows are read with :mod:`xml.etree.ElementTree` as they stream (no
whole tree) and written out as tab-separated text. Of a zip of CSVs, the accelerometer's file
is chosen by its name (gravity included first) and said in a warning. Every member's size is
bounded by ``max_bytes`` before and while it is read: a zip bomb is refused, not unpacked.
"""

from __future__ import annotations

import io
import re
import struct
import zipfile
from typing import TypeVar
from xml.etree import ElementTree

from ...errors import RecordingError

ZIP_MAGIC = b"PK\x03\x04"
"""The first bytes of a zip archive (an .xlsx is one)."""
TABLE_SUFFIXES = (".csv", ".txt", ".tsv", ".dat", ".lvm")
_MAIN = "{http://schemas.openxmlformats.org/spreadsheetml/2006/main}"
_REL = "{http://schemas.openxmlformats.org/officeDocument/2006/relationships}id"
_PKG_REL = "{http://schemas.openxmlformats.org/package/2006/relationships}Relationship"
_T = TypeVar("_T")

# (pattern on the file or sheet name without its extension, rank, what it is): the
# accelerometer with gravity first, then the accelerometer as the app names it, then a
# linear (gravity removed) one; gyroscopes, locations, metadata never.
_CHOICES = (
    (re.compile(r"^total ?acc", re.I), 5, "the accelerometer, gravity included"),
    (re.compile(r"^acc(elerometer|eleration)?( with g)?$", re.I), 4, "the accelerometer"),
    (re.compile(r"^raw data$", re.I), 3, "phyphox's raw data"),
    (re.compile(r"^(?!.*(uncalib|linear|user|gyro|magnet)).*acc", re.I), 2,
     "named as an accelerometer"),
    (re.compile(r"linear|user ?acc", re.I), 1, "the linear accelerometer, gravity removed"),
)


def is_archive(data: bytes) -> bool:
    """True when ``data`` is a zip archive (or an .xlsx workbook)."""
    return data[:4] == ZIP_MAGIC


def unpack(data: bytes, label: str, max_bytes: int, warnings: list[str]) -> tuple[bytes, str]:
    """(the chosen table as bytes, its member or sheet name) of the archive ``data``.

    Raises RecordingError naming the archive: not a readable zip, no table in it, no
    accelerometer's file among several, or a member larger than ``max_bytes``."""
    try:
        zf = zipfile.ZipFile(io.BytesIO(data))
    except (zipfile.BadZipFile, zipfile.LargeZipFile, ValueError, OSError, EOFError,
            struct.error) as exc:
        raise RecordingError(f"{label}: starts like a zip archive but cannot be opened "
                             f"({exc}); expected an .xlsx workbook or a zip of CSV files"
                             ) from None
    with zf:
        names = zf.namelist()
        if "xl/workbook.xml" in names:
            return _workbook_table(zf, label, max_bytes, warnings)
        members = [i for i in zf.infolist() if not i.is_dir()
                   and i.filename.lower().endswith(TABLE_SUFFIXES)
                   and "__MACOSX" not in i.filename
                   and not i.filename.rsplit("/", 1)[-1].startswith(".")]
        if not members:
            raise RecordingError(f"{label}: a zip archive without a CSV or TXT file in it "
                                 f"(it holds {_listed(names)})")
        info, why = _choose([(m.filename.rsplit("/", 1)[-1].rsplit(".", 1)[0], m)
                             for m in members], label)
        body = _read_member(zf, info, label, max_bytes)
    others = [m.filename for m in members if m is not info]
    warnings.append(f"Zip archive: read '{info.filename}' ({why})"
                    + (f"; left aside {_listed(others)} (unzip to read another)."
                       if others else "."))
    return body, info.filename


def _choose(named: list[tuple[str, _T]], label: str) -> tuple[_T, str]:
    """The member the accelerometer's data are in, and why; the only one if one."""
    ranked = []
    for stem, item in named:
        rank, why = next(((r, w) for p, r, w in _CHOICES if p.search(stem)), (0, ""))
        if rank:
            ranked.append((rank, -named.index((stem, item)), item, why))
    if ranked:
        _, _, item, why = max(ranked, key=lambda r: (r[0], r[1]))
        return item, why
    if len(named) == 1:
        return named[0][1], "the only table in it"
    raise RecordingError(f"{label}: no accelerometer's file in this zip archive; it holds "
                         f"{_listed([stem for stem, _ in named])}. Unzip it and read the "
                         "accelerometer's file")


def _listed(names: list[str]) -> str:
    shown = ", ".join(f"'{n}'" for n in names[:10])
    return shown + (f" and {len(names) - 10} more" if len(names) > 10 else "") or "nothing"


def _read_member(zf: zipfile.ZipFile, info: zipfile.ZipInfo, label: str,
                 max_bytes: int) -> bytes:
    """The member's bytes, refused past ``max_bytes`` (its stated size, then as it inflates:
    a forged header cannot make it larger)."""
    if info.file_size > max_bytes:
        raise RecordingError(f"{label}: '{info.filename}' unpacks to "
                             f"{info.file_size / 1e6:.1f} MB, larger than the limit of "
                             f"{max_bytes / 1e6:.0f} MB")
    try:
        with zf.open(info) as fh:
            body = fh.read(max_bytes + 1)
    except (zipfile.BadZipFile, NotImplementedError, RuntimeError, OSError, EOFError,
            ValueError) as exc:   # a corrupt, encrypted or oddly compressed member
        raise RecordingError(f"{label}: cannot unpack '{info.filename}' ({exc})") from None
    if len(body) > max_bytes:
        raise RecordingError(f"{label}: '{info.filename}' unpacks to more than the limit of "
                             f"{max_bytes / 1e6:.0f} MB")
    return body


def _workbook_table(zf: zipfile.ZipFile, label: str, max_bytes: int,
                    warnings: list[str]) -> tuple[bytes, str]:
    """The chosen sheet of an .xlsx workbook as tab-separated text, and the sheet's name."""
    try:
        sheets = _sheets(zf, label, max_bytes)
        if not sheets:
            raise RecordingError(f"{label}: an Excel workbook without a sheet")
        (name, path), why = _choose([(n, (n, p)) for n, p in sheets], label) \
            if len(sheets) > 1 else (sheets[0], "its only sheet")
        strings = _shared_strings(zf, label, max_bytes)
        body = _sheet_text(zf, path, strings, label, max_bytes)
    except ElementTree.ParseError as exc:
        raise RecordingError(f"{label}: an Excel workbook whose XML is broken ({exc})") from None
    others = [n for n, _ in sheets if n != name]
    warnings.append(f"Excel workbook: read sheet '{name}' ({why})"
                    + (f"; left aside {_listed(others)}." if others else "."))
    return body, name


def _sheets(zf: zipfile.ZipFile, label: str, max_bytes: int) -> list[tuple[str, str]]:
    """(sheet name, member path) of every sheet, in the workbook's order."""
    root = ElementTree.fromstring(_read_member(zf, zf.getinfo("xl/workbook.xml"), label,
                                               max_bytes))
    targets: dict[str, str] = {}
    if "xl/_rels/workbook.xml.rels" in zf.namelist():
        rels = ElementTree.fromstring(_read_member(
            zf, zf.getinfo("xl/_rels/workbook.xml.rels"), label, max_bytes))
        for rel in rels.iter(_PKG_REL):
            target = rel.get("Target", "")
            targets[rel.get("Id", "")] = (target.lstrip("/") if target.startswith("/")
                                          else "xl/" + target)
    out = []
    for k, sheet in enumerate(root.iter(_MAIN + "sheet")):
        path = targets.get(sheet.get(_REL, ""), f"xl/worksheets/sheet{k + 1}.xml")
        if path in zf.namelist():
            out.append((sheet.get("name", f"sheet {k + 1}"), path))
    return out


def _shared_strings(zf: zipfile.ZipFile, label: str, max_bytes: int) -> list[str]:
    if "xl/sharedStrings.xml" not in zf.namelist():
        return []
    root = ElementTree.fromstring(_read_member(zf, zf.getinfo("xl/sharedStrings.xml"), label,
                                               max_bytes))
    # A rich-text string is several runs <r><t>…</t></r>: their texts joined.
    return ["".join(t.text or "" for t in si.iter(_MAIN + "t"))
            for si in root.iter(_MAIN + "si")]


def _column_index(ref: str) -> int:
    """'C7' → 2 (0-based column of a cell reference)."""
    k = 0
    for ch in ref:
        if not ch.isalpha():
            break
        k = k * 26 + (ord(ch.upper()) - 64)
    return k - 1


def _sheet_text(zf: zipfile.ZipFile, path: str, strings: list[str], label: str,
                max_bytes: int) -> bytes:
    """The sheet's rows as tab-separated lines (numbers as Excel stores them, text with tabs
    and line breaks made spaces), bounded by ``max_bytes``; rows streamed, not kept."""
    info = zf.getinfo(path)
    if info.file_size > 8 * max_bytes:   # (XML is several times its table's text)
        raise RecordingError(f"{label}: sheet '{path}' unpacks to "
                             f"{info.file_size / 1e6:.1f} MB, too large")
    out = io.BytesIO()
    with zf.open(info) as fh:
        for _, elem in ElementTree.iterparse(fh, events=("end",)):
            if elem.tag != _MAIN + "row":
                continue
            cells: dict[int, str] = {}
            for k, c in enumerate(elem.iter(_MAIN + "c")):
                col = _column_index(c.get("r", "")) if c.get("r") else k
                cells[max(col, 0)] = _cell_text(c, strings)
            elem.clear()
            if cells:
                width = max(cells) + 1
                out.write("\t".join(cells.get(j, "") for j in range(width)).encode() + b"\n")
            if out.tell() > max_bytes:
                raise RecordingError(f"{label}: the sheet is larger than the limit of "
                                     f"{max_bytes / 1e6:.0f} MB")
    return out.getvalue()


def _cell_text(c: ElementTree.Element, strings: list[str]) -> str:
    kind = c.get("t", "n")
    if kind == "inlineStr":
        text = "".join(t.text or "" for t in c.iter(_MAIN + "t"))
    else:
        v = c.find(_MAIN + "v")
        text = v.text or "" if v is not None else ""
        if kind == "s":
            try:
                text = strings[int(text)]
            except (ValueError, IndexError):
                text = ""
    return re.sub(r"[\t\r\n]+", " ", text).strip()
