"""The recordings library: originals kept, re-uploads spotted, a killed writer loses nothing."""

import hashlib
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import fullcar
from fullcar.recordings.store import RecordingStore


def _csv(seed: int, n: int = 200) -> bytes:
    t = np.arange(n) / 100.0
    acc = 9.81 + np.sin(2 * np.pi * (1 + seed % 7) * t)
    return ("t (s);acc_z (m/s²)\r\n" + "\r\n".join(f"{a:.2f};{b:.6f}".replace(".", ",")
                                                     for a, b in zip(t, acc))).encode()


def test_add_keeps_the_original_bytes_and_spots_a_reupload(tmp_path):
    store = RecordingStore(tmp_path)
    data = _csv(1)
    entry, added = store.add("../../etc/passwd drive.csv", data,
                             metadata={"date": "2026-12-01", "pressure_FL": "1.5", "case": "B",
                                       "notes": "=cmd|' /C calc'!A0"})
    assert added and store.original(entry.id) == data
    assert entry.sha256 == hashlib.sha256(data).hexdigest()
    assert entry.metadata["pressure_FL"] == 1.5 and entry.summary["fs"] == pytest.approx(100.0)
    again, added = store.add("another name.csv", data)
    assert not added and again.id == entry.id
    assert len(store.list()) == 1
    # The user's file name is a label only: nothing named after it exists on disk.
    assert sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith("recordings"))\
        == []
    assert store.open(entry.id).acc.size == 200


def test_list_filter_update_reimport_delete(tmp_path):
    store = RecordingStore(tmp_path)
    a, _ = store.add("a.csv", _csv(1), metadata={"case": "A", "vehicle": "Polo"})
    b, _ = store.add("b.csv", _csv(2), metadata={"case": "D"})
    assert [e.id for e in store.list()] == [b.id, a.id]
    assert [e.id for e in store.list(text="polo")] == [a.id]
    assert [e.id for e in store.list(case="d")] == [b.id]
    store.update_metadata(a.id, notes="dry road")
    assert store.get(a.id).metadata == {"case": "A", "vehicle": "Polo", "notes": "dry road"}
    entry, rec = store.reimport(a.id, fs=50.0, time_column="none")
    assert entry.options == {"fs": 50.0, "time_column": "none"} and rec.fs == 50.0
    assert store.open(a.id).fs == 50.0
    store.delete(a.id)
    with pytest.raises(KeyError, match=f"#{a.id}"):
        store.get(a.id)


def test_bad_input_is_refused_and_nothing_stored(tmp_path):
    store = RecordingStore(tmp_path)
    with pytest.raises(fullcar.RecordingError, match=r"junk\.bin: this is not a text file"):
        store.add("junk.bin", b"\x00\x01garbage")
    with pytest.raises(ValueError, match="unknown metadata field"):
        store.add("a.csv", _csv(1), metadata={"colour": "red"})
    with pytest.raises(ValueError, match="pressure_FR must be a number"):
        store.add("a.csv", _csv(1), metadata={"pressure_FR": "flat"})
    assert store.list() == [] and store.check() == "ok"


WRITER = textwrap.dedent("""
    import sys
    import numpy as np
    from fullcar.recordings.store import RecordingStore
    store = RecordingStore(sys.argv[1])
    for i in range(100000):
        t = np.arange(300) / 100.0
        body = "\\n".join(f"{a:.2f},{np.sin(i + a):.6f}" for a in t)
        entry, _ = store.add(f"drive {i}.csv", f"t (s),acc_z\\n{body}\\n".encode(),
                             metadata={"notes": str(i)})
        print(entry.id, entry.sha256, flush=True)
""")


def test_kill_9_in_the_middle_of_uploads_leaves_every_committed_record(tmp_path):
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(tmp_path)],
                            stdout=subprocess.PIPE, text=True)
    committed = []
    deadline = time.time() + 60
    while len(committed) < 25 and time.time() < deadline:
        line = proc.stdout.readline()
        if line:
            committed.append(line.split())
    proc.send_signal(signal.SIGKILL)  # kill -9, mid-write more often than not
    proc.wait()
    assert len(committed) >= 25
    store = RecordingStore(tmp_path)
    assert store.check() == "ok"
    for entry_id, sha in committed:
        assert hashlib.sha256(store.original(int(entry_id))).hexdigest() == sha
        assert store.open(int(entry_id)).t.size == 300


def test_a_damaged_library_is_set_aside_and_a_new_one_started(tmp_path):
    from fullcar.recordings.store import RecordingStore
    store = RecordingStore(tmp_path)
    data = b"time,acc\n" + b"".join(f"{i / 100:.2f},{9.81 + (i % 7) / 10:.2f}\n".encode()
                                     for i in range(300))
    store.add("drive.csv", data, metadata={"case": "B"})
    store.add("drive2.csv", data.replace(b"9.81", b"9.80"))
    assert (tmp_path / "recordings.sqlite").stat().st_mode & 0o777 == 0o600
    assert tmp_path.stat().st_mode & 0o777 == 0o700
    # Cut the file in half, as a crash or a full disk would.
    path = tmp_path / "recordings.sqlite"
    for suffix in ("-wal", "-shm"):
        (tmp_path / f"recordings.sqlite{suffix}").unlink(missing_ok=True)
    raw = path.read_bytes()
    path.write_bytes(raw[: len(raw) // 2])
    again = RecordingStore(tmp_path)
    assert again.notice and "was damaged" in again.notice
    assert again.damaged_copy.exists() and again.damaged_copy.name.startswith(
        "recordings.sqlite.damaged-")
    assert again.list() == [] and again.check() == "ok"
    recovered, lost = again.recover(again.damaged_copy)
    assert recovered + lost >= 1          # what the cut left readable comes back
    assert len(again.list()) == recovered


def test_a_zero_length_library_is_reported_not_silently_emptied(tmp_path):
    from fullcar.recordings.store import RecordingStore
    (tmp_path / "recordings.sqlite").write_bytes(b"")
    store = RecordingStore(tmp_path)
    assert store.notice and "zero-length" in store.notice


def test_cli_library_on_a_damaged_file_says_so_in_one_line(tmp_path):
    import subprocess
    import sys
    (tmp_path / "recordings.sqlite").write_bytes(b"not a database at all" * 100)
    out = subprocess.run([sys.executable, "-m", "fullcar", "library", "--data-dir",
                          str(tmp_path), "list"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and "Traceback" not in out.stderr
    assert "was damaged" in out.stderr
    check = subprocess.run([sys.executable, "-m", "fullcar", "library", "--data-dir",
                            str(tmp_path), "check"], capture_output=True, text=True, timeout=60)
    assert check.returncode == 0 and check.stdout.strip().endswith(": ok")


def test_exports_and_terminal_lines_are_safe():
    import csv
    import io

    from fullcar.export import csv_safe, csv_writer, terminal_safe
    assert csv_safe("=cmd|' /C calc'!A0") == "'=cmd|' /C calc'!A0"
    assert csv_safe("Polo;=cmd|x") == "Polo;'=cmd|x"     # a semicolon reader splits there
    assert csv_safe("Polo, -1") == "Polo, '-1" and csv_safe(-1.5) == -1.5
    buf = io.StringIO()
    csv_writer(buf).writerow(["Polo;=cmd", 2.5])
    assert buf.getvalue().strip() == '"Polo;=cmd",2.5'
    assert next(iter(csv.reader(io.StringIO(buf.getvalue()))))[0] == "Polo;=cmd"
    assert terminal_safe("evil\x1b[2Jname\x07") == "evil\\x1b[2Jname\\x07"
