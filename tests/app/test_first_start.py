"""The first start after an install (issue 34, item 1): the server answers while the solver
compiles in a child process, shows the progress and a linear preview, and fills in when ready;
the library says on stderr that it compiles, once."""

from __future__ import annotations

import io
import subprocess
import sys
import threading
from pathlib import Path

import pytest

import fullcar
import fullcar.compiling as compiling
from app.server import kernels
from app.views.first_start import first_start_page, linear_preview, status_text

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def fresh_progress(monkeypatch, start_threads_joined):
    monkeypatch.setattr(kernels, "_progress", kernels.Progress())
    monkeypatch.setattr(kernels, "_started", False)
    monkeypatch.setattr(compiling, "_noticed", False)
    monkeypatch.setattr(compiling, "_known_incomplete", False)
    return kernels


FAKE_CHILD = """
import sys
for name in ("modal_setup", "modal_scan"):
    print("function", name, "0.1", flush=True)
print("stage linear 0.2", flush=True)
print("function advance 0.3", flush=True)
print("stage contact 0.4", flush=True)
print("done 0.4", flush=True)
sys.exit(int(sys.argv[1]))
"""


def _start(monkeypatch, exit_code: int):
    monkeypatch.setattr(kernels, "compiled_on_disk", lambda: False)
    monkeypatch.setattr(kernels, "COMPILE_COMMAND", [sys.executable, "-c", FAKE_CHILD,
                                                     str(exit_code)])
    ready, previewed = threading.Event(), threading.Event()

    def preview():
        previewed.set()
        return {"t": [], "cases": []}

    kernels.start(on_ready=ready.set, on_linear=preview)
    assert kernels.started()
    return ready, previewed


def test_a_fresh_install_compiles_in_a_child_and_the_server_answers_meanwhile(
        fresh_progress, monkeypatch):
    ready, previewed = _start(monkeypatch, 0)
    # start() returned with the compile still to come: sessions get the progress page.
    assert ready.wait(60), "on_ready never ran"
    assert previewed.wait(10), "the linear preview never ran"
    p = kernels.progress()
    assert (p.stage, p.functions, p.linear_done) == ("ready", 3, True)
    assert p.preview == {"t": [], "cases": []}
    assert p.fraction == 1.0


def test_a_failed_child_falls_back_to_loading_in_the_server_and_says_so(
        fresh_progress, monkeypatch, caplog):
    ready, _ = _start(monkeypatch, 1)
    assert ready.wait(60)
    assert kernels.ready()
    assert "child process failed" in kernels.progress().message


def test_a_cache_that_cannot_be_read_goes_to_the_child_and_says_so(fresh_progress,
                                                                  monkeypatch):
    # compiled_on_disk() None: a numba whose cache layout moved. The server's thread must not
    # compile (it would hold the interpreter's lock against every session for minutes): the
    # child does, or loads what is there.
    monkeypatch.setattr(kernels, "compiled_on_disk", lambda: None)
    monkeypatch.setattr(kernels, "COMPILE_COMMAND", [sys.executable, "-c", FAKE_CHILD, "0"])
    ready = threading.Event()
    kernels.start(on_ready=ready.set, background=True)
    assert ready.wait(60), "on_ready never ran"
    p = kernels.progress()
    assert (p.stage, p.functions) == ("ready", 3) and p.message == kernels.UNREADABLE_CACHE


def test_compiled_kernels_load_in_the_start_hook(fresh_progress, monkeypatch):
    calls = []
    monkeypatch.setattr(kernels, "compiled_on_disk", lambda: True)
    kernels.start(on_ready=lambda: calls.append("ready"))
    assert calls == ["ready"] and kernels.ready()   # ready before start() returned


def test_the_page_shows_progress_then_the_preview_then_reloads_once(fresh_progress):
    p = kernels.progress()
    p.stage, p.functions = "compiling", 55
    reloads = []
    page, update = first_start_page(kernels.progress, lambda: reloads.append(1))
    bar = page.objects[1]
    assert bar.value == 33    # 55 of about 166 functions
    assert "55 of about 166 functions" in status_text(p)
    assert len(page.objects[3].objects) == 0          # no preview yet
    p.preview = {"t": [0.0, 0.1], "cases": [("A", "all standard", [0.0, 1.0], 0.0, False),
                                            ("B", "FL at 1.5 bar", [0.0, 2.0], 30.0, True)]}
    update()
    assert len(page.objects[3].objects) == 1
    table = page.objects[3].objects[0].objects[2].object
    assert "| B | FL at 1.5 bar | +30.0 % | yes: not valid here |" in table
    assert reloads == []
    p.stage = "ready"
    update()
    update()
    assert reloads == [1] and bar.value == 100


def test_a_failed_start_says_so_in_words_as_text(fresh_progress):
    p = kernels.progress()
    p.stage, p.message = "failed", "the solver could not load: <b>boom</b>"
    assert "<b>" not in status_text(p)   # server text reaches the page as text
    assert "could not start" in status_text(p)


def test_the_linear_preview_is_table_3_with_linear_tyres():
    preview = linear_preview()
    labels = [c[0] for c in preview["cases"]]
    assert labels == ["A", "B", "C", "D"]
    a, b = preview["cases"][0], preview["cases"][1]
    assert a[3] == 0.0          # A against itself
    # The same numbers as the library's, with linear contact, computed independently here.
    r = fullcar.simulate([fullcar.Scenario(pressures=(2.3,) * 4, contact="linear"),
                          fullcar.Scenario(pressures=(1.5, 2.3, 2.3, 2.3), contact="linear")],
                         fs=500.0, outputs=["body_acc_FL"])
    e = (r["body_acc_FL"] ** 2).sum(axis=1) / 500.0
    assert b[3] == pytest.approx(100 * (e[1] / e[0] - 1), rel=1e-9)


class _TimerNow:
    """threading.Timer that fires as it starts: the run has lasted the notice's delay before
    its body runs (no sleep of a length, no race with the body's end)."""

    def __init__(self, _delay, function):
        self.function, self.daemon = function, True

    def start(self) -> None:
        self.function()

    def cancel(self) -> None:
        pass


def _compile_something() -> None:
    """A real numba compile inside a run (a function no cache holds): the compile event the
    notice waits for."""
    import numba

    numba.njit(lambda x: x + 1)(1)


@pytest.fixture
def notice(monkeypatch):
    """The notice with nothing compiled on disk and no delay (a run has lasted it at once)."""
    monkeypatch.setattr(compiling, "_noticed", False)
    monkeypatch.setattr(compiling, "_known_incomplete", False)
    monkeypatch.setattr(compiling, "compiled_on_disk", lambda: False)
    monkeypatch.setattr(compiling, "NOTICE_AFTER_S", 0.0)
    return io.StringIO()


def test_the_library_says_on_stderr_that_it_compiles_and_how_long(notice, monkeypatch):
    states = iter([False, True])   # before the run; after it, compiled
    monkeypatch.setattr(compiling, "compiled_on_disk", lambda: next(states))
    with compiling.first_use_notice(notice):
        _compile_something()
    lines = notice.getvalue().splitlines()
    assert len(lines) == 2, lines
    assert "compiling the solver's kernels" in lines[0] and "once" in lines[0]
    assert "compiled in" in lines[1]
    with compiling.first_use_notice(notice):   # a later run in the process: nothing said
        _compile_something()
    assert len(notice.getvalue().splitlines()) == 2


def test_a_run_that_compiles_nothing_says_nothing_however_long(notice, monkeypatch):
    # A script whose runs keep the tyres on the road loads the linear kernels and never
    # compiles the contact solver's: it was told "compiling … compiled in 0 s" at every run,
    # and a long run "compiled in 2 s" with nothing compiled (seen 2026-12-22).
    monkeypatch.setattr(compiling.threading, "Timer", _TimerNow)
    for _ in range(3):
        with compiling.first_use_notice(notice):
            pass          # (its delay has passed: _TimerNow fired)
    assert notice.getvalue() == ""
    with compiling.first_use_notice(notice):
        _compile_something()
    assert "compiled in" in notice.getvalue().splitlines()[-1]


def test_a_quick_run_says_nothing_even_while_it_compiles(monkeypatch):
    monkeypatch.setattr(compiling, "_noticed", False)
    monkeypatch.setattr(compiling, "_known_incomplete", False)
    monkeypatch.setattr(compiling, "compiled_on_disk", lambda: False)
    monkeypatch.setattr(compiling, "NOTICE_AFTER_S", 60.0)   # (the real timer: never fires)
    out = io.StringIO()
    with compiling.first_use_notice(out):
        _compile_something()
    assert out.getvalue() == ""


def test_runs_on_several_threads_at_once_say_it_once(notice):
    # A sweep's chunks start on several threads at once on a fresh install: each waits for
    # the same compile, and each said so before the notice was one run's at a time.
    first_inside, second_done = threading.Event(), threading.Event()
    failures: list[str] = []

    def first() -> None:
        with compiling.first_use_notice(notice):
            _compile_something()
            first_inside.set()
            if not second_done.wait(20):
                failures.append("the second run never ended")

    def second() -> None:
        if not first_inside.wait(20):
            failures.append("the first run never started")
        with compiling.first_use_notice(notice):   # while the first run's notice is out
            _compile_something()
        second_done.set()

    threads = [threading.Thread(target=first), threading.Thread(target=second)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(30)
    assert not failures, failures
    lines = notice.getvalue().splitlines()
    assert len(lines) == 2, lines
    assert "compiling the solver's kernels" in lines[0] and "compiled in" in lines[1]


def test_nothing_is_said_when_the_kernels_are_compiled(monkeypatch):
    monkeypatch.setattr(compiling, "_noticed", False)
    monkeypatch.setattr(compiling, "_known_incomplete", False)
    monkeypatch.setattr(compiling, "compiled_on_disk", lambda: True)
    out = io.StringIO()
    with compiling.first_use_notice(out):
        pass
    assert out.getvalue() == ""


def test_an_empty_numba_cache_reads_as_not_compiled(tmp_path):
    code = "import fullcar.compiling as c; print(c.compiled_on_disk())"
    env = {**__import__("os").environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, check=True, cwd=str(__import__("pathlib").Path(
                             fullcar.__file__).parents[1]))
    assert out.stdout.strip() == "False"
    fullcar.warm_up()   # this process's cache (beside the sources) is filled
    assert compiling.compiled_on_disk() is True


def test_on_a_fresh_install_the_start_hook_leaves_the_dashboard_for_later():
    # The server answers only once its start hook returns: on a fresh install it must not
    # import the dashboard's modules (~1 s) before the progress page can be served, nor look
    # into numba's cache there (numba's import, ~0.6 s): that is the start's thread's work.
    probe = f"""
import sys, threading, time
sys.path.insert(0, {str(ROOT)!r})
import app.server.kernels as kernels
looked = []
kernels.compiled_on_disk = lambda: looked.append(threading.current_thread().name) or False
kernels.COMPILE_COMMAND = [sys.executable, "-c", "import time; time.sleep(30)"]
from app import server_lifecycle
server_lifecycle.on_server_loaded(None)
deadline = time.monotonic() + 30
while kernels.progress().stage != "compiling" and time.monotonic() < deadline:
    time.sleep(0.01)
print(kernels.progress().stage, looked, "app.dashboard" in sys.modules,
      "fullcar.simulation" in sys.modules)
"""
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, timeout=60)
    assert out.stdout.split() == ["compiling", "['fullcar-start']", "False", "False"]


def test_the_first_start_pages_preview_is_let_go_at_the_sessions_end(fresh_progress):
    # The page is made before the start freezes its objects (it stays alive after its
    # session); the preview is built after, and must not stay alive with it.
    ends = []
    page, update = first_start_page(kernels.progress, lambda: None, on_end=ends.append)
    kernels.progress().preview = {"t": [0.0, 0.1], "cases": [
        ("A", "2.3 bar", [0.0, 1.0], 0.0, False)]}
    update()
    preview = page.objects[-1]
    assert preview.objects
    for let_go in ends:
        let_go()
    assert preview.objects == []


@pytest.mark.parametrize("user_level, expected", [(None, compiling.COMPILE_OPT), ("3", "3")])
def test_the_compile_process_runs_at_its_optimisation_level_unless_the_user_set_one(
        user_level, expected):
    # python -m fullcar.compiling (the first start's child, the image's build): LLVM at
    # COMPILE_OPT, ~18 % less compile for the same code speed; a user's NUMBA_OPT wins.
    probe = """
import fullcar.compiling as compiling
compiling.compile_stages = lambda report: 0.0   # (the level is what is asked, not the compile)
compiling.main()
import numba
print(int(numba.config.OPT))
"""
    env = {k: v for k, v in __import__("os").environ.items() if k != "NUMBA_OPT"}
    if user_level is not None:
        env["NUMBA_OPT"] = user_level
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, timeout=60, env=env, cwd=ROOT)
    assert out.stdout.split()[-1] == expected
