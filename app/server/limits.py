"""The HTTP server's own bounds, applied to every connection before any handler (or login)
sees a request.

Tornado's defaults suit a trusted network: a request body of up to 100 MB is read into memory
before the handler runs (and held through the failed-login wait), the headers of a request may
take an hour to arrive, and every client may keep as many connections open as it likes.
:func:`install` patches ``tornado.httpserver.HTTPServer`` (class attributes, so the server
Bokeh makes afterwards, or made already under ``--num-procs``, is covered):

- a request whose ``Content-Length`` is over :data:`MAX_BODY_BYTES` is answered ``413`` and its
  connection closed as soon as its headers are read: the body is never read (uploads travel
  over the websocket, whose messages have their own limit);
- a request's headers must arrive within :data:`HEADER_TIMEOUT_S` (the same bound closes a
  kept-alive connection left idle) and its body within :data:`BODY_TIMEOUT_S`;
- one client address may hold at most :data:`MAX_CONNECTIONS_PER_ADDRESS` HTTP connections
  at once (a trusted proxy is exempt: every client comes through it);
- ``X-Forwarded-For``/``X-Forwarded-Proto`` are believed only from the addresses in
  ``$FULLCAR_TRUSTED_PROXY`` (``fullcar serve --trusted-proxy``): the login limiter then sees
  each client's own address, and cookies get ``Secure`` behind a TLS proxy. From any other
  peer those headers are ignored, so a client cannot choose its own address.
"""

from __future__ import annotations

import logging
import os
from typing import Any

LOG = logging.getLogger("fullcar.server")

MAX_BODY_BYTES = 16 * 1024
"""Largest HTTP request body the server reads (bytes): a login form is under 1 kB."""
HEADER_TIMEOUT_S = 10.0
"""Time a client has to send a request's headers, and the longest an idle kept-alive
connection stays open (s)."""
BODY_TIMEOUT_S = 10.0
"""Time a client has to send a request's body (s)."""
MAX_CONNECTIONS_PER_ADDRESS = 64
"""HTTP connections one client address may hold at once (websockets, once open, not
counted: they are logged in)."""
TRUSTED_PROXY_ENV = "FULLCAR_TRUSTED_PROXY"


def trusted_proxies() -> frozenset[str]:
    """The addresses whose forwarding headers are believed (``$FULLCAR_TRUSTED_PROXY``,
    comma-separated; empty: none)."""
    raw = os.environ.get(TRUSTED_PROXY_ENV, "")
    return frozenset(a.strip() for a in raw.split(",") if a.strip())


def _refuse(request_conn: Any, status: int, reason: str, text: str) -> None:
    """Answer ``status`` on the raw stream and close it, reading nothing more."""
    stream = request_conn.detach()
    body = text.encode()
    head = (f"HTTP/1.1 {status} {reason}\r\nContent-Type: text/plain; charset=utf-8\r\n"
            f"Content-Length: {len(body)}\r\nConnection: close\r\n\r\n").encode()
    stream.write(head + body).add_done_callback(lambda _f: stream.close())


class _BodyLimit:
    """A message delegate that refuses an announced body over the limit before any of it is
    read, and passes everything else on to Tornado's own delegate."""

    def __init__(self, delegate: Any, request_conn: Any) -> None:
        self.delegate = delegate
        self.request_conn = request_conn

    def headers_received(self, start_line: Any, headers: Any) -> Any:
        length = headers.get("Content-Length", "").strip()
        if length and (not length.isdigit() or int(length) > MAX_BODY_BYTES):
            client = getattr(self.request_conn.context, "remote_ip", "?")
            LOG.warning("refused a %s-byte request body to %s from %s (limit %d bytes)",
                        length[:20], str(getattr(start_line, "path", "?"))[:100], client,
                        MAX_BODY_BYTES)
            _refuse(self.request_conn, 413, "Payload Too Large",
                    f"request body over {MAX_BODY_BYTES} bytes\n")
            return None
        return self.delegate.headers_received(start_line, headers)

    def data_received(self, chunk: bytes) -> Any:
        return self.delegate.data_received(chunk)

    def finish(self) -> None:
        self.delegate.finish()

    def on_connection_close(self) -> None:
        self.delegate.on_connection_close()


def _apply_params(server: Any) -> None:
    """This server's connection parameters set to the bounds above (once per server)."""
    if getattr(server, "_fullcar_limits", False):
        return
    params = server.conn_params
    params.max_body_size = MAX_BODY_BYTES   # a chunked body (no Content-Length) stops here
    params.header_timeout = HEADER_TIMEOUT_S
    params.body_timeout = BODY_TIMEOUT_S
    server.xheaders = bool(trusted_proxies()) or server.xheaders
    server._fullcar_limits = True


def install() -> None:
    """Patch Tornado's HTTP server with the bounds above (idempotent)."""
    from tornado import httpserver

    server_cls = httpserver.HTTPServer
    if getattr(server_cls.handle_stream, "_fullcar", False):
        return
    original_handle = server_cls.handle_stream
    original_start = server_cls.start_request
    original_xheaders = httpserver._HTTPRequestContext._apply_xheaders
    trusted = trusted_proxies()

    def handle_stream(self: Any, stream: Any, address: tuple) -> None:
        _apply_params(self)
        peer = address[0] if address else "?"
        if peer not in trusted:
            held = sum(1 for c in self._connections
                       if getattr(c.context, "_orig_remote_ip", None) == peer)
            if held >= MAX_CONNECTIONS_PER_ADDRESS:
                LOG.warning("refused a connection from %s: %d open already (limit %d)", peer,
                            held, MAX_CONNECTIONS_PER_ADDRESS)
                stream.close()
                return
        original_handle(self, stream, address)

    def start_request(self: Any, server_conn: object, request_conn: Any) -> Any:
        return _BodyLimit(original_start(self, server_conn, request_conn), request_conn)

    def apply_xheaders(self: Any, headers: Any) -> None:
        if self._orig_remote_ip in trusted:   # anyone else would choose their own address
            original_xheaders(self, headers)

    handle_stream._fullcar = True   # type: ignore[attr-defined]
    server_cls.handle_stream = handle_stream   # type: ignore[method-assign]
    server_cls.start_request = start_request   # type: ignore[method-assign]
    httpserver._HTTPRequestContext._apply_xheaders = apply_xheaders  # type: ignore[method-assign]
