"""The shared library keeps what users saved (issue 32): delete asks first and moves to a
trash kept for a set time, restorable in the dashboard and by `fullcar library restore`;
every add, delete and restore is logged with who and when; a size quota refuses clearly."""

import datetime as dt
import logging
import subprocess
import sys

import pytest

from app.views.library import LibraryView
from app.views.uploads import Uploads
from fullcar.recordings.store import TRASH_DAYS, RecordingStore


def _csv(seed: int) -> bytes:
    return b"t,a\n" + b"".join(b"%.3f,%d\n" % (i / 100, (i * seed) % 7) for i in range(400))


def test_a_delete_goes_to_the_trash_is_logged_and_can_be_restored(tmp_path, caplog):
    # Found: any session deleted any entry with one click, without owner, log line or undo.
    store = RecordingStore(tmp_path)
    with caplog.at_level(logging.INFO, logger="fullcar.library"):
        entry, _ = store.add("a.csv", _csv(1), who="ana")
        store.delete(entry.id, who="bo")
    assert store.list() == [] and [e.id for e, _, who in store.trash()] == [entry.id]
    assert store.trash()[0][2] == "bo"
    restored = store.restore(entry.id, who="ana")
    assert restored.id == entry.id and [e.id for e in store.list()] == [entry.id]
    actions = [(who, action) for _, who, action, _, _ in store.history(entry.id)]
    assert actions == [("ana", "added"), ("bo", "moved to the trash"), ("ana", "restored")]
    assert "moved to the trash #1 'a.csv' by bo" in caplog.text
    # A second add of the same bytes while in the trash brings the entry back.
    store.delete(entry.id, who="bo")
    again, added = store.add("a.csv", _csv(1), who="cy")
    assert again.id == entry.id and not added and store.trash() == []


def test_the_trash_is_purged_after_its_time_only(tmp_path):
    store = RecordingStore(tmp_path)
    entry, _ = store.add("a.csv", _csv(1))
    store.delete(entry.id)
    now = dt.datetime.now(dt.UTC)
    assert store.purge_trash(now + dt.timedelta(days=TRASH_DAYS - 1)) == 0
    assert store.purge_trash(now + dt.timedelta(days=TRASH_DAYS + 1)) == 1
    assert store.trash() == [] and store.history(entry.id)[-1][2] == "purged"
    with pytest.raises(KeyError):
        store.restore(entry.id)


def test_the_library_quota_refuses_with_its_figures(tmp_path):
    store = RecordingStore(tmp_path, quota_bytes=len(_csv(1)) + 10)
    store.add("a.csv", _csv(1))
    with pytest.raises(ValueError, match=r"library is full.*quota"):
        store.add("b.csv", _csv(2))


def test_the_dashboard_asks_before_deleting_and_restores_from_the_trash(tmp_path):
    uploads = Uploads(max_bytes=10_000_000)
    view = LibraryView(uploads, store=RecordingStore(tmp_path))
    uploads.add("a.csv", _csv(1))
    view.save_active()
    view.refresh()
    view.entries.value = 1
    view.delete_button.clicks += 1   # asks; nothing deleted yet
    assert view.confirm_row.visible and "trash" in view.message.object
    assert list(view.entries.options.values()) == [1]
    view.cancel_delete.clicks += 1
    assert not view.confirm_row.visible and list(view.entries.options.values()) == [1]
    view.delete_button.clicks += 1
    view.confirm_delete.clicks += 1
    assert view.entries.options == {} and list(view.trash.options.values()) == [1]
    view.trash.value = 1
    view.restore_button.clicks += 1
    assert list(view.entries.options.values()) == [1] and "Restored #1" in view.message.object


def test_fullcar_library_restore_and_trash_from_the_shell(tmp_path):
    store = RecordingStore(tmp_path)
    entry, _ = store.add("a.csv", _csv(1))

    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "fullcar", "library", "--data-dir",
                               str(tmp_path), *args], capture_output=True, text=True,
                              timeout=120)
    out = run("delete", str(entry.id))
    assert out.returncode == 0 and "trash" in out.stdout and "restore" in out.stdout
    out = run("trash")
    assert out.returncode == 0 and f"#{entry.id}" in out.stdout
    out = run("restore", str(entry.id))
    assert out.returncode == 0 and f"#{entry.id}" in out.stdout
    assert [e.id for e in store.list()] == [entry.id]
