"""Stage 1, source and decoding: the bytes of a path, bytes or file object, bounded by
``max_bytes`` (an .xlsx workbook or a zip of CSVs unpacked to its table by
:mod:`.archive`), and the decoded head used for sniffing.

A large file on disk goes to the parser by its path, so its bytes are never held in memory
whole; only its head is read here. Only the head is decoded: the table goes to the parser as
bytes, so a 200 MB file is never held as a Python string too.
"""

from __future__ import annotations

import codecs
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ...errors import RecordingError
from .archive import is_archive, unpack

SNIFF_BYTES = 256 * 1024
"""Bytes of the head decoded and used to find the table's layout."""
LARGE_FILE = 8 * 1024 * 1024
"""Above this size, a file on disk is parsed from its path."""


@dataclass(frozen=True)
class Source:
    """A readable input: ``table`` (the bytes, or the path of a large file) in ``encoding``,
    and ``head_lines``, the first :data:`SNIFF_BYTES` decoded, line endings normalised
    (the last, possibly cut, line left out when the file is longer)."""

    label: str
    table: bytes | Path
    encoding: str
    head_lines: list[str]


def table_size(table: bytes | Path) -> tuple[int, int]:
    """(lines, bytes) of a source's table, counted without parsing it (a large file read in
    1 MiB blocks): its line ends, LF or an old Mac's CR alone, and a last line without one."""
    if isinstance(table, Path):
        lf = cr = size = 0
        last = b"\n"
        with open(table, "rb") as fh:
            while block := fh.read(1024 * 1024):
                lf, cr, size = lf + block.count(b"\n"), cr + block.count(b"\r"), size + len(block)
                last = block[-1:]
    else:
        lf, cr, size = table.count(b"\n"), table.count(b"\r"), len(table)
        last = table[-1:] or b"\n"
    return max(lf, cr) + (last not in (b"\n", b"\r")), size


def source_label(source: Any, name: str | None) -> str:
    """The name a message uses for the input: ``name``, the file's name, or a description."""
    if name:
        return name
    if isinstance(source, (str, os.PathLike)):
        return Path(source).name
    return str(getattr(source, "name", "uploaded data"))


def open_source(source: Any, name: str | None, max_bytes: int,
                warnings: list[str]) -> Source:
    """Read ``source`` (a path, bytes or a binary/text file object) into a :class:`Source`.

    Raises RecordingError naming the input: missing, too large, empty, binary or a broken
    UTF-16 file.
    """
    big = _large_file_head(source, max_bytes)
    if big is not None:
        path, data = big
        label = name or path.name
    else:
        data, label = _source_bytes(source, name, max_bytes)
    if is_archive(data):   # an .xlsx workbook or a zip of CSVs: its table, the member named
        data, member = unpack(data, label, max_bytes, warnings)
        label = f"{label}/{member}"
    if re.search(rb"\S", data) is None:  # (no copy of a large file, unlike data.strip())
        raise RecordingError(f"{label}: the file is empty; expected a table of numbers")
    bom = data.startswith(codecs.BOM_UTF8)
    data, encoding, head = _decode_head(data, label, warnings)
    head = head.replace("\r\n", "\n").replace("\r", "\n")
    head_lines = head.split("\n")
    if len(data) > SNIFF_BYTES:
        head_lines = head_lines[:-1]  # the last line may be cut
    if big is not None:
        encoding = "utf-8-sig" if bom and encoding == "utf-8" else encoding
        return Source(label, big[0], encoding, head_lines)
    return Source(label, data, encoding, head_lines)


def _large_file_head(source: Any, max_bytes: int) -> tuple[Path, bytes] | None:
    """(path, its head) for a large UTF-8 or Latin-1 file on disk, else None."""
    if not isinstance(source, (str, os.PathLike)):
        return None
    path = Path(source)
    try:
        if not (path.is_file() and LARGE_FILE < path.stat().st_size <= max_bytes):
            return None
        with open(path, "rb") as fh:
            head = fh.read(2 * SNIFF_BYTES)
    except OSError:
        return None
    if head.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)) or is_archive(head):
        return None   # re-encoded or unpacked whole (bounded by max_bytes), below
    return path, head


def _source_bytes(source: Any, name: str | None, max_bytes: int) -> tuple[bytes, str]:
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        label = name or path.name
        try:
            size = path.stat().st_size
        except OSError as exc:
            raise RecordingError(f"{label}: cannot open the file ({exc.strerror})") from None
        if size > max_bytes:
            raise RecordingError(f"{label}: the file is {size / 1e6:.1f} MB, larger than the "
                                 f"limit of {max_bytes / 1e6:.0f} MB")
        try:
            return path.read_bytes(), label
        except OSError as exc:
            raise RecordingError(f"{label}: cannot read the file ({exc.strerror})") from None
    if isinstance(source, (bytes, bytearray, memoryview)):
        data = bytes(source)
        label = name or "uploaded data"
    elif hasattr(source, "read"):
        label = name or str(getattr(source, "name", "uploaded file"))
        data = source.read(max_bytes + 1)
        if isinstance(data, str):
            data = data.encode("utf-8")
        if not isinstance(data, (bytes, bytearray)):
            raise RecordingError(f"{label}: the file object gave {type(data).__name__}, "
                                 "expected bytes or text")
        data = bytes(data)
    else:
        raise RecordingError(f"expected a path, bytes or a file object, got "
                             f"{type(source).__name__}")
    if len(data) > max_bytes:
        raise RecordingError(f"{label}: the data is larger than the limit of "
                             f"{max_bytes / 1e6:.0f} MB")
    return data, label


def _decode_head(data: bytes, label: str, warnings: list[str]) -> tuple[bytes, str, str]:
    """(data, encoding for the parser, the decoded head used for sniffing).

    UTF-16 files (rare) are re-encoded as UTF-8 first; a file that is not UTF-8 is read as
    Latin-1, and said.
    """
    for bom, enc in ((codecs.BOM_UTF16_LE, "utf-16-le"), (codecs.BOM_UTF16_BE, "utf-16-be")):
        if data.startswith(bom):
            try:
                data = data[len(bom):].decode(enc).encode("utf-8")
            except UnicodeDecodeError as exc:
                raise RecordingError(f"{label}: starts with a {enc} byte-order mark but is not "
                                     f"valid {enc} (byte {exc.start})") from None
            break
    if data.startswith(codecs.BOM_UTF8):
        data = data[len(codecs.BOM_UTF8):]
    head = data[:SNIFF_BYTES]
    if b"\x00" in head:
        raise RecordingError(f"{label}: this is not a text file (it contains NUL bytes); "
                             "expected CSV or TXT exported from a logger")
    try:
        # Incremental, so a character cut at the head's end is not an error.
        return data, "utf-8", codecs.getincrementaldecoder("utf-8")().decode(head, final=False)
    except UnicodeDecodeError as exc:
        line = head[:exc.start].count(b"\n") + 1
        warnings.append(f"The file is not UTF-8 (first odd byte on line {line}); it was read "
                        "as Latin-1.")
        return data, "latin-1", head.decode("latin-1")
