"""One chunk of scenarios through the solver (:func:`simulate_chunk`): the linear solution
with the guards' rows, then the piecewise correction where a wheel leaves the road, a stop
engages or a two-slope damper switches. :func:`fullcar.simulation.simulate` runs the chunks."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..model.vehicle import CORNERS, vehicle_table
from .contact import kinds_in_use
from .linear import LinearTrajectory, simulate_lti
from .piecewise import PiecewiseRun
from .road_inputs import road_inputs_and_span
from .systems import CarSystems, car_systems

if TYPE_CHECKING:
    from ..simulation import Scenario


def simulate_chunk(chunk: list[Scenario], t: np.ndarray, fs: float, names: list[str],
                   keep_pieces: bool = False, last_road: dict | None = None,
                   systems: CarSystems | None = None
                   ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(n, len(names), T) outputs for a chunk of scenarios, and the contact statistics.
    ``last_road``: the run's memo of the previous chunk's road inputs
    (:func:`fullcar.solver.road_inputs.road_inputs_and_span`); ``systems``: the chunk's
    all-on-road systems where the caller built them (:func:`fullcar.solver.systems.build`,
    for these scenarios and ``names``), built here otherwise.

    The linear solution comes first (exact, :mod:`fullcar.solver.linear`); it carries the guards of
    :mod:`fullcar.solver.contact` (tyre loads; stop clearances where a car has stops) as extra rows,
    and :class:`fullcar.solver.piecewise.PiecewiseRun` corrects every scenario whose wheels leave
    the road or whose stops engage. A scenario that does neither keeps the linear result.
    """
    vehicles = [s.vehicle for s in chunk]
    kt = np.stack([s.tyre_stiffness for s in chunk])
    if systems is None:
        systems = car_systems(vehicles, kt, names, [s.name for s in chunk], keep=keep_pieces)
    a, b, b_rate = systems.a, systems.b, systems.b_rate
    c, d, d_rate = systems.c, systems.d, systems.d_rate
    table = vehicle_table(vehicles)
    lateral = table["wheel_y"]
    speed = np.array([s.speed for s in chunk])
    t_start = np.array([s.t_start for s in chunk])
    wheelbase = table["wheelbase"]
    lengths = [s.contact_length() for s in chunk]
    contact = None if all(x is None for x in lengths) else \
        np.stack([np.full(4, 1e-9) if x is None else x for x in lengths])
    u, span = road_inputs_and_span([s.road for s in chunk], lateral, speed, t_start, wheelbase,
                                   t, contact, last_road)
    g = systems.guards
    unilateral = np.array([s.contact == "unilateral" for s in chunk])
    g.enabled[:, :4] = unilateral[:, None]
    # Stop guards only where a car has stops, damper guards only where one has two slopes:
    # the rows carried through the linear run and the walk (4, 8, 12 or 16), each row's
    # guard index (its bit in a contact state) in g.index.
    g = g.select(kinds_in_use(g.enabled))
    c_all = np.concatenate([c, g.h], axis=1)
    d_all = np.concatenate([d, g.j], axis=1)
    r_all = np.concatenate([d_rate, np.zeros_like(g.j)], axis=1)
    trajectory = LinearTrajectory(len(chunk), a.shape[1])
    # The rows' linear tails are left to the piecewise run: the guards' filled only as far
    # as they matter, the outputs' where the walk does not write them whole (a walked
    # scenario's in the pass that adds its deviation's free response). So also where no
    # guard is enabled (linear tyres, no stops, no two-slope dampers): the tyre rows are
    # filled only as far as their minimum and pulls can change, not to the run's end for
    # tyre_load_stats to read (their free response to the end was ~0.1 ms a scenario of 10 s).
    y = simulate_lti(a, b, b_rate, c_all, d_all, r_all, u, fs, trajectory, tail_rows=0,
                     modes=(systems.lam, systems.vec, systems.vinv), span=span)
    n_out = len(names)
    piecewise = PiecewiseRun(y, n_out, names, c, g, trajectory, u, fs, vehicles, kt,
                             keep_pieces)
    piecewise.run()
    low, pulled, rises = piecewise.tyre_load_stats()   # (n, 4): N; samples, runs below 0
    stats = {"min_tyre_load": np.where(unilateral[:, None], np.maximum(low, 0.0), low),
             "airborne_s": piecewise.airborne, "lift_offs": piecewise.lift_offs,
             "stop_hits": piecewise.stop_hits}
    # The outputs take the road rate by central differences (as the linear model's do), the
    # contact logic the exact slope of each hold segment; where the two differ by a sample
    # around a sharp edge, a damped tyre's sampled load could dip below zero. It cannot.
    for j, name in enumerate(names):
        if name.startswith("tyre_force_") and unilateral.any():
            corner = CORNERS.index(name.rsplit("_", 1)[1])
            f0 = table["static_wheel_loads"][:, corner]
            floor = np.where(unilateral, -f0, -np.inf)[:, None]
            np.maximum(y[:, j], floor, out=y[:, j])
    linear = np.flatnonzero(~unilateral)
    if linear.size:      # a linear tyre's "airborne" time and lift-offs: it pulls
        stats["airborne_s"][linear] = pulled[linear] / fs
        stats["lift_offs"][linear] = rises[linear]
    return y[:, :n_out], stats
