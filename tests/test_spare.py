"""The Dashboard built ahead for the next session (app/spare.py)."""

import threading

import pytest

from app import spare
from app.dashboard import Dashboard


@pytest.fixture(autouse=True)
def no_spare():
    spare._spare = None
    yield
    spare._spare = None


def test_the_spare_is_handed_over_once_and_then_a_new_one_is_built():
    spare.build_next(wait=True)
    ahead = spare._spare.result()
    first = spare.take()
    assert first is ahead                          # the one built ahead
    second = spare.take()
    assert isinstance(second, Dashboard) and second is not first   # none left: its own


def test_a_session_arriving_during_the_build_waits_for_it(monkeypatch):
    release = threading.Event()
    built = []

    def slow_dashboard():
        release.wait(10)
        built.append(Dashboard.__new__(Dashboard))
        return built[-1]
    monkeypatch.setattr(spare, "Dashboard", slow_dashboard)
    spare.build_next()                             # in a worker thread, held at the event
    spare.build_next()                             # one at a time: this one does nothing
    threading.Timer(0.2, release.set).start()
    got = spare.take()
    assert built == [got]                          # waited for that one, built no other


def test_a_failed_build_leaves_the_session_to_build_its_own(monkeypatch):
    def broken():
        raise RuntimeError("a bug")
    monkeypatch.setattr(spare, "Dashboard", broken)
    spare.build_next(wait=True)
    monkeypatch.setattr(spare, "Dashboard", lambda: "its own")
    assert spare.take() == "its own"
