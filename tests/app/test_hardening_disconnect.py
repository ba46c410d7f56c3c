"""One log line per disconnect (issue 32): after a flooding client disconnects, the messages
queued for it made one record each (Bokeh's warning, asyncio's "Task exception was never
retrieved" with a traceback): 2.2 MB of log in 25 s. Tested as units, with the records
Bokeh 3.9, Panel 1.9, Tornado 6 and asyncio write (their text as the libraries' sources and
public issue threads give it), not a served flood: see the report of the session that added it."""

from __future__ import annotations

import logging
import sys
from types import SimpleNamespace

from tornado.iostream import StreamClosedError
from tornado.websocket import WebSocketClosedError

from app.server import hardening
from tests.app.loops import run_fresh


def _closed_error() -> BaseException:
    """WebSocketClosedError raised while handling StreamClosedError, as Tornado's
    ``write_message.<locals>.wrapper`` raises it."""
    try:
        try:
            raise StreamClosedError()
        except StreamClosedError:
            raise WebSocketClosedError() from None
    except WebSocketClosedError as exc:
        exc.__context__ = StreamClosedError()
        return exc


def _record(name: str, level: int, msg: str, exc: BaseException | None = None,
            args: tuple = ()) -> logging.LogRecord:
    exc_info = (type(exc), exc, exc.__traceback__) if exc is not None else None
    return logging.LogRecord(name, level, __file__, 1, msg, args, exc_info)


def test_the_records_one_per_queued_message_are_dropped():
    f = hardening.ClosedSocketFilter()
    exc = _closed_error()
    task = ("Task exception was never retrieved\nfuture: <Task finished name='Task-68583' "
            "coro=<WebSocketProtocol13.write_message.<locals>.wrapper() done, defined at "
            "tornado/websocket.py:1086> exception=WebSocketClosedError()>")
    dropped = [
        _record("asyncio", logging.ERROR, task, exc),
        _record("bokeh.server.views.ws", logging.WARNING,
                "Failed sending message as connection was closed"),
        _record("panel.io.document", logging.WARNING,
                "Failed sending message as connection was closed"),
        _record("tornado.application", logging.ERROR, "Exception in callback %r",
                StreamClosedError(), args=("functools.partial(...)",)),
    ]
    assert [f.filter(r) for r in dropped] == [False] * len(dropped)
    kept = [
        _record("bokeh.server.views.ws", logging.INFO,
                "WebSocket connection closed: code=%s, reason=%r", args=(1001, None)),
        _record("tornado.application", logging.ERROR, "Uncaught exception GET /app",
                ValueError("a real bug")),
        _record("asyncio", logging.ERROR, "Task exception was never retrieved",
                RuntimeError("another")),
    ]
    assert [f.filter(r) for r in kept] == [True] * len(kept)


def test_a_closed_websocket_is_said_once_with_the_clients_address(caplog):
    hardening._install_one_line_per_disconnect()
    from bokeh.server.views.ws import WSHandler

    assert all(any(isinstance(x, hardening.ClosedSocketFilter)
                   for x in logging.getLogger(n).filters)
               for n in hardening.CLOSED_SOCKET_LOGGERS)
    sent: list[int] = []

    class Message:
        async def send(self, conn) -> None:   # Bokeh's Message.send on a closed socket
            sent.append(1)
            raise _closed_error()

    handler = SimpleNamespace(request=SimpleNamespace(remote_ip="203.0.113.7"))
    other = SimpleNamespace(request=SimpleNamespace(remote_ip="198.51.100.2"))

    async def flood() -> None:
        for _ in range(500):   # the messages a flooding client left queued
            await WSHandler.send_message(handler, Message())  # type: ignore[arg-type]
        await WSHandler.send_message(other, Message())  # type: ignore[arg-type]

    direct = not hardening.LOG.propagate   # (install() stops it propagating to caplog)
    if direct:
        hardening.LOG.addHandler(caplog.handler)
    try:
        with caplog.at_level(logging.INFO):
            run_fresh(flood())
    finally:
        if direct:
            hardening.LOG.removeHandler(caplog.handler)
    lines = [r for r in caplog.records if "websocket" in r.getMessage().lower()]
    assert [r.getMessage().split(" closed")[0] for r in lines] == [
        "websocket from 203.0.113.7", "websocket from 198.51.100.2"]
    assert all(r.exc_info is None for r in caplog.records)   # no traceback
    assert not any("Failed sending" in r.getMessage() for r in caplog.records)
    assert len(sent) == 2   # after the first failure the rest is dropped, not sent


def test_the_filter_is_installed_by_hardening_install():
    src = sys.modules["app.server.hardening"].install.__code__.co_names
    assert "_install_one_line_per_disconnect" in src
