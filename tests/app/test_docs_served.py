"""The built documentation is served at /docs by `fullcar serve` (the image builds it: a lab's
server is offline), and the page links to it; without built docs there is no link."""

import os
import subprocess
import sys
import urllib.request
from pathlib import Path

from app.views.layout import INTRO, intro
from tests.app.test_access import _free_port, wait_until_answering

ROOT = Path(__file__).resolve().parents[2]


def test_the_intro_links_the_docs_only_where_they_are_served(monkeypatch):
    monkeypatch.delenv("FULLCAR_DOCS_URL", raising=False)
    assert intro() == INTRO
    monkeypatch.setenv("FULLCAR_DOCS_URL", "/docs/index.html")
    assert "[Documentation](/docs/index.html)" in intro()
    monkeypatch.setenv("FULLCAR_DOCS_URL", "https://elsewhere.example/docs")
    assert intro() == INTRO   # this server's own path only


def test_a_new_sessions_page_links_the_docs_where_served(monkeypatch):
    from app.dashboard import Dashboard
    from app.views.layout import page_shell

    monkeypatch.setenv("FULLCAR_DOCS_URL", "/docs/index.html")
    shell = page_shell()
    Dashboard().fill(shell)
    texts = [getattr(o, "object", "") for o in shell.select(lambda x: hasattr(x, "object"))]
    assert any("[Documentation](/docs/index.html)" in str(t) for t in texts)


def test_fullcar_serve_serves_the_built_docs_at_docs(tmp_path):
    docs = tmp_path / "html"
    docs.mkdir()
    (docs / "index.html").write_text("<html><body>FullCar documentation</body></html>")
    env = {**os.environ, "FULLCAR_DATA_DIR": str(tmp_path / "data"),
           "FULLCAR_DOCS_DIR": str(docs), "PYTHONUNBUFFERED": "1"}
    port = _free_port()
    with open(tmp_path / "serve.log", "w") as log:
        proc = subprocess.Popen([sys.executable, "-m", "fullcar", "serve", "--port", str(port)],
                                cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    try:
        wait_until_answering(url)
        with urllib.request.urlopen(url + "/docs/index.html", timeout=30) as r:
            assert r.status == 200 and b"FullCar documentation" in r.read()
        # The server was told where its docs are (the page's link follows FULLCAR_DOCS_URL).
        assert f"--static-dirs docs={docs.resolve()}" in (tmp_path / "serve.log").read_text()
    finally:
        proc.terminate()
        proc.wait(timeout=30)
