"""The importer's error type, shared by its stages."""


class RecordingError(ValueError):
    """A recording that cannot be read; the message names the file, line and column."""
