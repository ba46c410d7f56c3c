"""The web server's hardening, installed once per server process before it starts.

Panel 1.9's server leaves a few doors open on a lab's network; :func:`install` closes them by
patching Panel's and Tornado's request handlers (class attributes, so every handler the server
creates afterwards is covered):

- **Headers** on every response: ``X-Frame-Options: DENY`` and a Content-Security-Policy with
  ``frame-ancestors 'none'`` (no clickjacking), ``object-src 'none'``, ``base-uri 'self'``,
  ``form-action 'self'``, and sources limited to this server (Bokeh's page needs
  inline, eval'd and blob: script; images, styles and fonts may also come from Panel's CDN,
  which its login page uses); ``X-Content-Type-Options: nosniff``; ``Referrer-Policy: same-origin``.
- **Cookies** default to ``SameSite=Lax`` (and ``Secure`` behind HTTPS), so a cross-site POST
  carries no login.
- **Login**: the password compared in constant time; every failure logged with the client's
  address; the next attempts from that address answered only after a delay that doubles with
  each failure (0.5 s … 30 s, forgotten 15 min after the last failure, reset by a success).
  The wait is asynchronous: other sessions keep answering.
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

import asyncio
import hmac
import json
import logging
import os
import sys
import time
import urllib.parse
from collections import OrderedDict
from typing import Any

LOG = logging.getLogger("fullcar.server")

CONTENT_SECURITY_POLICY = "; ".join((
    "default-src 'self'",
    "script-src 'self' 'unsafe-inline' 'unsafe-eval' blob:",
    "style-src 'self' 'unsafe-inline' https://cdn.holoviz.org",
    "img-src 'self' data: blob: https://cdn.holoviz.org",
    "font-src 'self' data: https://cdn.holoviz.org",
    "connect-src 'self' ws: wss:",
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


class LoginThrottle:
    """Failed logins per client address and the delay they earn.

    After n failures within ``window_s`` of each other, the next attempt from that address
    waits ``min(first_delay_s · 2**(n-1), max_delay_s)`` before it is checked. At most
    ``max_clients`` addresses are remembered (the oldest forgotten first), so a flood of
    addresses cannot grow the table without bound."""

    def __init__(self, first_delay_s: float = 0.5, max_delay_s: float = 30.0,
                 window_s: float = 900.0, max_clients: int = 10_000) -> None:
        self.first_delay_s = first_delay_s
        self.max_delay_s = max_delay_s
        self.window_s = window_s
        self.max_clients = max_clients
        self._failures: OrderedDict[str, tuple[int, float]] = OrderedDict()

    def failures(self, client: str, now: float | None = None) -> int:
        """Failures recorded for ``client`` within the window (0 when forgotten)."""
        now = time.monotonic() if now is None else now
        count, last = self._failures.get(client, (0, -float("inf")))
        return count if now - last <= self.window_s else 0

    def delay_s(self, client: str, now: float | None = None) -> float:
        """The wait (s) before ``client``'s next attempt is checked."""
        n = self.failures(client, now)
        return 0.0 if n == 0 else min(self.first_delay_s * 2.0 ** (n - 1), self.max_delay_s)

    def failed(self, client: str, now: float | None = None) -> int:
        """Record a failure; returns the failures within the window, this one included."""
        now = time.monotonic() if now is None else now
        n = self.failures(client, now) + 1
        self._failures.pop(client, None)
        self._failures[client] = (n, now)
        while len(self._failures) > self.max_clients:
            self._failures.popitem(last=False)
        return n

    def succeeded(self, client: str) -> None:
        self._failures.pop(client, None)


THROTTLE = LoginThrottle()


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


def _install_login() -> None:
    import tornado.escape
    from panel import auth
    from panel.config import config
    from panel.io.state import state

    def _validate(self, username: str, password: str) -> bool:
        auth_info = state._server_config.get(self.application, {}).get("basic_auth",
                                                                        config.basic_auth)
        return _password_matches(auth_info, username, password)

    async def post(self) -> None:
        client = self.request.remote_ip or "?"
        wait = THROTTLE.delay_s(client)
        if wait:
            await asyncio.sleep(wait)
        username = self.get_argument("username", "")
        password = self.get_argument("password", "")
        if self._validate(username, password):
            THROTTLE.succeeded(client)
            self.set_current_user(username)
            self.redirect(auth._validate_next_url(self.get_cookie("next_url",
                                                                  state.base_url)))
            return
        n = THROTTLE.failed(client)
        LOG.warning("login failed for user %r from %s (%d in a row; the next attempt waits "
                    "%.1f s)", _printable(username), client, n, THROTTLE.delay_s(client))
        error = "?error=" + tornado.escape.url_escape("Invalid username or password!")
        self.redirect(self.request.path + error)

    # Deliberate patches of Panel's login (see the module doc).
    auth._validate_next_url = lambda url: safe_next_url(url, state.base_url)  # type: ignore[assignment]
    auth.BasicLoginHandler._validate = _validate   # type: ignore[method-assign]
    auth.BasicLoginHandler.post = post   # type: ignore[method-assign]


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
        if config.basic_auth and not self.get_secure_cookie("user",
                                                            max_age_days=config.oauth_expiry):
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


def install() -> None:
    """Install everything above (idempotent). Call before the server starts."""
    if not LOG.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(asctime)s %(name)s %(levelname)s "
                                               "%(message)s"))
        LOG.addHandler(handler)
        LOG.setLevel(logging.INFO)
        LOG.propagate = False
    _install_headers_and_cookies()
    _install_login()
    _install_components()
    _install_liveness()
    _install_local_stylesheets()
    LOG.info("hardening installed: security headers, SameSite cookies, login throttle, "
             "same-site next=, /components and /liveness closed, local stylesheets")
