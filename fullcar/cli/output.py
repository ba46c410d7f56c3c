"""What the ``fullcar`` commands share about writing files and naming who ran them."""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import InputError


def check_output(path: str | os.PathLike[str], force: bool) -> Path:
    """``path`` as a file this command may write: refused (InputError, one line) when it
    exists and ``force`` is not given, or when its folder does not exist."""
    out = Path(path)
    if out.is_dir():
        raise InputError(f"{out}: is a folder; give a file name")
    if not out.parent.is_dir():
        raise InputError(f"{out}: the folder {out.parent} does not exist")
    if out.exists() and not force:
        raise InputError(f"{out} exists already; give --force to overwrite it")
    return out


def shell_user() -> str:
    """Who ran the command, for the library's history: the login name and "(shell)"."""
    import getpass

    try:
        return f"{getpass.getuser()} (shell)"
    except (KeyError, OSError):
        return "shell"
