"""The ``fullcar`` command: ``serve``, ``simulate``, ``sweep``, ``reproduce``, ``library``,
``events``, ``estimate``.

* :mod:`.commands` — the parser and the model's subcommands;
* :mod:`.drive` — ``fullcar events`` and ``fullcar estimate`` on a measured drive.
"""

from .commands import main

__all__ = ["main"]
