"""Compiled loops of the solver (numba, ``nogil`` so chunks run on threads). Private: the
modules of :mod:`fullcar.solver` call them; tests call them directly.

* :mod:`.linear` — the linear solver's passes over memory (modal scan, direct terms);
* :mod:`.walk` — the piecewise-linear walk, one scenario at a time, sample by sample;
* :mod:`.instant` — one instant or one step: guard values, a crossing's location;
* :mod:`.bounds` — bounds that let the walk skip work;
* :mod:`.pieces` — a contact state's matrices and one-step map, built inside the walk.
"""
