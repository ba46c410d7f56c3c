"""The importer's stages, each a small function with a small typed result.

:func:`fullcar.read_recording` runs them in order (``fullcar/recordings/recording.py``,
``_run_stages``); each can be called and tested alone:

1. :mod:`.options` — :class:`ReadOptions`, every option validated before a byte is read
   (shared by the library, the recordings store and the dashboard's upload form);
2. :mod:`.source` — the bytes, bounded, and the decoded head (:class:`Source`); an .xlsx
   workbook or a zip of CSVs first unpacked to its accelerometer's table by :mod:`.archive`;
3. :mod:`.layout` — separator, decimal mark, where the table starts, the header (with a
   units row and a source row under it, repeated names made unique) and the preamble's
   metadata and stated rate (:class:`Layout`);
4. :mod:`.table` — the rows parsed into float columns (:class:`Table`);
5. :mod:`.timecolumn` — the clock and its unit (:class:`Samples`): epoch s/ms/µs/ns by
   magnitude and step, an elapsed-seconds column preferred, a GPS time of day hhmmss.ss,
   a coarse clock's rows spread over its ticks, a sample counter over a stated rate;
6. :mod:`.repair` — sentinels, missing markers and empty fields; then
   :func:`~fullcar.recordings.importer.timebase.uniform_time` puts the samples on a uniform
   grid, and :func:`~fullcar.recordings.importer.timebase.check_rate` says which analysis
   band a low rate cannot show;
7. :mod:`.vertical` — the vertical channel, only among the columns that are accelerations by
   name, unit or behaviour (else refused, the columns listed with what each is), or the
   projection on gravity (:class:`VerticalChoice`);
8. :mod:`.acceleration` — units to SI, plausibility (a static level above 1 g, said with
   the fix) and clipping (:class:`Channels`).

Every stage says what it guessed or repaired by appending a plain sentence to ``warnings``
and raises :class:`fullcar.RecordingError` for what the file cannot give.
"""

from .options import ReadOptions

__all__ = ["ReadOptions"]
