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
from fullcar.store import RecordingStore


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
    from fullcar.store import RecordingStore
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
