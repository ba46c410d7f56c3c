"""The importer's stages, each a small function with a small typed result.

:func:`fullcar.read_recording` runs them in order (``fullcar/recordings/recording.py``,
``_run_stages``); each can be called and tested alone:

1. :mod:`.options` — :class:`ReadOptions`, every option validated before a byte is read
   (shared by the library, the recordings store and the dashboard's upload form);
2. :mod:`.source` — the bytes, bounded, and the decoded head (:class:`Source`);
3. :mod:`.layout` — separator, decimal mark, where the table starts, the header and the
   preamble's metadata (:class:`Layout`);
4. :mod:`.table` — the rows parsed into float columns (:class:`Table`);
5. :mod:`.timecolumn` — the clock and its unit (:class:`Samples`);
6. :mod:`.repair` — sentinels and empty fields;
   then :func:`fullcar.recordings.importer.timebase.uniform_time` puts the samples on a uniform
grid; 7. :mod:`.vertical` — the vertical channel, or the projection on gravity
   (:class:`VerticalChoice`);
8. :mod:`.acceleration` — units to SI, plausibility and clipping (:class:`Channels`).

Every stage says what it guessed or repaired by appending a plain sentence to ``warnings``
and raises :class:`fullcar.RecordingError` for what the file cannot give.
"""

from .options import ReadOptions

__all__ = ["ReadOptions"]
