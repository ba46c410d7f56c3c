"""The ``fullcar`` command: ``serve``, ``simulate``, ``sweep``, ``reproduce``, ``library``,
``events``, ``estimate``, ``calibrate``.

* :mod:`.commands` — the parser and the model's subcommands;
* :mod:`.drive` — ``fullcar events`` and ``fullcar estimate`` on a measured drive;
* :mod:`.calibrate` — ``fullcar calibrate``: the car fitted to drives at known pressures;
* :mod:`.library` — ``fullcar library``: the recordings library and its named cars;
* :mod:`.output` — what the commands share: a file they may write, who ran them;
* :mod:`.server_options` — what ``fullcar serve`` and the server share (imports nothing heavy).
"""

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """The ``fullcar`` command (:func:`fullcar.cli.commands.main`), its modules imported when
    it runs, not when ``fullcar.cli`` is (the server's start hook imports
    :mod:`.server_options`, and should not pay for the commands)."""
    from .commands import main as run

    return run(argv)
