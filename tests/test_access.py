"""Access: basic auth keeps the app behind a login; `fullcar serve` binds to localhost."""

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

ROOT = Path(__file__).resolve().parents[1]
COOKIE = "c00kie-" + "x" * 32


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def auth_server(tmp_path_factory):
    port = _free_port()
    env = {**os.environ, "FULLCAR_DATA_DIR": str(tmp_path_factory.mktemp("data")),
           "FULLCAR_BASIC_AUTH": "lab-secret-123", "FULLCAR_COOKIE_SECRET": COOKIE}
    proc = subprocess.Popen([sys.executable, "-m", "fullcar", "serve", "--port", str(port),
                             "--app-dir", str(ROOT / "app")], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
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
    for password, expect_app in (("wrong", False), ("lab-secret-123", True)):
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
    first = proc.stdout.readline()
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
