"""The server's hardening as units: the login throttle, the next= rule, uploads refused as
they stream in (the served behaviour is in tests/app/test_access.py and tests/ui)."""

from types import SimpleNamespace

import pytest
from tornado.web import HTTPError

from app.server.hardening import _password_matches, safe_next_url
from app.server.login import LoginLimiter, Logins
from app.session.config import MemoryBudget
from app.views.uploads import UPLOAD_CHUNK_BYTES, BoundedFileDropper, Uploads


def test_the_limiter_doubles_caps_forgets_and_stays_bounded():
    t = LoginLimiter(first_delay_s=0.5, max_delay_s=4.0, window_s=100.0, max_keys=3)
    assert t.retry_after_s("a", now=0.0) == 0.0
    waits = []
    for i in range(6):
        t.failed("a", "lab", now=float(10 * i))
        waits.append(t.retry_after_s("a", now=float(10 * i)))
    assert waits == [0.5, 1.0, 2.0, 4.0, 4.0, 4.0]
    assert t.retry_after_s("a", now=52.0) == 2.0   # the wait runs from the last failure
    assert t.retry_after_s("b", now=50.0) == 0.0   # per address
    assert t.name_failures("lab", now=50.0) == 6   # and counted per name
    assert t.retry_after_s("a", now=50.0 + 100.5) == 0.0   # forgotten after the window
    t.succeeded("a", "lab")
    assert t.failures("a", now=51.0) == 0 and t.name_failures("lab", now=51.0) == 0
    for c in "bcde":
        t.failed(c, c, now=60.0)
    assert len(t._by_address) == 3 and t.failures("b", now=60.0) == 0   # oldest dropped


def test_a_login_stands_until_logged_out_or_its_password_changes(tmp_path):
    logins = Logins(tmp_path / "revoked")
    epoch = Logins.epoch("secret", "pw", "lab")
    token = Logins.new_token(epoch)
    assert logins.valid(token, epoch)
    assert not logins.valid(token, Logins.epoch("secret", "pw2", "lab"))   # password changed
    assert not logins.valid(token, Logins.epoch("other-secret", "pw", "lab"))
    other = Logins.new_token(epoch)
    logins.revoke(token)
    assert not logins.valid(token, epoch) and logins.valid(other, epoch)
    # Kept across a restart (a new Logins reads the file).
    assert not Logins(tmp_path / "revoked").valid(token, epoch)
    assert not logins.valid("forged", epoch) and not logins.valid(None, epoch)


@pytest.mark.parametrize("bad", ["///evil.example", "//evil.example/", "/\\evil.example",
                                 "https://evil.example/", "javascript:alert(1)", "app",
                                 "/app\r\nSet-Cookie: x=1"])
def test_next_urls_off_this_site_are_refused(bad):
    with pytest.raises(HTTPError) as err:
        safe_next_url(bad)
    assert err.value.status_code == 400


def test_next_urls_on_this_site_pass():
    assert safe_next_url("/app?x=1#y") == "/app?x=1#y"
    assert safe_next_url("/app", base_url="/fullcar/") == "/fullcar/app"
    assert safe_next_url("") is None


def test_passwords_are_checked_as_panel_does(tmp_path):
    assert _password_matches("pw", "anyone", "pw")
    assert not _password_matches("pw", "anyone", "pW")
    users = tmp_path / "users.json"
    users.write_text('{"ana": "one", "bo": "two"}')
    assert _password_matches(str(users), "bo", "two")
    assert not _password_matches(str(users), "bo", "one")
    assert not _password_matches(str(users), "eve", "one")
    assert not _password_matches(None, "ana", "")


def _chunk(name: str, chunk: int, total: int, data: bytes) -> SimpleNamespace:
    return SimpleNamespace(event_name="upload_event",
                           data={"name": name, "chunk": chunk, "total_chunks": total,
                                 "data": data, "type": "text/csv"})


CSV = b"t,a\n" + b"".join(b"%.3f,%d\n" % (i / 100, i % 7) for i in range(300))


def test_an_upload_over_the_limit_is_refused_as_it_streams_in():
    limit = 2 * UPLOAD_CHUNK_BYTES
    u = Uploads(max_bytes=limit)
    d = u.dropper
    # The page's own limit lifted, the file sent anyway: 3 chunks announced is within the
    # bound of the announcement (2 full chunks before the last), so the bytes decide.
    d._process_event(_chunk("big.csv", 1, 3, b"x" * UPLOAD_CHUNK_BYTES))
    d._process_event(_chunk("big.csv", 2, 3, b"x" * UPLOAD_CHUNK_BYTES))
    assert d._file_buffer   # within the limit so far: kept
    d._process_event(_chunk("big.csv", 3, 3, b"x" * 10))
    assert "big.csv" not in d.value and not d._file_buffer
    assert "refused while uploading" in u.message and "big.csv" in u.message
    # A tampered chunk bigger than the slices the page sends is counted as it is.
    d._process_event(_chunk("fat.csv", 1, 1, b"x" * (limit + 1)))
    assert "fat.csv" not in d.value and not d._file_buffer
    # A file that announces more chunks than the limit allows is refused at its first chunk,
    # and its later chunks are ignored.
    d._process_event(_chunk("huge.csv", 1, 1000, b"x" * 100))
    assert "huge.csv" in u.message and not d._file_buffer
    d._process_event(_chunk("huge.csv", 2, 1000, b"x" * 100))
    assert not d._file_buffer and "huge.csv" not in d.value
    # The session goes on: a good file still imports.
    d._process_event(_chunk("good.csv", 1, 1, CSV))
    assert "good.csv" in d.value and u.recording is not None and u.active == "good.csv"


def test_too_many_files_at_once_are_refused():
    u = Uploads(max_bytes=10 * UPLOAD_CHUNK_BYTES)
    d = u.dropper
    for i in range(9):   # MAX_FILES = 8 in flight at most
        d._process_event(_chunk(f"f{i}.csv", 1, 2, b"x" * 10))
    assert len(d._file_buffer) == 8 and "f8.csv" in u.message


def test_a_file_of_rows_too_short_for_their_number_is_refused_before_its_import():
    # Found: 40 MB of one-number rows (inside every limit) took +1.95 GB and 8.2 s of the
    # event loop; here 2 M two-byte rows are refused at once, with the reason.
    u = Uploads(max_bytes=50 * UPLOAD_CHUNK_BYTES)
    assert u.add("dense.csv", b"a\n" + b"1\n" * 2_000_000) is None
    assert "dense.csv" in u.message and "bytes a row" in u.message and u.recording is None
    assert u.add("good.csv", CSV) is not None   # the session goes on


def test_uploads_share_one_server_wide_memory_budget():
    budget = MemoryBudget(3 * UPLOAD_CHUNK_BYTES)
    refused = []
    a = BoundedFileDropper(10 * UPLOAD_CHUNK_BYTES, 8, lambda n, r: refused.append((n, r)),
                           budget=budget)
    b = BoundedFileDropper(10 * UPLOAD_CHUNK_BYTES, 8, lambda n, r: refused.append((n, r)),
                           budget=budget)
    chunk = b"x" * UPLOAD_CHUNK_BYTES
    a._process_event(_chunk("a.csv", 1, 5, chunk))
    a._process_event(_chunk("a.csv", 2, 5, chunk))
    b._process_event(_chunk("b.csv", 1, 5, chunk))
    assert budget.held_bytes == 3 * UPLOAD_CHUNK_BYTES and not refused
    b._process_event(_chunk("b.csv", 2, 5, chunk))   # another session's: over the budget
    assert refused and refused[0][0] == "b.csv" and "memory for uploads is full" in refused[0][1]
    assert budget.held_bytes == 2 * UPLOAD_CHUNK_BYTES   # b's chunk given back
    a.release_all()   # a session that ends gives back what it held
    assert budget.held_bytes == 0


def test_the_servers_start_keeps_blas_to_one_thread_per_call(monkeypatch):
    # The server's threads share the cores already; a BLAS product spread over them too
    # waited for a busy core (92 ms instead of 2.3 ms under load): app/server_lifecycle.py.
    import threadpoolctl

    from app import server_lifecycle
    from app.server import kernels
    # (only the hook's own work: a real start would load, freeze this process and release
    # the waiting list from its thread while later tests run)
    monkeypatch.setattr(kernels, "start", lambda **_options: None)
    controller = threadpoolctl.ThreadpoolController()
    blas = controller.select(user_api="blas")
    assert blas.lib_controllers, "no BLAS found to limit"
    before = [lib.num_threads for lib in blas.lib_controllers]
    try:
        for lib in blas.lib_controllers:   # as on any machine with two cores or more
            lib.set_num_threads(2)
        server_lifecycle.on_server_loaded(None)
        assert [lib.num_threads for lib in threadpoolctl.ThreadpoolController()
                .select(user_api="blas").lib_controllers] == [1] * len(before)
    finally:
        for lib, n in zip(blas.lib_controllers, before):
            lib.set_num_threads(n)


def test_the_servers_start_freezes_its_objects_but_not_the_first_visitors_dashboard(
        monkeypatch, start_threads_joined):
    # A full collection walks every tracked object; the start's (~260,000, numba's above all)
    # live as long as the server and are frozen out of those passes (app/server_lifecycle.py).
    # The first visitor's Dashboard is built after the freeze: frozen, it would never be
    # collected once its session ends.
    import gc
    import time
    import weakref

    from app import server_lifecycle
    from app.server import kernels, spare
    monkeypatch.setattr(spare, "_spare", None)
    # A start of its own: the hook loads the solver on a thread (app/server/kernels.py) and
    # freezes once it is loaded, so the test waits for that, not for the hook's return.
    for name, value in (("_progress", kernels.Progress()), ("_started", False),
                        ("_served", False), ("_waiting", [])):
        monkeypatch.setattr(kernels, name, value)
    try:
        server_lifecycle.on_server_loaded(None)
        # (polled: a thread an earlier test started may release the waiting list meanwhile)
        deadline = time.monotonic() + 120
        while not (kernels.ready() and kernels.served() and gc.get_freeze_count() > 100_000):
            assert time.monotonic() < deadline, (kernels.progress(), gc.get_freeze_count())
            time.sleep(0.05)
        first = weakref.ref(spare.take())
        gc.collect()
        assert first() is None, "the first visitor's Dashboard outlived its session"
    finally:
        gc.unfreeze()


def test_a_start_that_sessions_waited_for_still_freezes_and_fills_their_pages(
        monkeypatch, start_threads_joined):
    # A session that arrived while the solver loaded has its Document and page from before
    # the freeze; its page is filled after it (and lets go of its Dashboard at the session's
    # end: tests/ui/test_session_memory.py measures that in a server).
    import gc
    import time

    from app import server_lifecycle
    from app.server import kernels, spare
    monkeypatch.setattr(spare, "_spare", None)
    monkeypatch.setattr(server_lifecycle, "SPARE_AFTER_WAITING_S", 3600.0)   # (no spare)
    filled = []
    for name, value in (("_progress", kernels.Progress()), ("_started", False),
                        ("_served", False), ("_waiting", [lambda: filled.append(1)])):
        monkeypatch.setattr(kernels, name, value)
    try:
        server_lifecycle.on_server_loaded(None)
        deadline = time.monotonic() + 120
        while not filled:
            assert time.monotonic() < deadline, kernels.progress()
            time.sleep(0.05)
        assert kernels.ready() and gc.get_freeze_count() > 100_000
    finally:
        gc.unfreeze()


def test_models_made_without_a_rendered_page_take_this_servers_stylesheets(monkeypatch):
    # Panel falls back to its CDN when a document holds no dist_url (its page not rendered,
    # or, under load, a session's late part); a lab's server is often offline.
    import panel as pn
    import panel.reactive
    from bokeh.document import Document
    from bokeh.models import ImportedStyleSheet
    from panel.io.resources import CDN_DIST, LOCAL_DIST

    from app.server.hardening import _install_local_stylesheets

    def urls() -> list[str]:
        root = pn.Column(pn.widgets.Button(label="x"), pn.pane.Markdown("y")).get_root(Document())
        return [s.url for s in root.select({"type": ImportedStyleSheet})]

    monkeypatch.setattr(panel.reactive, "CDN_DIST", CDN_DIST)   # Panel's own (restored after)
    assert any(u.startswith(CDN_DIST) for u in urls())
    _install_local_stylesheets()
    after = urls()
    assert after and all(u.startswith(LOCAL_DIST) for u in after), after
