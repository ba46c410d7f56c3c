"""Fixtures of the server's tests."""

import threading

import pytest


@pytest.fixture
def start_threads_joined():
    """The start's threads a test leaves running (app/server/kernels.py's, and the tests'
    own, all named "fullcar-…") are joined before the test's patches are undone: left
    running, one would call ``kernels.release_waiting()`` on a later test's patched state
    (seen in CI: a later test's waiting page filled before its solver was "ready")."""
    before = set(threading.enumerate())
    yield
    for thread in threading.enumerate():
        if thread not in before and thread.name.startswith("fullcar-"):
            thread.join(60)
            assert not thread.is_alive(), f"thread {thread.name} still runs after 60 s"
