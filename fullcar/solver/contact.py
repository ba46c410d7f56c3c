"""Unilateral tyre contact, suspension stops and two-slope dampers: the pieces of the
piecewise-linear model.

A tyre pushes and never pulls (docs/model.md, "Tyre contact"). With F0 the static load of wheel i,

    F_tyre,i = max(0, s_i),   s_i = F0_i + k_t,i (z_r,i − z_u,i) + c_t,i (ż_r,i − ż_u,i),

and the equations of motion (deviations from static equilibrium) carry F_tyre,i − F0_i. Where
s_i > 0 the wheel is on the road and the seed's linear terms hold; where s_i ≤ 0 the wheel
flies: its equation loses the tyre terms and gains the constant force −F0_i. A suspension stop
(Vehicle ``k_stop_f``, ``k_stop_r``) engages beyond its travel: a spring k_stop in parallel
with the corner's spring, with the constant preload −k_stop·travel (bump) or +k_stop·travel
(rebound) on the deflection δ_i = z_u,i − z_s,i. A two-slope damper (Vehicle ``cf_rebound``,
``cr_rebound``; docs/model.md, "Dampers: compression and rebound") takes its rebound coefficient
while the suspension extends, v_i = δ̇_i < 0, its compression one otherwise.

Each of these sixteen conditions is a *guard*: a linear function of state, road and road rate,

    g_j = H_j x + J_j u + R_j u̇ + g0_j,

whose sign selects one linear system. Bit j of a contact *state* (an int) is set while guard j
is positive: bits 0–3 the tyres FL…RR on the road, bits 4–7 the bump stops engaged, bits 8–11
the rebound stops engaged, bits 12–15 the dampers on their rebound slope (guard −v_i, m/s).
:data:`ALL_ON_ROAD` (every tyre down, no stop, every damper on its compression slope) is the
seed's linear model. Guards of stops whose stiffness is zero, and of dampers whose two slopes
are equal, are disabled (never switch). A chunk carries only the kinds some car of it uses
(:func:`kinds_in_use`: e.g. 8 rows, the tyres and the dampers, for two-slope dampers without
stops); each row knows its guard (:attr:`Guards.index`), and the states keep this bit layout.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..model.equations import N_DOF, N_STATE, output_rows, state_space_full
from ..model.vehicle import Vehicle, vehicle_table

ContactModel = Literal["unilateral", "linear"]
CONTACT_MODELS: tuple[ContactModel, ...] = ("unilateral", "linear")
"""``"unilateral"``: a tyre that only pushes (the default); ``"linear"``: the seed's tyre,
which may pull a wheel down (kept exactly as the seed's model)."""

N_GUARDS = 16
TYRES, STOPS, DAMPERS = slice(0, 4), slice(4, 12), slice(12, 16)
"""The guards of each kind, by index."""
ALL_ON_ROAD = 0b1111
"""The contact state with every tyre on the road and no stop engaged."""


def _params(vehicles: Sequence[Vehicle]) -> dict[str, np.ndarray]:
    tab = vehicle_table(list(vehicles))
    return {
        "static": tab["static_wheel_loads"], "k_stop": tab["stop_stiffness"],
        "bump": tab["bump_travel"], "rebound": tab["rebound_travel"],
        "arm_x": tab["corner_x"], "arm_y": tab["corner_y"], "ct": tab["tyre_damping"],
        "two_slope": tab["damper_rebound"] != tab["damper_compression"],
        "minv": 1.0 / np.concatenate([np.stack([tab["ms"], tab["Ip"], tab["Ir"]], 1),
                                      tab["unsprung_masses"]], axis=1),
    }


@dataclass(frozen=True)
class Guards:
    """Guards of N scenarios: g = H x + J u + R u̇ + g0, one row each.

    h (N, G, 14), j and r (N, G, 4), g0 (N, G); ``enabled`` (N, G) False for the stops of
    an axle without stops and the dampers of an axle whose two slopes are equal; ``index``
    (G,) each row's guard, the bit it sets in a contact state (:func:`guards` gives all
    sixteen in order, index = 0 … 15; :meth:`select` fewer). Units: N for the tyre guards, m
    for the stop guards, m/s for the damper guards.
    """

    h: np.ndarray
    j: np.ndarray
    r: np.ndarray
    g0: np.ndarray
    enabled: np.ndarray
    index: np.ndarray

    def select(self, index: np.ndarray) -> Guards:
        """Rows ``index`` (guards in ascending order; copies), e.g. the tyres and the dampers
        alone for cars with two-slope dampers but no stops (:func:`kinds_in_use`)."""
        index = np.asarray(index, dtype=np.int64)
        return Guards(self.h[:, index], self.j[:, index], self.r[:, index],
                      self.g0[:, index], self.enabled[:, index], self.index[index])


def kinds_in_use(enabled: np.ndarray) -> np.ndarray:
    """The guards a chunk's runs need, given ``enabled`` (N, 16): the tyres always (their rows
    give the tyre loads even where their guards are off, the linear tyre), the stops where any
    car has them, the dampers where any has two slopes; ascending guard indices."""
    use = np.zeros(N_GUARDS, dtype=bool)
    use[TYRES] = True
    use[STOPS] = enabled[:, STOPS].any()
    use[DAMPERS] = enabled[:, DAMPERS].any()
    return np.flatnonzero(use)


def guards(vehicles: Sequence[Vehicle], kt: np.ndarray) -> Guards:
    """The guards of N scenarios with tyre stiffnesses ``kt`` (N, 4) N/m."""
    n = len(vehicles)
    p = _params(vehicles)
    h = np.zeros((n, N_GUARDS, N_STATE))
    j = np.zeros((n, N_GUARDS, 4))
    r = np.zeros((n, N_GUARDS, 4))
    g0 = np.zeros((n, N_GUARDS))
    w = np.arange(4)
    # Tyre i: s = F0 + k_t (z_r − z_u) + c_t (ż_r − ż_u), on the road while s > 0.
    h[:, w, 3 + w] = -kt
    h[:, w, N_DOF + 3 + w] = -p["ct"]
    j[:, w, w] = kt
    r[:, w, w] = p["ct"]
    g0[:, :4] = p["static"]
    # Deflection δ = z_u − (z_s + a θ + b φ); bump stop while δ − travel > 0, rebound stop
    # while −δ − travel > 0.
    delta = np.zeros((n, 4, N_STATE))
    delta[:, :, 0] = -1.0
    delta[:, :, 1] = -p["arm_x"]
    delta[:, :, 2] = -p["arm_y"]
    delta[:, w, 3 + w] = 1.0
    h[:, 4:8] = delta
    h[:, 8:12] = -delta
    g0[:, 4:8] = -p["bump"]
    g0[:, 8:12] = -p["rebound"]
    # Damper i extends (rebound slope) while −δ̇_i > 0: the deflection's row on the velocities.
    h[:, DAMPERS, N_DOF:] = -delta[:, :, :N_DOF]
    enabled = np.ones((n, N_GUARDS), dtype=bool)
    enabled[:, STOPS] = np.tile(p["k_stop"] > 0, 2)
    enabled[:, DAMPERS] = p["two_slope"]
    return Guards(h, j, r, g0, enabled, np.arange(N_GUARDS))


def state_bits(state: np.ndarray) -> np.ndarray:
    """(N,) contact states → (N, 16) booleans, guard j set."""
    return (np.asarray(state)[:, None] >> np.arange(N_GUARDS)) & 1 == 1


@dataclass(frozen=True)
class PieceSystem:
    """One contact state's linear system for N scenarios.

    ẋ = A x + B u + B_rate u̇ + f and y = C x + D u + D_rate u̇ + e; A (N, 14, 14),
    B, B_rate (N, 14, 4), f (N, 14), C (N, p, 14), D, D_rate (N, p, 4), e (N, p).
    """

    a: np.ndarray
    b: np.ndarray
    b_rate: np.ndarray
    f: np.ndarray
    c: np.ndarray
    d: np.ndarray
    d_rate: np.ndarray
    e: np.ndarray


def piece_system(vehicles: Sequence[Vehicle], kt: np.ndarray, state: np.ndarray,
                 names: Sequence[str]) -> PieceSystem:
    """The linear system of contact ``state`` (N,) ints for N scenarios, outputs ``names``."""
    bits = state_bits(state).astype(float)
    on, bump, rebound = bits[:, TYRES], bits[:, 4:8], bits[:, 8:12]
    extending = bits[:, DAMPERS]
    p = _params(vehicles)
    stop_k = p["k_stop"] * np.clip(bump + rebound, 0, 1)
    # Constant generalised forces (N, N·m): −F0 on a flying wheel; a stop's preload
    # ∓k_stop·travel acting on the deflection, i.e. along T_iᵀ = [1, a_i, b_i, −e_i].
    preload = p["k_stop"] * (rebound * p["rebound"] - bump * p["bump"])
    force = np.zeros((len(vehicles), N_DOF))
    force[:, 0] = preload.sum(1)
    force[:, 1] = (preload * p["arm_x"]).sum(1)
    force[:, 2] = (preload * p["arm_y"]).sum(1)
    force[:, 3:] = -preload - (1 - on) * p["static"]
    a, b, b_rate = state_space_full(vehicles, kt, on, stop_k, extending)
    minv = p["minv"]
    f = np.zeros((len(vehicles), N_STATE))
    f[:, N_DOF:] = force * minv
    c, d, d_rate, e = output_rows(vehicles, kt, names, on, stop_k, force, system=(a, b, b_rate),
                                  rebound=extending)
    return PieceSystem(a, b, b_rate, f, c, d, d_rate, e)
