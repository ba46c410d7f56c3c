"""Measured drives: read them, keep them, find their bump crossings, hold them against the model.

* :mod:`.recording` — :class:`~fullcar.Recording` and :func:`~fullcar.read_recording`;
* ``importer/`` — the importer's numbered stages (bytes → layout → table → clock → vertical
  → SI units);
* :mod:`.store` — the recordings library (SQLite, originals kept byte for byte);
* :mod:`.entry_fields` — what an entry keeps besides its bytes: metadata, options, summary;
* :mod:`.cars` — the library's named cars (calibrated or loaded), with the recordings'
  trash and history;
* :mod:`.events` — bump crossings in a long recording;
* :mod:`.compare` — align a recording with a simulated signal; metrics.
"""
