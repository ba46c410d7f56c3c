"""The 7-DOF full-car model: M, C, K, the batched state space, output rows and modes.

Coordinates q = [z_s, θ, φ, z_u,FL, z_u,FR, z_u,RL, z_u,RR] (heave m, pitch rad nose up,
roll rad left up, wheel heights m), state x = [q, q̇] (14), input u = road heights under the
four contact patches (4). From docs/model.md:

    M q̈ + C q̇ + K q = K_r z_r + C_r ż_r
    K = Tᵀ diag(k) T + diag(0, 0, 0, k_t),  C = Tᵀ diag(c) T + diag(0, 0, 0, c_t)

with T (4×7) whose row i is [1, a_i, b_i, −e_i] (so T q = z_s,i − z_u,i), a = [l1, l1, −l2, −l2],
b = [wf/2, −wf/2, wr/2, −wr/2]. State space ẋ = A x + B u + B_rate u̇ with
A = [[0, I], [−M⁻¹K, −M⁻¹C]], B = [[0], [M⁻¹K_r]], B_rate = [[0], [M⁻¹C_r]] (zero unless the
tyres are damped). Everything carries a leading scenario axis N.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .vehicle import CORNERS, Vehicle, vehicle_table

N_DOF = 7
N_STATE = 14
N_INPUT = 4

@dataclass(frozen=True)
class SignalSpec:
    """One named output: ``kind`` selects its row of y = C x + D u + D_rate u̇ + e in
    :func:`output_rows`, ``corner`` (FL, FR, RL, RR or None) the wheel it belongs to."""

    name: str
    kind: str
    corner: str | None
    unit: str
    meaning: str


# (kind, unit, meaning, per corner): the registry below is built from these rows only.
_SIGNAL_KINDS: tuple[tuple[str, str, str, bool], ...] = (
    ("body_acc", "m/s²", "vertical acceleration of the body above the wheel (the seed's "
     "sensor is body_acc_FL)", True),
    ("heave_acc", "m/s²", "heave acceleration of the body's centre of gravity", False),
    ("pitch_acc", "rad/s²", "pitch acceleration of the body", False),
    ("roll_acc", "rad/s²", "roll acceleration of the body", False),
    ("heave", "m", "heave of the body's centre of gravity", False),
    ("pitch", "rad", "pitch angle of the body", False),
    ("roll", "rad", "roll angle of the body", False),
    ("body_disp", "m", "vertical displacement of the body above the wheel", True),
    ("susp_defl", "m", "suspension deflection z_u − z_s, positive in compression", True),
    ("tyre_force", "N", "dynamic tyre force k_t (z_r − z_u) + c_t (ż_r − ż_u), positive "
     "pushing the wheel up", True),
    ("wheel_acc", "m/s²", "vertical acceleration of the wheel", True),
    ("wheel_disp", "m", "vertical displacement of the wheel", True),
    ("tyre_defl", "m", "tyre deflection from static z_r − z_u, positive in compression "
     "(below −F0/k_t the wheel is off the road)", True),
    ("road", "m", "road height under the wheel", True),
)

SIGNAL_SPECS: dict[str, SignalSpec] = {
    spec.name: spec for kind, unit, meaning, per_corner in _SIGNAL_KINDS
    for spec in ([SignalSpec(f"{kind}_{c}", kind, c, unit, meaning) for c in CORNERS]
                 if per_corner else [SignalSpec(kind, kind, None, unit, meaning)])
}
"""The signal registry: every named output with its kind, wheel, unit and meaning."""

SIGNALS: tuple[str, ...] = tuple(SIGNAL_SPECS)
"""Every named output (see :data:`SIGNAL_SPECS` for units and meanings)."""

SIGNAL_UNITS: dict[str, str] = {name: spec.unit for name, spec in SIGNAL_SPECS.items()}
"""Unit of each named output."""


def _as_vehicles(vehicle: Vehicle | Sequence[Vehicle], n: int) -> list[Vehicle]:
    if isinstance(vehicle, Vehicle):
        return [vehicle] * n
    vehicles = list(vehicle)
    if len(vehicles) != n:
        raise InputError(f"got {len(vehicles)} vehicles for {n} tyre-stiffness rows")
    return vehicles


def _check_kt(kt: np.ndarray, name: str = "kt") -> tuple[np.ndarray, bool]:
    kt = np.asarray(kt, dtype=float)
    single = kt.ndim == 1
    kt2 = np.atleast_2d(kt)
    if kt2.ndim != 2 or kt2.shape[1] != 4:
        raise InputError(f"{name} must have shape (4,) or (N, 4) in N/m, got {kt.shape}")
    if not np.all(np.isfinite(kt2)) or np.any(kt2 <= 0):
        raise InputError(f"{name}: tyre stiffnesses must be finite and > 0 N/m")
    return kt2, single


def matrices(vehicle: Vehicle | Sequence[Vehicle], kt: np.ndarray,
             contact: np.ndarray | None = None, stop_stiffness: np.ndarray | None = None,
             rebound: np.ndarray | None = None
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Second-order matrices for N scenarios: M, C, K (N, 7, 7) and K_r, C_r (N, 7, 4).

    ``kt`` (N, 4) N/m are the four tyre stiffnesses; ``vehicle`` is one Vehicle or N.
    ``contact`` (N, 4) of 0/1 removes the tyre of a wheel that is off the road (its k_t and
    c_t terms, docs/model.md "Tyre contact"); ``stop_stiffness`` (N, 4) N/m adds an engaged
    suspension stop's stiffness in parallel with the corner's spring (the constant forces of
    both live in :mod:`fullcar.solver.contact`); ``rebound`` (N, 4) of 0/1 selects each
    corner's damper slope, 1 the rebound coefficient (``Vehicle.damper_rebound``, the damper
    extending), 0 the compression one. Defaults: every tyre on the road, no stop engaged, every
    damper on its compression slope (the seed's damper when it is symmetric).
    """
    kt2, _ = _check_kt(kt)
    ct_scale = np.ones_like(kt2) if contact is None else np.asarray(contact, dtype=float)
    kt2 = kt2 * ct_scale
    n = kt2.shape[0]
    tab = vehicle_table(_as_vehicles(vehicle, n))
    ms, ip, ir = tab["ms"], tab["Ip"], tab["Ir"]
    mu = tab["unsprung_masses"]
    l1, l2 = tab["l1"], tab["l2"]
    wf, wr = tab["wf"], tab["wr"]
    kf, kr, cf, cr = (tab[k] for k in ("kf", "kr", "cf", "cr"))
    ctf, ctr = tab["ctf"], tab["ctr"]

    a = np.stack([l1, l1, -l2, -l2], 1)
    arm = tab["roll_arm"]
    b = np.stack([wf * arm, -wf * arm, wr * arm, -wr * arm], 1)
    k = np.stack([kf, kf, kr, kr], 1)
    if stop_stiffness is not None:
        k = k + stop_stiffness
    c = np.stack([cf, cf, cr, cr], 1)
    if rebound is not None:
        rb = np.asarray(rebound, dtype=float)
        c = c * (1 - rb) + tab["damper_rebound"] * rb
    ct = np.stack([ctf, ctf, ctr, ctr], 1) * ct_scale

    tmat = np.zeros((n, 4, N_DOF))
    tmat[:, :, 0] = 1.0
    tmat[:, :, 1] = a
    tmat[:, :, 2] = b
    tmat[:, np.arange(4), 3 + np.arange(4)] = -1.0
    tt = np.swapaxes(tmat, 1, 2)
    wheel = 3 + np.arange(4)

    mass = np.zeros((n, N_DOF, N_DOF))
    mass[:, [0, 1, 2], [0, 1, 2]] = np.stack([ms, ip, ir], 1)
    mass[:, wheel, wheel] = mu
    stiff = tt @ (k[:, :, None] * tmat)
    stiff[:, wheel, wheel] += kt2
    damp = tt @ (c[:, :, None] * tmat)
    damp[:, wheel, wheel] += ct
    k_road = np.zeros((n, N_DOF, 4))
    k_road[:, wheel, np.arange(4)] = kt2
    c_road = np.zeros((n, N_DOF, 4))
    c_road[:, wheel, np.arange(4)] = ct
    return mass, damp, stiff, k_road, c_road


def state_space_full(vehicle: Vehicle | Sequence[Vehicle], kt: np.ndarray,
                     contact: np.ndarray | None = None,
                     stop_stiffness: np.ndarray | None = None,
                     rebound: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, B_rate) for N scenarios: (N, 14, 14), (N, 14, 4), (N, 14, 4).

    ``B_rate`` multiplies the road's vertical velocity ż_r and is zero for undamped tyres.
    ``contact``, ``stop_stiffness`` and ``rebound`` as in :func:`matrices`.
    """
    mass, damp, stiff, k_road, c_road = matrices(vehicle, kt, contact, stop_stiffness, rebound)
    n = mass.shape[0]
    minv = 1.0 / np.diagonal(mass, axis1=1, axis2=2)  # M is diagonal
    a_mat = np.zeros((n, N_STATE, N_STATE))
    a_mat[:, :N_DOF, N_DOF:] = np.eye(N_DOF)
    a_mat[:, N_DOF:, :N_DOF] = -minv[:, :, None] * stiff
    a_mat[:, N_DOF:, N_DOF:] = -minv[:, :, None] * damp
    b_mat = np.zeros((n, N_STATE, N_INPUT))
    b_mat[:, N_DOF:, :] = minv[:, :, None] * k_road
    b_rate = np.zeros((n, N_STATE, N_INPUT))
    b_rate[:, N_DOF:, :] = minv[:, :, None] * c_road
    return a_mat, b_mat, b_rate


def state_space(vehicle: Vehicle | Sequence[Vehicle], kt: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """State-space matrices (A, B) of the full car in docs/model.md's state and input order.

    Args:
        vehicle: one :class:`Vehicle`, or one per row of ``kt``.
        kt: tyre vertical stiffnesses [FL, FR, RL, RR] in N/m, shape (4,) or (N, 4).

    Returns:
        A (14, 14) and B (14, 4) for ``kt`` of shape (4,); (N, 14, 14) and (N, 14, 4) for
        (N, 4). With damped tyres (ctf, ctr > 0) the road rate also enters; see
        :func:`state_space_full`.

    Example:
        >>> import fullcar
        >>> a, b = fullcar.state_space(fullcar.Vehicle(), [182470.0] * 4)
        >>> a.shape, b.shape
        ((14, 14), (14, 4))
    """
    kt2, single = _check_kt(kt)
    a_mat, b_mat, _ = state_space_full(vehicle, kt2)
    return (a_mat[0], b_mat[0]) if single else (a_mat, b_mat)


def output_matrices(vehicle: Vehicle | Sequence[Vehicle], kt: np.ndarray,
                    names: Sequence[str], *, system: tuple[np.ndarray, ...] | None = None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows of y = C x + D u + D_rate u̇ for the named outputs (see :data:`SIGNALS`).

    Accelerations are rows of A and B: they have a direct feed-through of the road.

    Args:
        vehicle: one :class:`Vehicle`, or one per row of ``kt``.
        kt: tyre vertical stiffnesses [FL, FR, RL, RR] in N/m, shape (4,) or (N, 4).
        names: n_out output names from :data:`SIGNALS` (units in :data:`SIGNAL_UNITS`); an
            unknown name is an error naming it.
        system: (A, B, B_rate) of :func:`state_space_full` for the same cars and tyres, if
            the caller has it already.

    Returns:
        C (N, n_out, 14), D (N, n_out, 4), D_rate (N, n_out, 4), with N = 1 for ``kt`` of
        shape (4,): each output in its unit per unit state (m, rad, m/s, rad/s), per m of
        road height and per m/s of road rate.
    """
    c_out, d_out, r_out, _ = output_rows(vehicle, kt, names, system=system)
    return c_out, d_out, r_out


def output_rows(vehicle: Vehicle | Sequence[Vehicle], kt: np.ndarray, names: Sequence[str],
                contact: np.ndarray | None = None, stop_stiffness: np.ndarray | None = None,
                force: np.ndarray | None = None, system: tuple[np.ndarray, ...] | None = None,
                rebound: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Rows of y = C x + D u + D_rate u̇ + e for one contact state of the piecewise model.

    ``contact``, ``stop_stiffness``, ``rebound`` as in :func:`matrices`; ``force`` (N, 7) is
    the constant generalised force of that state (N, N·m): −F0 on a wheel off the road, a
    stop's preload. Returns C (N, n_out, 14), D, D_rate (N, n_out, 4) and e (N, n_out). A
    wheel off the road has the dynamic tyre force −F0 (its total load is zero). ``system``:
    that state's (A, B, B_rate) from :func:`state_space_full`, if the caller has it already.
    """
    unknown = [s for s in names if s not in SIGNALS]
    if unknown:
        raise InputError(f"unknown output signal(s) {', '.join(unknown)}; "
                         f"expected names from {', '.join(SIGNALS)}")
    kt2, _ = _check_kt(kt)
    n = kt2.shape[0]
    vs = _as_vehicles(vehicle, n)
    a_mat, b_mat, b_rate = system if system is not None else \
        state_space_full(vs, kt2, contact, stop_stiffness, rebound)
    on = np.ones((n, 4)) if contact is None else np.asarray(contact, dtype=float)
    kt_on = kt2 * on
    tab = vehicle_table(vs)
    static = tab["static_wheel_loads"]
    acc_f = np.zeros((n, N_DOF)) if force is None else \
        force / np.concatenate([np.stack([tab["ms"], tab["Ip"], tab["Ir"]], 1),
                                tab["unsprung_masses"]], axis=1)
    arm_x, arm_y = tab["corner_x"], tab["corner_y"]
    ct = tab["tyre_damping"] * on
    n_out = len(names)
    c_out = np.zeros((n, n_out, N_STATE))
    d_out = np.zeros((n, n_out, N_INPUT))
    r_out = np.zeros((n, n_out, N_INPUT))
    e_out = np.zeros((n, n_out))
    acc_x, acc_u, acc_r = a_mat[:, N_DOF:], b_mat[:, N_DOF:], b_rate[:, N_DOF:]
    for j, name in enumerate(names):
        spec = SIGNAL_SPECS[name]   # names are checked against the registry above
        kind = spec.kind
        i = CORNERS.index(spec.corner) if spec.corner is not None else -1
        if kind == "body_acc":
            w = np.stack([np.ones(n), arm_x[:, i], arm_y[:, i]], 1)[:, :, None]
            c_out[:, j] = (w * acc_x[:, :3]).sum(1)
            d_out[:, j] = (w * acc_u[:, :3]).sum(1)
            r_out[:, j] = (w * acc_r[:, :3]).sum(1)
            e_out[:, j] = (w[:, :, 0] * acc_f[:, :3]).sum(1)
        elif name in ("heave_acc", "pitch_acc", "roll_acc"):
            dof = ("heave_acc", "pitch_acc", "roll_acc").index(name)
            c_out[:, j], d_out[:, j], r_out[:, j] = acc_x[:, dof], acc_u[:, dof], acc_r[:, dof]
            e_out[:, j] = acc_f[:, dof]
        elif name in ("heave", "pitch", "roll"):
            c_out[:, j, ("heave", "pitch", "roll").index(name)] = 1.0
        elif kind == "body_disp":
            c_out[:, j, 0], c_out[:, j, 1], c_out[:, j, 2] = 1.0, arm_x[:, i], arm_y[:, i]
        elif kind == "susp_defl":
            c_out[:, j, 0], c_out[:, j, 1], c_out[:, j, 2] = -1.0, -arm_x[:, i], -arm_y[:, i]
            c_out[:, j, 3 + i] = 1.0
        elif kind == "tyre_force":
            c_out[:, j, 3 + i] = -kt_on[:, i]
            c_out[:, j, N_DOF + 3 + i] = -ct[:, i]
            d_out[:, j, i] = kt_on[:, i]
            r_out[:, j, i] = ct[:, i]
            e_out[:, j] = -(1 - on[:, i]) * static[:, i]
        elif kind == "wheel_acc":
            c_out[:, j], d_out[:, j], r_out[:, j] = (acc_x[:, 3 + i], acc_u[:, 3 + i],
                                                     acc_r[:, 3 + i])
            e_out[:, j] = acc_f[:, 3 + i]
        elif kind == "wheel_disp":
            c_out[:, j, 3 + i] = 1.0
        elif kind == "tyre_defl":
            c_out[:, j, 3 + i] = -1.0
            d_out[:, j, i] = 1.0
        elif kind == "road":
            d_out[:, j, i] = 1.0
    return c_out, d_out, r_out, e_out


# -- modal analysis ---------------------------------------------------------------------

@dataclass(frozen=True)
class Modes:
    """Natural modes of N scenarios, 7 each, ordered heave, pitch, roll, then the wheel hops.

    Attributes:
        names: (N, 7) mode names ("heave", "pitch", "roll", "wheel hop FL" … or, where the two
            wheels of an axle move together, "front hop, in phase" / "front hop, anti-phase"),
            from the undamped mode shapes.
        frequency_hz: undamped natural frequency (Hz), (N, 7): ω/2π from det(K − ω² M) = 0.
        damped_frequency_hz: Im λ / 2π (Hz) of the damped system's eigenvalue λ, (N, 7); 0 for
            an overdamped mode.
        damping_ratio: ζ = −Re λ / |λ|, (N, 7).
        pole_frequency_hz: |λ| / 2π (Hz), (N, 7). Equal to the undamped frequency only for
            proportional damping; Table 1's dampers are not, so they differ by up to 25 %.
        participation: (N, 7, 7) share of each coordinate (heave, pitch, roll, z_u FL…RR) in each
            undamped mode's kinetic energy, rows summing to 1.
        shapes: (N, 7, 7) undamped mode shapes, one column per mode (coordinates as in q).
    """

    names: tuple[tuple[str, ...], ...]
    frequency_hz: np.ndarray
    damped_frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    participation: np.ndarray
    pole_frequency_hz: np.ndarray | None = None
    shapes: np.ndarray | None = None

    def table(self, scenario: int = 0) -> list[dict[str, float | str]]:
        """One scenario's modes as rows {mode, frequency_hz (undamped), damped_frequency_hz,
        damping_ratio, pole_frequency_hz}."""
        pole = self.pole_frequency_hz if self.pole_frequency_hz is not None \
            else self.frequency_hz
        return [{"mode": self.names[scenario][j],
                 "frequency_hz": float(self.frequency_hz[scenario, j]),
                 "damped_frequency_hz": float(self.damped_frequency_hz[scenario, j]),
                 "damping_ratio": float(self.damping_ratio[scenario, j]),
                 "pole_frequency_hz": float(pole[scenario, j])}
                for j in range(N_DOF)]


def _mode_pairs(lam: np.ndarray, energy: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pick 7 modes from 14 eigenvalues: each complex pair once; real eigenvalues (overdamped)
    paired by dominant coordinate. Returns (|λ|, ζ, Im λ) (7,) and the energy shares (7, 7)."""
    cplx = np.flatnonzero(lam.imag > 0)
    omega = list(np.abs(lam[cplx]))
    zeta = list(-lam[cplx].real / np.abs(lam[cplx]))
    damped = list(lam[cplx].imag)
    shares = [energy[j] for j in cplx]
    real = [j for j in np.flatnonzero(lam.imag == 0)]
    real.sort(key=lambda j: int(np.argmax(energy[j])))
    while len(real) >= 2:
        j1, j2 = real.pop(0), real.pop(0)
        l1, l2 = lam[j1].real, lam[j2].real
        w = np.sqrt(l1 * l2) if l1 * l2 > 0 else abs(l1) + abs(l2)
        omega.append(w)
        zeta.append(-(l1 + l2) / (2 * w))
        damped.append(0.0)
        shares.append(0.5 * (energy[j1] + energy[j2]))
    while len(omega) < N_DOF:  # an unpaired real root (degenerate): report it as is
        j = real.pop(0)
        omega.append(abs(lam[j].real))
        zeta.append(1.0)
        damped.append(0.0)
        shares.append(energy[j])
    return (np.array(omega[:N_DOF]), np.array(zeta[:N_DOF]), np.array(damped[:N_DOF]),
            np.array(shares[:N_DOF]))


def _name_modes(shares: np.ndarray, vectors: np.ndarray | None) -> tuple[list[int], list[str]]:
    """Order and name 7 modes from their energy shares (7 modes × 7 coordinates); ``vectors``
    (7 modes × 7 coordinates) decide in phase / anti-phase where an axle's wheels share one."""
    body = shares[:, :3].sum(1)
    body_modes = list(np.argsort(-body)[:3])
    # The three body modes matched to heave, pitch and roll so that their shares there sum
    # highest: the assignment problem, solved over its 3! orders (not scipy.optimize, whose
    # import costs every start ~0.3 s).
    cost = shares[body_modes][:, :3]
    best = max(itertools.permutations(range(3)),
               key=lambda cols: sum(cost[r, c] for r, c in enumerate(cols)))
    order = [0] * 3
    for r, c in enumerate(best):
        order[c] = body_modes[r]
    names = ["heave", "pitch", "roll"]
    wheel_modes = [j for j in range(N_DOF) if j not in order]
    # Front modes first, then by dominant wheel.
    wheel_modes.sort(key=lambda j: (shares[j, 5:].sum() > shares[j, 3:5].sum(),
                                    int(np.argmax(shares[j, 3:]))))
    for j in wheel_modes:
        w = shares[j, 3:]
        front = w[:2].sum() >= w[2:].sum()
        pair = w[:2] if front else w[2:]
        axle = "front" if front else "rear"
        if pair.max() >= 0.8 * pair.sum():
            corner = CORNERS[(0 if front else 2) + int(np.argmax(pair))]
            names.append(f"wheel hop {corner}")
        else:
            phase = "in phase"
            if vectors is not None:
                i0 = 3 if front else 5
                phase = "in phase" if (vectors[j, i0] * np.conj(vectors[j, i0 + 1])).real > 0 \
                    else "anti-phase"
            names.append(f"{axle} hop, {phase}")
        order.append(j)
    return order, names


def _undamped_modes(mass: np.ndarray, stiff: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """det(K − ω² M) = 0 for diagonal M: the symmetric problem M^-½ K M^-½ ψ = ω² ψ, φ = M^-½ ψ.
    Returns ω (N, 7) rad/s ascending, shapes φ (N, 7, 7) (columns) and energy shares
    (N, 7 modes, 7 coordinates)."""
    mdiag = np.diagonal(mass, axis1=1, axis2=2)
    scale = 1.0 / np.sqrt(mdiag)
    w2, psi = np.linalg.eigh(scale[:, :, None] * stiff * scale[:, None, :])
    phi = scale[:, :, None] * psi
    energy = mdiag[:, :, None] * phi ** 2
    shares = np.swapaxes(energy / energy.sum(1, keepdims=True), 1, 2)
    return np.sqrt(np.clip(w2, 0.0, None)), phi, shares


def modes(vehicle: Vehicle | Sequence[Vehicle], kt: np.ndarray) -> Modes:
    """Natural frequencies, damping ratios and names of the 7 modes, for any tyre stiffnesses.

    The undamped natural frequencies and mode shapes come from det(K − ω² M) = 0; each mode
    is named by the coordinate carrying most of its kinetic energy (M_jj φ_j²), the three body
    modes matched to heave, pitch and roll by an assignment, so each name appears once. The
    damped eigenvalues λ of A (named the same way from their own shapes, then matched by name)
    give Im λ/2π, ζ = −Re λ/|λ| and |λ|/2π.

    Args:
        vehicle: one :class:`Vehicle`, or one per row of ``kt``.
        kt: tyre vertical stiffnesses [FL, FR, RL, RR] in N/m, shape (4,) or (N, 4).

    Returns:
        :class:`Modes` of N scenarios (N = 1 for ``kt`` of shape (4,)), 7 modes each.
    """
    kt2, _ = _check_kt(kt)
    a_mat, _, _ = state_space_full(vehicle, kt2)
    mass, _, stiff, _, _ = matrices(vehicle, kt2)
    omega_u, phi, shares_u = _undamped_modes(mass, stiff)
    lam, vec = np.linalg.eig(a_mat)
    mdiag = np.diagonal(mass, axis1=1, axis2=2)
    disp = vec[:, :N_DOF, :]  # (N, 7 coords, 14 modes)
    energy = mdiag[:, :, None] * np.abs(disp) ** 2
    energy = np.swapaxes(energy / energy.sum(1, keepdims=True), 1, 2)  # (N, 14, 7)
    n = kt2.shape[0]
    freq = np.zeros((n, N_DOF))
    pole = np.zeros((n, N_DOF))
    damped = np.zeros((n, N_DOF))
    zeta = np.zeros((n, N_DOF))
    part = np.zeros((n, N_DOF, N_DOF))
    shapes = np.zeros((n, N_DOF, N_DOF))
    names = []
    for s in range(n):  # bookkeeping per scenario; not a hot path
        order_u, names_u = _name_modes(shares_u[s], phi[s].T)
        freq[s] = omega_u[s, order_u] / (2 * np.pi)
        part[s] = shares_u[s, order_u]
        shapes[s] = phi[s][:, order_u]
        names.append(tuple(names_u))
        w_abs, z, w_d, sh = _mode_pairs(lam[s], energy[s])
        cplx = np.flatnonzero(lam[s].imag > 0)
        vecs = disp[s][:, cplx].T if cplx.size == N_DOF else None
        order_d, names_d = _name_modes(sh, vecs)
        # Match the damped modes to the undamped ones by name, else by position.
        by_name = {nm: j for nm, j in zip(names_d, order_d)}
        picks = [by_name.get(nm, order_d[k]) for k, nm in enumerate(names_u)]
        if len(set(picks)) < N_DOF:
            picks = order_d
        pole[s], zeta[s], damped[s] = w_abs[picks] / (2 * np.pi), z[picks], \
            w_d[picks] / (2 * np.pi)
    return Modes(tuple(names), freq, damped, zeta, part, pole, shapes)
