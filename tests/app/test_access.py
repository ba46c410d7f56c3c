"""Access: basic auth keeps the app behind a login; `fullcar serve` binds to localhost."""

import http.client
import json
import os
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.parse
import urllib.request
from http.cookiejar import CookieJar
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
COOKIE = "c00kie-" + "x" * 32


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def auth_server(tmp_path_factory):
    port = _free_port()
    env = {**os.environ, "FULLCAR_DATA_DIR": str(tmp_path_factory.mktemp("data")),
           "FULLCAR_BASIC_AUTH": "lab-secret-123", "FULLCAR_COOKIE_SECRET": COOKIE,
           "PYTHONUNBUFFERED": "1"}   # the log read by the tests is complete at each answer
    log_path = tmp_path_factory.mktemp("log") / "serve.log"
    log = open(log_path, "w")
    proc = subprocess.Popen([sys.executable, "-m", "fullcar", "serve", "--port", str(port),
                             "--app-dir", str(ROOT / "app")], cwd=ROOT, env=env,
                            stdout=log, stderr=subprocess.STDOUT, text=True)
    proc.log_path = log_path
    url = f"http://127.0.0.1:{port}"
    for _ in range(120):
        try:
            urllib.request.urlopen(url + "/liveness", timeout=1)
            break
        except urllib.error.HTTPError:
            break  # answering (liveness may sit behind the login)
        except OSError:
            time.sleep(0.5)
    yield url, proc
    proc.terminate()
    proc.wait(10)
    log.close()


def test_unauthenticated_request_gets_the_login_page_not_the_app(auth_server):
    url, _ = auth_server
    with urllib.request.urlopen(url + "/app", timeout=10) as r:
        body = r.read().decode()
        final = r.geturl()
    assert "login" in final
    assert 'type="password"' in body or "password" in body.lower()
    assert "FullCar" not in body and "embed_items" not in body  # no Bokeh document served


def test_logging_in_reaches_the_app_and_a_wrong_password_does_not(auth_server):
    url, _ = auth_server
    # (the right one first: a wrong one makes this address wait 0.5 s before the next)
    for password, expect_app in (("lab-secret-123", True), ("wrong", False)):
        jar = CookieJar()
        opener = urllib.request.build_opener(urllib.request.HTTPCookieProcessor(jar))
        data = urllib.parse.urlencode({"username": "lab", "password": password}).encode()
        try:
            opener.open(url + "/login", data=data, timeout=10).read()
        except urllib.error.HTTPError:
            pass
        with opener.open(url + "/app", timeout=20) as r:
            page = r.read().decode()
            final = r.geturl()
        assert ("login" not in final) == expect_app, (password, final)
        if expect_app:
            assert "embed_items" in page


def test_serve_binds_to_localhost_by_default(auth_server):
    _, proc = auth_server
    # The command line it ran is printed first, with the secrets masked.
    first = proc.log_path.read_text().splitlines()[0]
    assert "--address 127.0.0.1" in first
    assert "lab-secret-123" not in first and "c00kie" not in first


def test_secrets_are_not_on_the_servers_command_line(auth_server):
    # What `ps` shows every user of the machine: /proc/PID/cmdline of the server process
    # (fullcar serve became it by exec).
    _, proc = auth_server
    cmdline = Path(f"/proc/{proc.pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    assert "panel" in cmdline and "serve" in cmdline
    assert "lab-secret-123" not in cmdline and "c00kie" not in cmdline


def test_bad_server_settings_are_refused_at_start(tmp_path):
    env = {**os.environ, "FULLCAR_DATA_DIR": str(tmp_path)}
    for extra, words in (({"FULLCAR_UPLOAD_LIMIT_MB": "inf"}, "FULLCAR_UPLOAD_LIMIT_MB"),
                         ({"FULLCAR_UPLOAD_LIMIT_MB": "abc"}, "number of MiB"),
                         ({"FULLCAR_BASIC_AUTH": "pw", "FULLCAR_COOKIE_SECRET": "short"},
                          "at least 32 bytes")):
        out = subprocess.run([sys.executable, "-m", "fullcar", "serve", "--port", "1"],
                             env={**env, **extra}, capture_output=True, text=True, timeout=60)
        assert out.returncode == 2 and words in out.stderr, (extra, out.stderr)
    out = subprocess.run([sys.executable, "-m", "fullcar", "serve", "--basic-auth", "pw"],
                         env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "readable by every user" in out.stderr
    assert "FULLCAR_BASIC_AUTH" in out.stderr


def test_compose_requires_a_login_and_binds_localhost():
    text = (ROOT / "docker-compose.yml").read_text(encoding="utf-8")
    assert '"${FULLCAR_BASIC_AUTH:?' in text and '"${FULLCAR_COOKIE_SECRET:?' in text
    assert '"${FULLCAR_BIND:-127.0.0.1}:' in text
    # Found: no memory limit, read-only root, dropped capabilities or no-new-privileges.
    assert "mem_limit:" in text and "read_only: true" in text
    assert "cap_drop: [ALL]" in text and "no-new-privileges:true" in text


def test_serve_refuses_a_public_address_without_a_login(tmp_path):
    # Found: the README's `docker run -p 5006:5006 …` served the dashboard without a login
    # on every interface (the image binds 0.0.0.0).
    env = {k: v for k, v in os.environ.items() if k not in ("FULLCAR_BASIC_AUTH",
                                                             "FULLCAR_ALLOW_NO_LOGIN")}
    env["FULLCAR_DATA_DIR"] = str(tmp_path)
    out = subprocess.run([sys.executable, "-m", "fullcar", "serve", "--address", "0.0.0.0",
                          "--port", "1"], env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "no login" in out.stderr and "--allow-no-login" in out.stderr


def wait_until_answering(url: str, tries: int = 240) -> None:
    """Poll ``url``/liveness until the server answers (any HTTP status: it may sit behind the
    login), at most ``tries`` × 0.5 s: a server's start loads its compiled kernels first."""
    for _ in range(tries):
        try:
            urllib.request.urlopen(url + "/liveness", timeout=1)
            return
        except urllib.error.HTTPError:
            return
        except OSError:
            time.sleep(0.5)


def test_the_image_makes_a_login_for_the_run_instead_of_serving_open(tmp_path):
    # The Docker image sets FULLCAR_GENERATE_LOGIN=1: with no login on its public address it
    # starts closed, with a password made for the run and said once in the log.
    env = {k: v for k, v in os.environ.items() if k not in ("FULLCAR_BASIC_AUTH",
                                                             "FULLCAR_ALLOW_NO_LOGIN")}
    env.update(FULLCAR_DATA_DIR=str(tmp_path), FULLCAR_GENERATE_LOGIN="1", PYTHONUNBUFFERED="1")
    port = _free_port()
    log_path = tmp_path / "serve.log"
    with open(log_path, "w") as log:
        proc = subprocess.Popen([sys.executable, "-m", "fullcar", "serve", "--address",
                                 "0.0.0.0", "--port", str(port)], env=env, stdout=log,
                                stderr=subprocess.STDOUT, text=True, cwd=ROOT)
    url = f"http://127.0.0.1:{port}"
    try:
        wait_until_answering(url)
        text = log_path.read_text()
        assert "this run's password is" in text, text
        password = text.split("this run's password is ")[1].split()[0]
        assert len(password) >= 12
        status, headers, _ = _raw(url, "/app")
        assert status == 302 and "login" in headers.get("Location", "")
        status, _ = _login(url, password)
        assert status == 302   # the run's password opens it
    finally:
        proc.terminate()
        proc.wait(timeout=30)


# -- hardening (app/server/hardening.py, installed by `fullcar serve --setup app/server_setup.py`)
def _raw(url: str, path: str, method: str = "GET", form: dict | None = None,
         cookie: str = "") -> tuple[int, http.client.HTTPMessage, str]:
    """One request, redirects not followed: (status, headers, body)."""
    parts = urllib.parse.urlsplit(url)
    conn = http.client.HTTPConnection(parts.hostname, parts.port, timeout=60)
    headers = {"Cookie": cookie} if cookie else {}
    body = None
    if form is not None:
        body = urllib.parse.urlencode(form)
        headers["Content-Type"] = "application/x-www-form-urlencoded"
    conn.request(method, path, body=body, headers=headers)
    r = conn.getresponse()
    text = r.read().decode("utf-8", "replace")
    conn.close()
    return r.status, r.headers, text


def _cookies(headers: http.client.HTTPMessage) -> str:
    return "; ".join(c.split(";", 1)[0] for c in headers.get_all("Set-Cookie") or [])


def _login(url: str, password: str, cookie: str = "") -> tuple[int, http.client.HTTPMessage]:
    status, headers, _ = _raw(url, "/login", "POST", {"username": "lab",
                                                      "password": password}, cookie)
    return status, headers


@pytest.mark.parametrize("next_url", ["///evil.example/x", "//evil.example/x",
                                      "/\\evil.example/x", "https://evil.example/x"])
def test_the_redirect_after_login_stays_on_this_site(auth_server, next_url):
    url, _ = auth_server
    status, headers, _ = _raw(url, "/login?next=" + urllib.parse.quote(next_url, safe=""))
    cookie = _cookies(headers)
    # Refused outright, or at least never sent off-site after a good password.
    if status == 200:
        status, headers = _login(url, "lab-secret-123", cookie)
        location = headers.get("Location", "")
        assert location.startswith("/") and not location.startswith("//") \
            and "\\" not in location, location
    else:
        assert status == 400


def test_every_response_forbids_framing_and_cookies_are_same_site(auth_server):
    url, _ = auth_server
    status, headers, _ = _raw(url, "/login")
    assert status == 200
    assert headers["X-Frame-Options"] == "DENY"
    csp = headers["Content-Security-Policy"]
    assert "frame-ancestors 'none'" in csp and "object-src 'none'" in csp
    assert "connect-src 'self'" in csp and "ws:" not in csp   # found: any host's websocket
    assert headers["X-Content-Type-Options"] == "nosniff"
    status, headers = _login(url, "lab-secret-123", _cookies(headers))
    assert status == 302
    user = [c for c in headers.get_all("Set-Cookie") if c.startswith("user=")]
    assert user and "SameSite=Lax" in user[0] and "HttpOnly" in user[0], user
    status, headers, body = _raw(url, "/app", cookie=_cookies(headers))
    assert status == 200 and "embed_items" in body
    assert headers["X-Frame-Options"] == "DENY"


def test_components_route_imports_no_module_and_needs_a_login(auth_server):
    # `this` prints the Zen of Python when imported: the log shows whether the server did.
    url, proc = auth_server
    status, _, _ = _raw(url, "/components/this/Zen/css/zen.css")
    assert status in (403, 404)
    _, headers = _login(url, "lab-secret-123", _cookies(_raw(url, "/login")[1]))
    status, _, _ = _raw(url, "/components/this/Zen/css/zen.css", cookie=_cookies(headers))
    assert status == 404
    assert "Beautiful is better than ugly" not in proc.log_path.read_text()


def test_liveness_is_a_fixed_ping_without_login(auth_server):
    url, _ = auth_server
    status, _, body = _raw(url, "/liveness")
    assert status == 200 and json.loads(body) == {"/liveness": True}
    status, _, _ = _raw(url, "/liveness?endpoint=/app")   # built a dashboard per call
    assert status == 400


def test_failed_logins_are_logged_and_limited(auth_server):
    # Last in this module: it leaves 127.0.0.1 with a wait, which its final login resets.
    url, proc = auth_server
    status, headers = _login(url, "guess")
    assert status == 302 and "error=" in headers["Location"]
    # At once again: refused, not judged (nor held), and told how long to wait.
    status, headers = _login(url, "guess")
    assert status == 429 and int(headers["Retry-After"]) >= 1
    retry = int(headers["Retry-After"])
    for _ in range(3):   # each failure judged after its wait doubles the next (0.5, 1, 2 s)
        deadline = time.monotonic() + 60
        while status == 429 and time.monotonic() < deadline:
            time.sleep(retry)
            status, headers = _login(url, "guess")
            retry = int(headers.get("Retry-After", 0))
        assert status == 302 and "error=" in headers["Location"]
        status = 429
    log = proc.log_path.read_text()
    assert log.count("login failed for user 'lab' from 127.0.0.1") >= 4, log[-2000:]
    assert "(4 in a row" in log and "judged after 4.0 s" in log
    status, headers = _login(url, "lab-secret-123")
    while status == 429:
        time.sleep(int(headers["Retry-After"]))
        status, headers = _login(url, "lab-secret-123")
    assert status == 302 and "error" not in headers["Location"]
    _login(url, "guess")   # a success forgot the failures
    assert "(1 in a row" in proc.log_path.read_text()
