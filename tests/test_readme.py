"""The README's library example runs as written."""

import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_readme_library_example_runs(capsys):
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        exec(compile(block, "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    out = capsys.readouterr().out
    assert "heave" in out


def _commands(script: str) -> list[str]:
    """The lines a shell would run: comments and blank lines dropped (a '#' that starts a
    line or follows whitespace starts a comment)."""
    out = []
    for line in script.splitlines():
        code = re.split(r"(?:^|\s)#", line, maxsplit=1)[0].strip()
        if code:
            out.append(code)
    return out


def test_readme_quick_start_commands_are_the_ci_commands():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert "pip install -e . && panel serve app/" in text
    assert "pip install -e '.[test]' && pytest" in text
    # The README's test command is a command .ci/run runs, not a comment in it.
    assert "pip install -e '.[test]' && pytest" in _commands(ci)
    # and the type check and the linter, as commands too.
    assert any(c.startswith("mypy ") or c == "mypy" for c in _commands(ci))
    assert any(c.startswith("ruff check .") for c in _commands(ci))


def test_command_reader_ignores_comments():
    script = "# pip install -e '.[test]' && pytest\nset -u  # strict\necho '#not a comment'\n"
    assert _commands(script) == ["set -u", "echo '#not a comment'"]
