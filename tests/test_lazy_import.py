"""`import fullcar` is light (issue 34): its public names load their modules on first use, so a
server's start, the compile child and every `fullcar` command pay only for what they use."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import fullcar

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("numba", "scipy", "pandas", "fullcar.simulation", "fullcar.analysis.spectral")


def _imported_after(code: str) -> list[str]:
    """The HEAVY modules a fresh interpreter holds after running ``code``."""
    probe = f"{code}\nimport sys\nprint(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True,
                         text=True, check=True)
    return out.stdout.split()


def test_import_fullcar_loads_none_of_the_heavy_modules():
    assert _imported_after("import fullcar") == []


def test_the_server_options_and_the_command_entry_point_are_light():
    # app/server/startup.py reads the websocket cap before the server answers.
    assert _imported_after("import fullcar.cli, fullcar.cli.server_options") == []


def test_every_public_name_is_the_object_its_module_defines():
    # The lazy table against the imports the type checker reads (TYPE_CHECKING block): a
    # name mapped to the wrong module, or missing, fails here.
    tree = ast.parse((ROOT / "fullcar" / "__init__.py").read_text())
    declared = {alias.name: node.module for node in ast.walk(tree)
                if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module
                for alias in node.names}
    assert set(declared) == set(fullcar.__all__) - {"__version__"}
    for name, module in declared.items():
        expected = getattr(importlib.import_module(f"fullcar.{module}"), name)
        assert getattr(fullcar, name) is expected, name
    assert "simulate" in dir(fullcar)


def test_an_unknown_name_is_an_attribute_error():
    try:
        fullcar.no_such_name  # noqa: B018
    except AttributeError as exc:
        assert "no_such_name" in str(exc)
    else:
        raise AssertionError("fullcar.no_such_name did not raise")


def test_a_module_is_an_attribute_as_after_an_eager_import():
    assert fullcar.simulation.DEFAULT_SPEED_KMH > 0    # (app/session/settings.py reads it so)
    assert fullcar.model.equations.matrices is not None
