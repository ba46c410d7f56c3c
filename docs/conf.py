"""Sphinx configuration for FullCar's documentation (built offline).

Build: ``python -m sphinx -W --keep-going -n -b html docs docs/_build/html``
(``pip install -e '.[docs]'`` first). The examples gallery runs every script in
``docs/examples/`` at build time and keeps their figures.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))          # fullcar, and app/ for nothing but paths
os.environ.setdefault("MPLBACKEND", "Agg")

import fullcar  # noqa: E402


def _reproduce_help() -> None:
    """``fullcar reproduce --help`` into the CLI page: that command builds its parser inside
    ``fullcar.seed.reproduce.main``, so sphinx-argparse cannot import it."""
    import contextlib
    import io

    from fullcar.seed import reproduce
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
        reproduce.main(["--help"])
    target = Path(__file__).parent / "user-guide" / "_reproduce_help.txt"
    target.write_text(out.getvalue(), encoding="utf-8")


_reproduce_help()

project = "FullCar"
author = "FullCar developers"
copyright = "FullCar developers"
version = release = fullcar.__version__

extensions = [
    "myst_parser",                     # the prose pages are Markdown, as the README was
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",             # the docstrings are Google style (Args:, Returns:)
    "sphinx.ext.doctest",              # the docstrings' >>> examples, run by -b doctest
    "sphinx.ext.viewcode",             # the source beside each API page, offline
    "sphinxarg.ext",                   # the CLI reference from fullcar's argparse parser
    "sphinx_gallery.gen_gallery",      # the examples, run at build with their figures
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "README.md", "examples/GALLERY_HEADER.rst", "**/_*.txt"]
templates_path = ["_templates"]

# -- the theme: furo, nothing fetched from the network ----------------------------------
html_theme = "furo"
html_title = f"FullCar {release}"
html_show_sourcelink = True

# -- MyST ---------------------------------------------------------------------------------
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3

# -- autodoc / autosummary / napoleon ---------------------------------------------------
autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_description_target = "documented"
autodoc_preserve_defaults = True
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
napoleon_use_param = False
napoleon_use_keyword = False
napoleon_use_ivar = True
napoleon_attr_annotations = True

# -- cross-references: -n (nitpicky) fails on a broken internal one -----------------------
nitpicky = True
# Offline, there are no other projects' inventories (intersphinx needs the network): names
# from numpy, scipy, pandas, dask, the standard library's typing and shape notations in
# docstrings are not FullCar's and are not checked.
nitpick_ignore_regex = [
    ("py:.*", r"(numpy|np|scipy|pandas|pd|dask|distributed|numba|collections|typing|"
              r"os|pathlib|io|datetime|enum|dataclasses)(\..*)?"),
    ("py:.*", r"(ndarray|NDArray|ArrayLike|DataFrame|Path|PathLike|Client|Sequence|Mapping|"
              r"Iterable|Callable|Iterator|Any|Literal|Self|BinaryIO|TextIO|IO|optional)"),
    ("py:.*", r"(int|float|str|bytes|bool|dict|list|tuple|set|frozenset|object|None|"
              r"complex|type|slice|Exception|ValueError|TypeError|KeyError)"),
    ("py:mod", r"xml(\..*)?"),
    # type variables of generic helpers
    ("py:.*", r"fullcar\.(caching\.V|simulation\.R)"),
]
# Names the docstrings refer to that have no page of their own: private helpers (a leading
# underscore), attributes a Google "Attributes" line lists together ("measured, simulated:")
# and one short path the package does not re-export. Each is listed, so a new broken
# reference still fails the build.
nitpick_ignore = [
    ("py:func", "_add_product"),
    ("py:func", "fullcar.solver._kernels.instant._add_product"),
    ("py:meth", "_fill_guard_tail"),
    ("py:func", "fullcar.estimation.car_words"),       # fullcar.estimation.estimate.car_words
    ("py:exc", "InputError"),                          # fullcar.errors.InputError
    ("py:data", "MAX_SETTLE_S"),
    ("py:attr", "Calibration.undetermined"),
    ("py:class", "measured"),
    ("py:class", "spectrogram_measured"),
    ("py:class", "window_s"),
]

# -- doctest -------------------------------------------------------------------------------
# the docstrings' examples use the public names unqualified, as in their own modules
doctest_global_setup = "import numpy as np\nimport fullcar\nfrom fullcar import *\n"
doctest_test_doctest_blocks = "default"

# -- sphinx-gallery ----------------------------------------------------------------------
sphinx_gallery_conf = {
    "examples_dirs": "examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "reset_modules": ("matplotlib",),
    "show_memory": False,
    "min_reported_time": 0,
    "abort_on_example_error": True,
}



# -- the docstrings as written --------------------------------------------------------------
# FullCar's docstrings are Google style read as plain text: |H|, |λ|/2π and **changes are
# the field's notation, "fs (Hz): …" puts a unit where napoleon expects a type, an
# attribute's "Front axle's arrival: …" is not "type: description", and wrapped lines are
# indented as a reader indents them. The hooks below read them so, without changing them.
import importlib  # noqa: E402
import re  # noqa: E402

_KEEP = re.compile(r"(``.+?``|:[\w:.+-]+:`[^`]*`|`[^`]+`_?)")
_SECTIONS = {"args", "arguments", "parameters", "returns", "return", "raises", "yields",
             "attributes", "example", "examples", "note", "notes", "warning", "warnings",
             "see also", "references", "keyword args", "keyword arguments", "other parameters",
             "methods", "todo"}
_HEADER = re.compile(r"^(\s*)([A-Za-z][\w ]*?)(?: \(([^)]*)\))?:\s*$")
_UNIT_FIELD = re.compile(r"^(\s+)(\*{0,2}[\w.]+(?:, ?[\w.]+)*) \(([^)]*)\):(\s|$)")


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def _escape_plain(text: str) -> str:
    out = []
    for k, part in enumerate(_KEEP.split(text)):
        if k % 2:                       # a literal or a role: as it is
            out.append(part)
            continue
        part = part.replace("|", r"\|")
        # a * that opens no emphasis on this line (**changes, 2·π*f)
        part = re.sub(r"(?<![\\*\w])\*{1,2}(?=\w[^*]*$)",
                      lambda m: "".join("\\" + c for c in m.group()), part)
        out.append(part)
    return "".join(out)


_BULLET = re.compile(r"^(\s*)([*-]|\d+\.|\(\w\)) ")
_NAMED = re.compile(r"^\s*\w[\w, ]*: ")


def _before_napoleon(app, what, name, obj, options, lines):
    """The plain-text layout made reStructuredText, before napoleon reads the sections."""
    out: list[str] = []
    section = None                      # indentation of the napoleon section we are in
    code = None                         # indentation of a literal block (after ::) or >>>
    text = None                         # indentation of the current paragraph's text
    prev = ""
    for line in lines:
        stripped = line.strip()
        ind = _indent(line)
        if code is not None and stripped and ind <= code and not stripped.startswith(
                (">>>", "...")):
            code = None
        if section is not None and stripped and ind <= section:
            section = None
        m = _HEADER.match(line)
        if code is None and m and not m.group(3) and m.group(2).lower() in _SECTIONS:
            section = ind
        if code is None and (stripped.startswith(">>>") or prev.rstrip().endswith("::")):
            code = ind if stripped.startswith(">>>") else _indent(prev)
        if not stripped:
            text = None
        elif code is None and section is not None and ind > section:
            m = _UNIT_FIELD.match(line)
            if m and ind == section + 4:    # "fs (Hz): …" → "fs: (Hz) …"
                line = f"{m.group(1)}{m.group(2)}: ({m.group(3)}){m.group(4)}" + \
                    line[m.end():]
        elif code is None and section is None:
            b = _BULLET.match(line)
            if text is None:                                    # a paragraph starts
                text = ind + (len(b.group(0)) - len(b.group(1)) if b else 0)
            elif b and ind <= text:                             # the next item
                if not _BULLET.match(prev) and ind < _indent(prev):
                    out.append("")
                text = ind + len(b.group(0)) - len(b.group(1))
            elif ind > text and prev.rstrip().endswith(":") and not _BULLET.match(prev):
                out.append("")                                  # a block under "…:"
                text = ind
            elif ind > text:
                line = " " * text + stripped                    # a wrapped line
            elif ind < text:
                out.append("")                                  # the block ends
                text = ind + (len(b.group(0)) - len(b.group(1)) if b else 0)
            elif _NAMED.match(line) and _NAMED.match(prev) is None and ind > 0:
                pass
            if ind > 0 and _NAMED.match(line) and out and out[-1].strip() and \
                    _indent(out[-1]) <= ind and not _BULLET.match(line):
                out.append("")                                  # "name: …" entries apart
        out.append(line)
        prev = line
    lines[:] = out


def _after_napoleon(app, what, name, obj, options, lines):
    in_code = None
    for i, line in enumerate(lines):
        stripped = line.strip()
        if stripped.startswith((">>>", "...")):
            continue
        if in_code is not None and stripped and _indent(line) <= in_code:
            in_code = None
        if stripped.endswith("::"):
            in_code = _indent(line)
            continue
        if in_code is None:
            lines[i] = _escape_plain(line)


def _public_alias(target: str) -> str | None:
    """``fullcar.model.road.Bump`` or ``Bump`` → ``fullcar.Bump`` where that is the same
    object (the public names are documented once, under ``fullcar``)."""
    import fullcar as pkg
    parts = target.split(".")
    for k in range(len(parts)):
        head, rest = parts[: len(parts) - k], parts[len(parts) - k:]
        name = head[-1]
        if name in pkg.__all__:
            if len(head) == 1:
                return ".".join(["fullcar", name, *rest])
            try:
                mod = importlib.import_module(".".join(head[:-1]))
            except ImportError:
                continue
            if getattr(mod, name, None) is getattr(pkg, name):
                return ".".join(["fullcar", name, *rest])
    return None


def _missing_reference(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    candidates = [target]
    modname = node.get("py:module")
    if modname and "." not in target:
        candidates.insert(0, f"{modname}.{target}")
    domain = env.get_domain("py")
    for cand in candidates[:-1]:
        found = domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"], cand,
                                    node, contnode)
        if found is not None:
            return found
    for cand in candidates:
        alias = _public_alias(cand)
        if alias and alias != target:
            node["reftarget"] = alias
            found = domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"],
                                        alias, node, contnode)
            if found is not None:
                return found
    # a name written short or under a package that re-exports it: the one object whose
    # full name ends with it (fullcar.estimation.car_words → …estimation.estimate.car_words)
    last = target.split(".")[-1]
    matches = [n for n in domain.objects if n.startswith("fullcar.") and n.endswith("." + last)]
    if "." in target:
        head = target.rsplit(".", 1)[0]
        matches = [n for n in matches if n.startswith(head + ".")] or matches
    matches = sorted(set(matches))
    if len(matches) == 1:
        node["reftarget"] = matches[0]
        return domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"],
                                   matches[0], node, contnode)
    return None


def _skip_public(app, what, name, obj, skip, options):
    """On a module's page, leave out what is documented under its public name."""
    import fullcar as pkg
    if what == "module" and name in pkg.__all__ and getattr(pkg, name, None) is obj:
        return True
    return None


def _napoleon_except_attributes(napoleon_handler):
    """Napoleon reads an attribute's first line as "type: description"; FullCar's
    attribute, data and property docstrings are sentences ("Front axle's arrival: …")."""
    def handler(app, what, name, obj, options, lines):
        if what not in ("attribute", "data", "property"):
            napoleon_handler(app, what, name, obj, options, lines)
    return handler


def setup(app):
    from sphinx.ext import napoleon
    for listener in list(app.events.listeners["autodoc-process-docstring"]):
        if listener.handler is napoleon._process_docstring:
            app.disconnect(listener.id)
            app.connect("autodoc-process-docstring",
                        _napoleon_except_attributes(napoleon._process_docstring),
                        priority=listener.priority)
    app.connect("autodoc-process-docstring", _before_napoleon, priority=400)
    app.connect("autodoc-process-docstring", _after_napoleon, priority=600)
    app.connect("autodoc-skip-member", _skip_public)
    app.connect("missing-reference", _missing_reference)
