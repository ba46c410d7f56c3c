"""The engine behind :func:`fullcar.simulate`: exact solutions of the linear and the
piecewise-linear (unilateral tyre, suspension stops) model, batched over scenarios.

* :mod:`.batch` — one chunk of scenarios through the solver: the linear solution with the
  guards' rows, then the piecewise correction;
* :mod:`.linear` — exact first-order-hold discretisation and the closed-form modal solution of
  the all-on-road system (the seed's linear model);
* :mod:`.piecewise` — the piecewise-linear solver: exact switches between contact states;
* :mod:`.contact` — the contact states' guards and systems (which tyre is on the road, which
  stop is engaged);
* :mod:`.systems` — each scenario's all-on-road system, cached across runs;
* :mod:`.pieces` — each contact state's one-step map, cached across runs;
* :mod:`.road_inputs` — the wheels' road inputs, cached across runs;
* ``_kernels/`` — the compiled (numba, ``nogil``) loops; private: called only from here.
"""
