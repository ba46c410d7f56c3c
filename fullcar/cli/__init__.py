"""The ``fullcar`` command: ``serve``, ``simulate``, ``sweep``, ``reproduce``, ``library``,
``events``, ``estimate``, ``calibrate``.

* :mod:`.commands` — the parser and the model's subcommands;
* :mod:`.drive` — ``fullcar events`` and ``fullcar estimate`` on a measured drive;
* :mod:`.calibrate` — ``fullcar calibrate``: the car fitted to drives at known pressures;
* :mod:`.library` — ``fullcar library``: the recordings library and its named cars;
* :mod:`.output` — what the commands share: a file they may write, who ran them.
"""

from .commands import main

__all__ = ["main"]
