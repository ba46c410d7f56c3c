"""FullCar's documented error types.

Every refusal of a user's input — a parameter out of range, a setting that would need too
much work, a file that cannot be read — is a :class:`FullCarInputError`, whose message names
the field, file, line or column and what was expected. Anything else that escapes the library
is a bug, reported with its own type.
"""


class FullCarInputError(ValueError):
    """A parameter, setting or file refused; the message says which and what was expected.
    A ValueError, so ``except ValueError`` keeps working."""


class RecordingError(FullCarInputError):
    """A recording that cannot be read; the message names the file, line and column."""


InputError = FullCarInputError
"""The short name the library's modules raise it by."""
