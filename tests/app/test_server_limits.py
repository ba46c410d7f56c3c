"""A served `fullcar serve` against a hostile or careless client (issue 32): bodies bounded
before any login, slow headers timed out, guesses limited (not queued), logins that end,
login cookies kept out of the page, a trusted proxy's addresses, a cap on sessions.

The server trusts the proxy at 127.0.0.2 (this test connects from that source address to
play the proxy); from 127.0.0.1 it is a direct client whose forwarding headers are ignored."""

import http.client
import json
import os
import re
import socket
import subprocess
import sys
import threading
import time
import urllib.parse
from pathlib import Path

import pytest
from bokeh.util.token import get_token_payload

from tests.app.test_access import _cookies

ROOT = Path(__file__).resolve().parents[2]
APP = Path(os.environ.get("FULLCAR_TEST_APP_DIR", ROOT / "app"))   # another tree's app/
COOKIE_SECRET = "s3cret-" + "y" * 32
PROXY = "127.0.0.2"
MAX_SESSIONS = 12


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    port = _free_port()
    folder = tmp_path_factory.mktemp("limits")
    users = folder / "users.json"
    users.write_text(json.dumps({"lab": "lab-pass-1", "ana": "ana-pass-1"}))
    env = {**os.environ, "FULLCAR_DATA_DIR": str(folder / "data"),
           "FULLCAR_BASIC_AUTH": str(users), "FULLCAR_COOKIE_SECRET": COOKIE_SECRET,
           "FULLCAR_MAX_SESSIONS": str(MAX_SESSIONS), "PYTHONUNBUFFERED": "1"}
    log_path = folder / "serve.log"
    log = open(log_path, "w")
    proc = subprocess.Popen([sys.executable, "-m", "fullcar", "serve", "--port", str(port),
                             "--app-dir", str(APP), "--trusted-proxy", PROXY], cwd=ROOT,
                            env=env, stdout=log, stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 150
    while time.monotonic() < deadline:
        try:
            if _request(port, "/liveness")[0] == 200:
                break
        except OSError:
            time.sleep(0.3)
    else:
        raise RuntimeError(f"the server did not answer; see {log_path}")
    yield port, proc, log_path, users
    proc.terminate()
    proc.wait(10)
    log.close()


def _request(port: int, path: str, method: str = "GET", form: dict | None = None,
             cookie: str = "", source: str | None = None,
             headers: dict | None = None) -> tuple[int, http.client.HTTPMessage, str]:
    """One request, redirects not followed, from ``source`` (an address on lo)."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60,
                                      source_address=(source, 0) if source else None)
    sent = dict(headers or {})
    if cookie:
        sent["Cookie"] = cookie
    body = None
    if form is not None:
        body = urllib.parse.urlencode(form)
        sent["Content-Type"] = "application/x-www-form-urlencoded"
    conn.request(method, path, body=body, headers=sent)
    r = conn.getresponse()
    text = r.read().decode("utf-8", "replace")
    conn.close()
    return r.status, r.headers, text


def _login(port: int, user: str, password: str,
           client: str) -> tuple[int, str, http.client.HTTPMessage]:
    """Log in as ``user`` through the proxy for the client address ``client``: (status,
    the cookies to send on, the response's headers)."""
    status, headers, _ = _request(port, "/login", "POST", {"username": user,
                                                           "password": password},
                                  source=PROXY, headers={"X-Forwarded-For": client})
    return status, _cookies(headers), headers


def _opens_the_app(port: int, cookie: str) -> bool:
    status, _, body = _request(port, "/app", cookie=cookie)
    return status == 200 and "embed_items" in body


def test_a_big_body_before_any_login_is_refused_unread(served):
    # Found: four 50 MB bodies to /login took +299 MiB, held through the failed-login wait.
    port, proc, _, _ = served
    before = rss_mb(proc.pid)
    head = (b"POST /login HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: "
            b"application/x-www-form-urlencoded\r\nContent-Length: 52428800\r\n\r\n")
    for _ in range(4):
        with socket.create_connection(("127.0.0.1", port), timeout=20) as s:
            s.sendall(head)   # the answer comes before any of the body is sent
            answer = s.recv(200)
        assert answer.startswith(b"HTTP/1.1 413"), answer
        with socket.create_connection(("127.0.0.1", port), timeout=20) as s:
            try:   # the body sent anyway: the server has closed, nothing of it is held
                s.sendall(head)
                for _ in range(50):
                    s.sendall(b"x" * 1_000_000)
            except OSError:
                pass
    assert rss_mb(proc.pid) - before < 30, (before, rss_mb(proc.pid))


def test_half_sent_headers_are_timed_out(served):
    # Found: 30 half-sent requests were still held after 75 s (Tornado waits an hour).
    port, _, _, _ = served
    held = []
    for _ in range(5):
        s = socket.create_connection(("127.0.0.1", port), timeout=40)
        s.sendall(b"GET /liveness HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
        held.append(s)
    for s in held:   # each waits for the server to close it (recv gives b"")
        assert s.recv(100) == b""
        s.close()


def test_parallel_guesses_earn_one_judgement_and_the_right_user_gets_in(served):
    # Found: 60 wrong passwords sent at once were all judged within 0.6 s.
    port, _, log_path, _ = served
    results: list[tuple[int, str | None]] = []

    def guess() -> None:
        status, _, headers = _login(port, "lab", "wrong", "10.0.0.5")
        results.append((status, headers.get("Retry-After")))

    threads = [threading.Thread(target=guess) for _ in range(20)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    refused = [r for r in results if r[0] == 429]
    judged = [r for r in results if r[0] == 302]
    assert len(results) == 20 and len(judged) <= 3, results
    assert refused and all(int(r[1] or 0) >= 1 for r in refused), results
    # Another client with the right password is neither refused nor kept waiting by them.
    status, cookie, headers = _login(port, "lab", "lab-pass-1", "10.0.0.6")
    assert status == 302 and "error" not in headers["Location"], headers
    assert _opens_the_app(port, cookie)
    assert log_path.read_text().count("login failed for user 'lab' from 10.0.0.5") == len(judged)


def test_forwarding_headers_count_only_from_the_trusted_proxy(served):
    port, _, log_path, _ = served
    _request(port, "/login", "POST", {"username": "spoof", "password": "x"},
             headers={"X-Forwarded-For": "10.9.9.9"})   # from 127.0.0.1: not the proxy
    log = log_path.read_text()
    assert "user 'spoof' from 127.0.0.1" in log and "10.9.9.9" not in log


def test_cookies_are_secure_behind_the_tls_proxy(served):
    port, _, _, _ = served
    status, headers, _ = _request(port, "/login", "POST", {"username": "ana",
                                                           "password": "ana-pass-1"},
                                  source=PROXY, headers={"X-Forwarded-For": "10.0.1.1",
                                                         "X-Forwarded-Proto": "https"})
    assert status == 302
    user = [c for c in headers.get_all("Set-Cookie") if c.startswith("user=")]
    assert user and "Secure" in user[0], user


def test_a_logout_ends_the_login(served):
    # Found: the old cookie still opened /app after a logout (valid 24 h).
    port, _, _, _ = served
    status, cookie, _ = _login(port, "lab", "lab-pass-1", "10.0.2.1")
    assert status == 302 and _opens_the_app(port, cookie)
    _request(port, "/logout", cookie=cookie)
    assert not _opens_the_app(port, cookie)


def test_a_changed_password_ends_the_logins_made_with_the_old_one(served):
    # Found: after a restart with a new password and the same cookie secret, the old
    # cookie still opened /app; an edited users file is the same change without a restart.
    port, _, _, users = served
    _, ana, _ = _login(port, "ana", "ana-pass-1", "10.0.3.1")
    _, lab, _ = _login(port, "lab", "lab-pass-1", "10.0.3.2")
    assert _opens_the_app(port, ana) and _opens_the_app(port, lab)
    users.write_text(json.dumps({"lab": "lab-pass-1", "ana": "ana-pass-2"}))
    try:
        assert not _opens_the_app(port, ana)
        assert _opens_the_app(port, lab)   # the other user's login stands
    finally:
        users.write_text(json.dumps({"lab": "lab-pass-1", "ana": "ana-pass-1"}))


def test_the_pages_session_token_carries_no_login_cookie(served):
    # Found: the HttpOnly login cookie was copied into the token page script can read.
    port, _, _, _ = served
    _, cookie, _ = _login(port, "lab", "lab-pass-1", "10.0.4.1")
    status, _, page = _request(port, "/app", cookie=cookie)
    assert status == 200
    token = re.search(r'"token":\s*"([^"]+)"', page)
    assert token, page[:500]
    payload = get_token_payload(token.group(1))
    secrets = [c.split("=", 1)[1] for c in cookie.split("; ") if len(c.split("=", 1)[1]) > 8]
    assert secrets
    assert not set(payload.get("cookies", {})) & {"user", "id_token", "fullcar_login"}
    assert not [s for s in secrets if s in json.dumps(payload)], payload.get("cookies")


def test_sessions_beyond_the_servers_budget_are_refused_with_a_message(served):
    # Last: it fills the server's sessions (they expire unused after Bokeh's 15 s).
    port, _, _, _ = served
    _, cookie, _ = _login(port, "lab", "lab-pass-1", "10.0.5.1")
    statuses = []
    for _ in range(MAX_SESSIONS + 2):
        status, _, body = _request(port, "/app", cookie=cookie)
        statuses.append(status)
        if status == 503:
            assert "sessions" in body and str(MAX_SESSIONS) in body, body[:300]
            break
    assert statuses[-1] == 503, statuses
