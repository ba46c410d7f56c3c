"""Logins that are limited, that end, and that stay out of the page.

- :class:`LoginLimiter`: failed logins counted per client address and per user name. An
  address that failed must wait (0.5 s, doubling to 30 s) before its next attempt is judged;
  an attempt inside that wait is refused at once (429 with ``Retry-After``), never queued, so
  parallel guesses earn one judgement, not sixty, and hold no memory or connection while
  they wait. The judgement itself is a constant-time comparison of microseconds. A success
  resets the address and the name; the wait is the address's own, so one client's guesses
  never make another client wait (behind a proxy, each client has its own address only with
  ``--trusted-proxy``).
- :class:`Logins`: every login gets an id and an epoch in a second signed cookie
  (:data:`LOGIN_COOKIE`). The epoch is an HMAC, under the cookie secret, of the user's name
  and password: a changed password (a restart with a new ``FULLCAR_BASIC_AUTH``, an edited
  users file) ends every login made with the old one. A logout revokes the id on the
  server, in a file kept in the data folder, so the old cookie stays dead after a restart.
  Both are checked on every request and websocket.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import math
import os
import secrets
import threading
import time
from collections import OrderedDict
from pathlib import Path
from typing import Any

LOGIN_COOKIE = "fullcar_login"
AUTH_COOKIES = ("user", "id_token", "access_token", "refresh_token", "oauth_expiry",
                LOGIN_COOKIE)
"""Cookies that carry a login: never copied into a session's token (page script reads it)."""


class LoginLimiter:
    """Failed logins per client address and per user name, and the wait they earn.

    After n failures from an address within ``window_s`` of each other, its next attempt is
    judged only ``min(first_delay_s · 2**(n-1), max_delay_s)`` after the last failure;
    earlier ones are refused (:meth:`retry_after_s` > 0). At most ``max_keys`` addresses and
    names are remembered (the oldest forgotten first): a flood of them cannot grow the tables
    without bound."""

    def __init__(self, first_delay_s: float = 0.5, max_delay_s: float = 30.0,
                 window_s: float = 900.0, max_keys: int = 10_000) -> None:
        self.first_delay_s = first_delay_s
        self.max_delay_s = max_delay_s
        self.window_s = window_s
        self.max_keys = max_keys
        self._by_address: OrderedDict[str, tuple[int, float]] = OrderedDict()
        self._by_name: OrderedDict[str, tuple[int, float]] = OrderedDict()

    def _count(self, table: OrderedDict[str, tuple[int, float]], key: str,
               now: float) -> tuple[int, float]:
        count, last = table.get(key, (0, -math.inf))
        return (count, last) if now - last <= self.window_s else (0, -math.inf)

    def failures(self, client: str, now: float | None = None) -> int:
        """Failures recorded for the address ``client`` within the window."""
        return self._count(self._by_address, client,
                           time.monotonic() if now is None else now)[0]

    def name_failures(self, name: str, now: float | None = None) -> int:
        """Failures recorded for the user name ``name`` (from any address) in the window."""
        return self._count(self._by_name, name, time.monotonic() if now is None else now)[0]

    def delay_s(self, n: int) -> float:
        """The wait (s) n failures in a row earn."""
        return 0.0 if n == 0 else min(self.first_delay_s * 2.0 ** (n - 1), self.max_delay_s)

    def retry_after_s(self, client: str, now: float | None = None) -> float:
        """How long (s) ``client`` must still wait before an attempt is judged (0: now)."""
        now = time.monotonic() if now is None else now
        n, last = self._count(self._by_address, client, now)
        return max(0.0, last + self.delay_s(n) - now)

    def _bump(self, table: OrderedDict[str, tuple[int, float]], key: str, now: float) -> int:
        n = self._count(table, key, now)[0] + 1
        table.pop(key, None)
        table[key] = (n, now)
        while len(table) > self.max_keys:
            table.popitem(last=False)
        return n

    def failed(self, client: str, name: str, now: float | None = None) -> tuple[int, int]:
        """Record a failure; returns the failures of the address and of the name."""
        now = time.monotonic() if now is None else now
        return self._bump(self._by_address, client, now), self._bump(self._by_name, name, now)

    def succeeded(self, client: str, name: str) -> None:
        self._by_address.pop(client, None)
        self._by_name.pop(name, None)


def _auth_table(auth_info: Any) -> dict[str, str] | str | None:
    """Panel's basic-auth setting as a users table (a JSON file's), a single password, or
    None."""
    if isinstance(auth_info, str) and os.path.isfile(auth_info):
        with open(auth_info, encoding="utf-8") as f:
            return json.load(f)
    if isinstance(auth_info, (dict, str)):
        return auth_info
    return None


class Logins:
    """Which logins still stand: an epoch per user and password, and the ids logged out.

    ``revoked_path`` (a file of ``id expiry`` lines) keeps logouts across restarts; None keeps
    them in memory only."""

    def __init__(self, revoked_path: Path | None, max_age_s: float = 86_400.0) -> None:
        self.revoked_path = revoked_path
        self.max_age_s = max_age_s
        self._lock = threading.Lock()
        self._revoked: dict[str, float] = {}
        if revoked_path is not None and revoked_path.is_file():
            now = time.time()
            for line in revoked_path.read_text(encoding="utf-8").splitlines():
                parts = line.split()
                if len(parts) == 2 and float(parts[1]) > now:
                    self._revoked[parts[0]] = float(parts[1])

    @staticmethod
    def epoch(secret: str | bytes, auth_info: Any, user: str) -> str | None:
        """An HMAC of ``user``'s password under the cookie secret (hex, 32 digits); None when
        the user has no password."""
        table = _auth_table(auth_info)
        password = table.get(user) if isinstance(table, dict) else table
        if not isinstance(password, str):
            return None
        key = secret.encode() if isinstance(secret, str) else secret
        return hmac.new(key, f"{user}\0{password}".encode(), hashlib.sha256).hexdigest()[:32]

    @staticmethod
    def new_token(epoch: str) -> str:
        """A login cookie's value: a fresh random id and the epoch."""
        return f"{secrets.token_urlsafe(16)}.{epoch}"

    def valid(self, token: str | None, epoch: str | None) -> bool:
        """Whether a login cookie's value still stands: its epoch current, its id not
        logged out."""
        if not token or epoch is None or "." not in token:
            return False
        login_id, given = token.split(".", 1)
        with self._lock:
            revoked = login_id in self._revoked
        return not revoked and hmac.compare_digest(given, epoch)

    def revoke(self, token: str | None) -> None:
        """Log the login ``token`` out for good (kept until the cookie would have expired)."""
        if not token or "." not in token:
            return
        login_id = token.split(".", 1)[0]
        expiry = time.time() + self.max_age_s
        with self._lock:
            now = time.time()
            self._revoked = {k: v for k, v in self._revoked.items() if v > now}
            self._revoked[login_id] = expiry
            lines = "".join(f"{k} {v:.0f}\n" for k, v in self._revoked.items())
        if self.revoked_path is not None:   # (an OSError: the caller logs it)
            tmp = self.revoked_path.with_suffix(".tmp")
            tmp.write_text(lines, encoding="utf-8")
            os.chmod(tmp, 0o600)
            os.replace(tmp, self.revoked_path)
