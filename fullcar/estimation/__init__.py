"""The inverse problem: what a measured drive says about the tyres.

* :mod:`.estimate` — :func:`~fullcar.estimate_pressures`, pressures fitted to a recording;
* :mod:`.fit` — the least-squares problem behind it;
* :mod:`.uncertainty` — intervals of a fit whose residuals are not white;
* :mod:`.detectability` — how small a pressure drop a drive can reveal, before driving it.
"""
