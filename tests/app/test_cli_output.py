"""`fullcar … -o FILE` (issue 32): an existing file is kept unless --force, a missing folder
is named in one line (no traceback)."""

import subprocess
import sys


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "fullcar", *args], capture_output=True,
                          text=True, timeout=300)


def test_simulate_keeps_an_existing_output_unless_forced_and_names_a_missing_folder(tmp_path):
    # Found: -o overwrote silently, and a missing folder gave a raw traceback.
    out = tmp_path / "signals.csv"
    out.write_text("precious\n")
    r = _run("simulate", "--duration", "1", "-o", str(out))
    assert r.returncode == 2 and "--force" in r.stderr and out.read_text() == "precious\n"
    r = _run("simulate", "--duration", "1", "-o", str(out), "--force")
    assert r.returncode == 0 and "t (s)" in out.read_text().splitlines()[0]
    r = _run("simulate", "--duration", "1", "-o", str(tmp_path / "nowhere" / "x.csv"))
    assert r.returncode == 2 and "does not exist" in r.stderr and "Traceback" not in r.stderr
    assert str(tmp_path / "nowhere") in r.stderr
