"""The web server's hardening, installed once per server process before it starts.

Panel 1.9's server leaves a few doors open on a lab's network; :func:`install` closes them by
patching Panel's and Tornado's request handlers (class attributes, so every handler the server
creates afterwards is covered):

- **HTTP bounds** before any handler (:mod:`app.server.limits`): bodies over 16 kB refused
  with 413 unread, headers within 10 s, connections per address capped, forwarding headers
  believed only from ``$FULLCAR_TRUSTED_PROXY``.
- **Headers** on every response: ``X-Frame-Options: DENY`` and a Content-Security-Policy with
  ``frame-ancestors 'none'`` (no clickjacking), ``object-src 'none'``, ``base-uri 'self'``,
  ``form-action 'self'``, ``connect-src 'self'`` (the websocket to this host only), and
  sources limited to this server (Bokeh's page needs
  inline, eval'd and blob: script; images, styles and fonts may also come from Panel's CDN,
  which its login page uses); ``X-Content-Type-Options: nosniff``; ``Referrer-Policy: same-origin``.
- **Cookies** default to ``SameSite=Lax`` (and ``Secure`` behind HTTPS), so a cross-site POST
  carries no login.
- **Login** (:mod:`app.server.login`): the password compared in constant time; every
  failure logged with the client's address and the user name's count; an address that failed
  is judged again only after a wait that doubles with each failure (0.5 s … 30 s, forgotten
  15 min after the last failure, reset by a success), attempts inside it refused at once with
  429 and ``Retry-After``. Logout and a changed password end a login (checked on every
  request and websocket), and the login cookies never enter the page's session token.
- **Redirects after login** stay on this site: ``next=`` must be a path (``/…``), never
  ``//host``, ``///host`` or ``/\\host`` (Panel 1.9.4 lets ``///host`` through).
- **/components/…** (Panel's per-component resources) answers only a logged-in user when a
  login is configured, and never imports a module that is not already loaded (Panel imports
  whatever module the URL names, before any login).
- **/liveness** is a fixed ping: ``?endpoint=…``, which builds a whole dashboard per call
  without a login, is refused.
- **Stylesheets** of models made in a document that holds no ``dist_url`` (Panel sets it when
  it renders a session's page) come from this server, not Panel's CDN: a lab's server is
  often offline, and under load some sessions' late parts got CDN addresses (cause inside
  Panel not found; ``bench/bench_load.py`` counted them as console errors).

Run by ``panel serve app/ --setup app/server_setup.py`` (``fullcar serve`` and the Docker image
do that). Nothing here touches the simulations.
"""

from __future__ import annotations

import hmac
import json
import logging
import math
import os
import sys
import urllib.parse
from pathlib import Path
from typing import Any

from app.server import limits
from app.server.login import AUTH_COOKIES, LOGIN_COOKIE, LoginLimiter, Logins

LOG = logging.getLogger("fullcar.server")
REVOKED_LOGINS_FILE = "revoked-logins"

CONTENT_SECURITY_POLICY = "; ".join((
    "default-src 'self'",
    "script-src 'self' 'unsafe-inline' 'unsafe-eval' blob:",
    "style-src 'self' 'unsafe-inline' https://cdn.holoviz.org",
    "img-src 'self' data: blob: https://cdn.holoviz.org",
    "font-src 'self' data: https://cdn.holoviz.org",
    "connect-src 'self'",
    "worker-src 'self' blob:",
    "frame-ancestors 'none'",
    "base-uri 'self'",
    "form-action 'self'",
    "object-src 'none'",
))
SECURITY_HEADERS = {
    "X-Frame-Options": "DENY",
    "Content-Security-Policy": CONTENT_SECURITY_POLICY,
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "same-origin",
}


LIMITER = LoginLimiter()
LOGINS: Logins | None = None
"""The server's record of standing logins (made by :func:`install`, beside the library)."""


def _logins() -> Logins:
    global LOGINS
    if LOGINS is None:
        from panel.config import config

        from fullcar.recordings.store import default_data_dir

        folder = default_data_dir()
        try:
            folder.mkdir(parents=True, exist_ok=True)
            os.chmod(folder, 0o700)
            path: Path | None = folder / REVOKED_LOGINS_FILE
        except OSError as exc:   # logouts then last until the server stops
            LOG.warning("logouts kept in memory only: %s is not writable (%s)", folder, exc)
            path = None
        LOGINS = Logins(path, max_age_s=float(config.oauth_expiry) * 86_400.0)
    return LOGINS


def safe_next_url(next_url: str | None, base_url: str = "/") -> str | None:
    """``next_url`` if it is a path on this site, else raises tornado's HTTPError(400).

    A path starts with one ``/`` and has no scheme, host or backslash; ``//host``,
    ``///host`` and ``/\\host`` are hosts to a browser. Control characters are refused too
    (a header-splitting attempt)."""
    from tornado.web import HTTPError

    if not next_url:
        return None
    parts = urllib.parse.urlsplit(next_url)
    if (not next_url.startswith("/") or next_url.startswith("//") or "\\" in next_url
            or parts.scheme or parts.netloc or any(ord(c) < 32 or ord(c) == 127
                                                   for c in next_url)):
        LOG.warning("login: refused an off-site next= %r", next_url[:200])
        raise HTTPError(400, "Invalid next url")
    if base_url and base_url != "/" and not next_url.startswith(base_url):
        next_url = next_url.replace("/", base_url, 1)
    return next_url


def _password_matches(auth_info: Any, username: str, password: str) -> bool:
    """Panel's basic-auth rule (one password, or a JSON file of user: password), compared
    in constant time."""
    if isinstance(auth_info, str) and os.path.isfile(auth_info):
        with open(auth_info, encoding="utf-8") as f:
            auth_info = json.load(f)
    if isinstance(auth_info, dict):
        expected = auth_info.get(username)
        if not isinstance(expected, str):
            hmac.compare_digest(password.encode(), password.encode())   # same work either way
            return False
    elif isinstance(auth_info, str):
        expected = auth_info
    else:
        return False
    return hmac.compare_digest(password.encode("utf-8"), expected.encode("utf-8"))


def _printable(text: str, limit: int = 80) -> str:
    from fullcar.export import terminal_safe

    return terminal_safe(text[:limit])


def _auth_info(handler: Any) -> Any:
    """The basic-auth setting the server runs with (a password or a users file)."""
    from panel.config import config
    from panel.io.state import state

    return state._server_config.get(handler.application, {}).get("basic_auth",
                                                                 config.basic_auth)


def login_stands(handler: Any, user: str) -> bool:
    """Whether the request's login cookie for ``user`` still stands (not logged out, the
    password unchanged since): checked on every request and websocket."""
    from panel.config import config

    token = handler.get_secure_cookie(LOGIN_COOKIE, max_age_days=config.oauth_expiry)
    epoch = Logins.epoch(config.cookie_secret or "", _auth_info(handler), user)
    return _logins().valid(token.decode("utf-8", "replace") if token else None, epoch)


def _too_many(handler: Any, retry_s: float) -> None:
    wait = max(1, math.ceil(retry_s))
    handler.set_status(429)
    handler.set_header("Retry-After", str(wait))
    handler.set_header("Content-Type", "text/html; charset=utf-8")
    handler.finish(f"<!doctype html><title>Too many login attempts</title><p>Too many login "
                   f"attempts from this address: try again in {wait} s. "
                   f"<a href='{handler.request.path}'>Back to the login</a></p>")


def _install_login() -> None:
    import tornado.escape
    from panel import auth
    from panel.config import config
    from panel.io.state import state

    def _validate(self, username: str, password: str) -> bool:
        return _password_matches(_auth_info(self), username, password)

    def post(self) -> None:
        client = self.request.remote_ip or "?"
        wait = LIMITER.retry_after_s(client)
        if wait > 0:   # refused, not queued: nothing is held while it waits
            return _too_many(self, wait)
        username = self.get_argument("username", "")
        password = self.get_argument("password", "")
        if self._validate(username, password):
            LIMITER.succeeded(client, username)
            self.set_current_user(username)
            epoch = Logins.epoch(config.cookie_secret or "", _auth_info(self), username)
            self.set_secure_cookie(LOGIN_COOKIE, Logins.new_token(epoch or ""),
                                   expires_days=config.oauth_expiry, httponly=True)
            LOG.info("login of user %r from %s", _printable(username), client)
            self.redirect(auth._validate_next_url(self.get_cookie("next_url",
                                                                  state.base_url)))
            return None
        n, n_name = LIMITER.failed(client, username)
        LOG.warning("login failed for user %r from %s (%d in a row; %d for this name; the "
                    "next attempt is judged after %.1f s)", _printable(username), client, n,
                    n_name, LIMITER.delay_s(n))
        error = "?error=" + tornado.escape.url_escape("Invalid username or password!")
        self.redirect(self.request.path + error)
        return None

    original_logout = auth.LogoutHandler.get

    def logout(self) -> None:
        token = self.get_secure_cookie(LOGIN_COOKIE, max_age_days=config.oauth_expiry)
        try:
            _logins().revoke(token.decode("utf-8", "replace") if token else None)
        except OSError as exc:
            LOG.warning("a logout is kept in memory only (%s)", exc)
        self.clear_cookie(LOGIN_COOKIE)
        LOG.info("logout from %s", self.request.remote_ip)
        original_logout(self)

    original_get_user = auth.BasicAuthProvider.get_user

    def get_user(provider: Any) -> Any:
        inner = original_get_user.fget(provider)   # type: ignore[attr-defined]

        def checked(handler: Any) -> Any:
            user = handler.get_secure_cookie("user", max_age_days=config.oauth_expiry)
            if user and not login_stands(handler, user.decode("utf-8", "replace")):
                return None   # logged out, or the password changed: log in again
            return inner(handler)
        return checked

    # Deliberate patches of Panel's login (see the module doc).
    auth._validate_next_url = lambda url: safe_next_url(url, state.base_url)  # type: ignore[assignment]
    auth.BasicLoginHandler._validate = _validate   # type: ignore[method-assign]
    auth.BasicLoginHandler.post = post   # type: ignore[method-assign]
    auth.LogoutHandler.get = logout   # type: ignore[method-assign]
    auth.BasicAuthProvider.get_user = property(get_user)   # type: ignore[assignment,method-assign]


def _install_session_token() -> None:
    """Login cookies stay out of the session token embedded in the page (page script can
    read the token; the cookies are HttpOnly), and an open websocket whose login ended is
    closed at its next message."""
    from bokeh.server.tornado import BokehTornado
    from panel.config import config
    from panel.io.server import WSHandler

    def exclude_cookies(self: Any) -> list[str]:
        return sorted(set(self._exclude_cookies or []) | set(AUTH_COOKIES))

    BokehTornado.exclude_cookies = property(exclude_cookies)   # type: ignore[assignment,method-assign]
    original_on_message = WSHandler.on_message

    async def on_message(self: Any, fragment: Any) -> Any:
        if config.basic_auth:
            user = self.get_secure_cookie("user", max_age_days=config.oauth_expiry)
            if not user or not login_stands(self, user.decode("utf-8", "replace")):
                LOG.info("closed a websocket from %s: its login ended", self.request.remote_ip)
                self.close(4001, "logged out")
                return None
        return await original_on_message(self, fragment)

    WSHandler.on_message = on_message   # type: ignore[method-assign]


def _install_headers_and_cookies() -> None:
    from tornado import web

    original_clear = web.RequestHandler.clear
    original_set_cookie = web.RequestHandler.set_cookie
    if getattr(original_clear, "_fullcar", False):
        return

    def clear(self) -> None:
        original_clear(self)
        for name, value in SECURITY_HEADERS.items():
            self.set_header(name, value)

    def set_cookie(self, name: str, value: str | bytes, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("samesite", "Lax")
        if self.request.protocol == "https":
            kwargs.setdefault("secure", True)
        original_set_cookie(self, name, value, *args, **kwargs)

    clear._fullcar = True   # type: ignore[attr-defined]
    web.RequestHandler.clear = clear   # type: ignore[method-assign]
    web.RequestHandler.set_cookie = set_cookie   # type: ignore[method-assign]


def _install_components() -> None:
    from panel.config import config
    from panel.io.server import ComponentResourceHandler
    from tornado.web import HTTPError

    original = ComponentResourceHandler.parse_url_path

    def parse_url_path(self, path: str) -> str:
        user = self.get_secure_cookie("user", max_age_days=config.oauth_expiry)
        if config.basic_auth and not (user and login_stands(self, user.decode("utf-8",
                                                                             "replace"))):
            raise HTTPError(403, "log in first")
        module = path.split("/", 1)[0]
        if module not in sys.modules:   # never import on a request's say-so
            raise HTTPError(404, "Module not found")
        return original(self, path)

    ComponentResourceHandler.parse_url_path = parse_url_path   # type: ignore[method-assign]


def _install_local_stylesheets() -> None:
    import panel.reactive
    from panel.io.resources import LOCAL_DIST

    # Panel's fallback when a document has no dist_url (reactive.py: `dist_url = CDN_DIST`);
    # patch_stylesheet then rewrites CDN addresses to this server's copy, as it does for a
    # rendered page (whose dist_url is LOCAL_DIST for an app at the server's root).
    panel.reactive.CDN_DIST = LOCAL_DIST


def _install_liveness() -> None:
    from panel.io.liveness import LivenessHandler
    from tornado.web import HTTPError

    async def get(self) -> None:
        if self.get_argument("endpoint", default=None) is not None:
            raise HTTPError(400, "this server's health check is a fixed ping: GET /liveness "
                            "without ?endpoint=")
        self.set_header("Content-Type", "application/json")
        self.write({self.request.path: True})

    LivenessHandler.get = get   # type: ignore[method-assign]


_INSTALLED = False
MAX_SESSIONS_ENV = "FULLCAR_MAX_SESSIONS"
MAX_SESSIONS = 40
"""Sessions the server holds at once by default (each a dashboard: ~20–60 MB)."""


def max_sessions() -> int:
    """``$FULLCAR_MAX_SESSIONS`` (a whole number ≥ 1) or :data:`MAX_SESSIONS`."""
    raw = os.environ.get(MAX_SESSIONS_ENV, "").strip()
    return int(raw) if raw.isdigit() and int(raw) >= 1 else MAX_SESSIONS


def _install_session_budget() -> None:
    """A new session beyond :func:`max_sessions` gets a 503 page that says so, instead of a
    dashboard the server has no memory for."""
    from panel.io.server import DocHandler

    original_get = DocHandler.get
    limit = max_sessions()

    async def get(self: Any, *args: Any, **kwargs: Any) -> Any:
        held = len(self.application_context.sessions)
        if held >= limit:
            LOG.warning("refused a new session from %s: %d sessions open (limit %d)",
                        self.request.remote_ip, held, limit)
            self.set_status(503)
            self.set_header("Retry-After", "60")
            self.set_header("Content-Type", "text/html; charset=utf-8")
            self.write(f"<!doctype html><title>FullCar is full</title><p>The server holds "
                       f"{held} sessions, its limit of {limit} sessions: try again in a "
                       "minute, or close a FullCar tab you no longer use.</p>")
            return None
        return await original_get(self, *args, **kwargs)   # type: ignore[misc]

    DocHandler.get = get   # type: ignore[method-assign]


CLOSED_SOCKET_LOGGERS = ("asyncio", "tornado.application", "tornado.general",
                         "tornado.websocket", "bokeh.server.views.ws", "panel.io.document")
"""The loggers that write one record per message queued for a websocket already closed."""
_CLOSED_TEXT = ("WebSocketClosedError", "StreamClosedError",
                "Failed sending message as connection was closed")


def _closed_socket_error(exc: BaseException | None) -> bool:
    """True when ``exc`` (or what it was raised from) is a closed websocket or stream."""
    from tornado.iostream import StreamClosedError
    from tornado.websocket import WebSocketClosedError

    seen = 0
    while exc is not None and seen < 8:
        if isinstance(exc, (WebSocketClosedError, StreamClosedError)):
            return True
        exc, seen = exc.__cause__ or exc.__context__, seen + 1
    return False


class ClosedSocketFilter(logging.Filter):
    """Drops the records that a message queued for a closed websocket makes, one each (Bokeh's
    and Panel's "Failed sending message as connection was closed", asyncio's "Task exception
    was never retrieved … WebSocketClosedError" with its traceback, Tornado's "Exception in
    callback" with a StreamClosedError): a flooding client that disconnects wrote 2.2 MB of
    them in 25 s (issue 32). The disconnect is said once instead, by the send path
    (:func:`_install_one_line_per_disconnect`), with the client's address."""

    def filter(self, record: logging.LogRecord) -> bool:
        if record.exc_info and _closed_socket_error(record.exc_info[1]):
            return False
        try:
            text = record.getMessage()
        except Exception:   # a record whose arguments do not format: not ours to judge
            return True
        return not any(t in text for t in _CLOSED_TEXT)


def _said_closed(handler: Any) -> None:
    """The one line for a websocket found closed with messages still queued for it."""
    if getattr(handler, "_fullcar_closed_said", False):
        return
    handler._fullcar_closed_said = True
    request = getattr(handler, "request", None)
    client = getattr(request, "remote_ip", None) or "?"
    LOG.warning("websocket from %s closed by the client with messages still queued; they "
                "were dropped (one line per disconnect)", _printable(str(client), 64))


def _install_one_line_per_disconnect() -> None:
    """Bokeh's send path says a closed websocket once per connection (its address named),
    not once per queued message, and :class:`ClosedSocketFilter` drops the per-message records
    of Bokeh, Panel, asyncio and Tornado."""
    from bokeh.server.views import ws
    from tornado.websocket import WebSocketClosedError

    handler_cls = ws.WSHandler
    if getattr(handler_cls.send_message, "_fullcar", False):
        return

    async def send_message(self: Any, message: Any) -> None:
        if getattr(self, "_fullcar_closed_said", False):
            return None   # closed: the rest of the queue is dropped without a word
        try:
            if ws._message_test_port is not None:
                ws._message_test_port.sent.append(message)
            await message.send(self)
        except WebSocketClosedError:
            _said_closed(self)
        return None

    send_message._fullcar = True   # type: ignore[attr-defined]
    handler_cls.send_message = send_message   # type: ignore[method-assign]
    closed = ClosedSocketFilter()
    for name in CLOSED_SOCKET_LOGGERS:
        logger = logging.getLogger(name)
        if not any(isinstance(f, ClosedSocketFilter) for f in logger.filters):
            logger.addFilter(closed)


def install() -> None:
    """Install everything above (idempotent). Call before the server starts."""
    global _INSTALLED
    if _INSTALLED:
        return
    _INSTALLED = True
    if not LOG.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(asctime)s %(name)s %(levelname)s "
                                               "%(message)s"))
        LOG.addHandler(handler)
        LOG.setLevel(logging.INFO)
        LOG.propagate = False
    limits.install()
    _install_headers_and_cookies()
    _install_login()
    _install_session_token()
    _install_session_budget()
    _install_components()
    _install_liveness()
    _install_local_stylesheets()
    _install_one_line_per_disconnect()
    LOG.info("hardening installed: request bodies ≤ %d bytes, headers within %.0f s, "
             "security headers, SameSite cookies, login limiter, logins that end, same-site "
             "next=, /components and /liveness closed, local stylesheets, one line per "
             "disconnect; trusted proxies: %s",
             limits.MAX_BODY_BYTES, limits.HEADER_TIMEOUT_S,
             ", ".join(sorted(limits.trusted_proxies())) or "none")
