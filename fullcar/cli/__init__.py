"""The ``fullcar`` command: ``serve``, ``simulate``, ``sweep``, ``reproduce``, ``library``,
``events``, ``estimate``, ``calibrate``.

* :mod:`.commands` — the parser and the model's subcommands;
* :mod:`.drive` — ``fullcar events`` and ``fullcar estimate`` on a measured drive;
* :mod:`.calibrate` — ``fullcar calibrate``: the car fitted to drives at known pressures.
"""

from .commands import main

__all__ = ["main"]
