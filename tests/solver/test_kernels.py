"""The solver's compiled kernels (fullcar/solver/_kernels/) called directly, on small systems
whose answers are known in closed form: the exact step of a defective system, a switch
located inside a sample step, guards that cross together, and the guard rows' deferred tail;
a contact state's one-step maps against one matrix exponential; the tyre loads' statistics
against numpy.
The end-to-end checks against independent integrators are in tests/solver/test_contact.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from fullcar.solver._kernels.bounds import SAFE_BLOCK, fill_guard_tail, tyre_load_stats
from fullcar.solver._kernels.coast import COAST_BLOCK, MAX_BLOCK, build_modes, coast
from fullcar.solver._kernels.instant import hermite_root, locate, propagate, state_terms
from fullcar.solver._kernels.pieces import series_terms, spectral_bound, step_maps

N_STATE = 14   # the model's state size: the kernels are compiled for it
G = 9.81


def _pool(a: np.ndarray, b: np.ndarray | None = None, f: np.ndarray | None = None) -> tuple:
    """A pool of one contact state (slot 0) holding the system ẋ = A x + B u + f, in the
    kernels' layout (Φ, P0, P1, q, A, B, B_rate, f, C, D, D_rate, e, bound)."""
    n = a.shape[0]
    b = np.zeros((n, 4)) if b is None else b
    f = np.zeros(n) if f is None else f
    one = lambda arr: np.ascontiguousarray(arr[None], dtype=float)   # noqa: E731
    return (one(np.eye(n)), one(np.zeros((n, 4))), one(np.zeros((n, 4))), one(np.zeros(n)),
            one(a), one(b), one(np.zeros((n, 4))), one(f), one(np.zeros((1, n))),
            one(np.zeros((1, 4))), one(np.zeros((1, 4))), one(np.zeros(1)),
            np.array([spectral_bound(a)]))


def _falling_wheel() -> tuple[np.ndarray, np.ndarray]:
    """A wheel in free flight, x = [height z, velocity v, 0 …]: ż = v, v̇ = −g (A nilpotent,
    so defective: no eigenvector basis)."""
    a = np.zeros((N_STATE, N_STATE))
    a[0, 1] = 1.0
    f = np.zeros(N_STATE)
    f[1] = -G
    return a, f


def _guards(h_rows: list[np.ndarray], tol: float = 1e-12) -> tuple:
    """Guards g_j = H_j x (no road terms, no offset), one scenario, in the kernels' layout
    (row j guard j, state bit 1 << j)."""
    n_g = len(h_rows)
    h = np.ascontiguousarray(np.stack(h_rows)[None])
    zeros = np.zeros((1, n_g, 4))
    return (h, zeros, zeros.copy(), np.zeros((1, n_g)), np.ones((1, n_g), dtype=bool),
            np.full((1, n_g), tol), np.left_shift(1, np.arange(n_g, dtype=np.int64)))


def test_propagate_is_the_exact_step_of_a_defective_system_with_a_ramp_input():
    # ẋ = A x + B (u0 + ρ t) + f against the matrix exponential of the augmented system
    # [x, u, 1]' (independent of the kernel's Taylor series and sub-steps).
    rng = np.random.default_rng(1)
    a, f = _falling_wheel()
    a[2:6, 2:6] = rng.normal(scale=30.0, size=(4, 4))   # a stiff, non-normal block beside it
    b = rng.normal(size=(N_STATE, 4))
    x0, u0, rho = rng.normal(size=N_STATE), rng.normal(size=4), rng.normal(size=4)
    dt = 0.004
    out = np.empty(N_STATE)
    propagate(_pool(a, b, f), 0, x0, u0, rho, dt, out)
    n = N_STATE
    aug = np.zeros((n + 5, n + 5))
    aug[:n, :n], aug[:n, n:n + 4], aug[:n, n + 4] = a, b, f
    aug[n:n + 4, n + 4] = rho          # u̇ = ρ
    exact = expm(aug * dt) @ np.concatenate([x0, u0, [1.0]])
    np.testing.assert_allclose(out, exact[:n], rtol=1e-11, atol=1e-12)


def test_hermite_root_finds_the_zero_of_a_cubic_inside_the_bracket():
    # g(t) = (t − 0.3)(t + 1)(t − 2) on [0, 1]: values and slopes at the ends define it exactly.
    def g(t):
        return (t - 0.3) * (t + 1) * (t - 2)

    def dg(t):
        return (t + 1) * (t - 2) + (t - 0.3) * (t - 2) + (t - 0.3) * (t + 1)
    assert hermite_root(g(0.0), g(1.0), dg(0.0), dg(1.0), 1.0) == pytest.approx(0.3, abs=1e-12)
    # A straight line: the chord's root, at once.
    assert hermite_root(2.0, -6.0, -16.0, -16.0, 0.5) == pytest.approx(0.125, abs=1e-14)


def _step_across_the_road(z0: float, h: float, guards: tuple) -> tuple[float, int, np.ndarray]:
    a, f = _falling_wheel()
    pool = _pool(a, f=f)
    x0 = np.zeros(N_STATE)
    x0[0] = z0
    x1 = np.empty(N_STATE)
    zero = np.zeros(4)
    propagate(pool, 0, x0, zero, zero, h, x1)
    n_g = guards[0].shape[1]
    g1 = guards[0][0] @ x1
    state = (1 << n_g) - 1   # every guard set: each wheel on the road
    theta, flips = locate(guards, pool, 0, 0, state, h, x0, zero, zero, 0.0, x1, g1, zero)
    return theta, flips, x1


def test_a_switch_inside_a_sample_step_is_located_in_continuous_time():
    # Dropped from 1 m, the wheel reaches the road at √(2/g) = 0.4515 s, inside a 0.5 s step.
    height = np.zeros(N_STATE)
    height[0] = 1.0
    theta, flips, x_star = _step_across_the_road(1.0, 0.5, _guards([height]))
    assert theta == pytest.approx(math.sqrt(2 / G), abs=1e-9)
    assert flips == 0b1
    assert x_star[0] == pytest.approx(0.0, abs=1e-9)              # x(θ*) is on the guard
    assert x_star[1] == pytest.approx(-G * math.sqrt(2 / G), rel=1e-9)


def test_guards_that_cross_together_switch_together_and_a_later_one_waits():
    # Guards 0 and 1 cross at the same instant (z and 2z); guard 2 (z + 0.05 m) 11 ms later.
    z = np.zeros(N_STATE)
    z[0] = 1.0
    later = _guards([z, 2 * z, z])
    later = (*later[:3], np.array([[0.0, 0.0, 0.05]]), *later[4:])
    theta, flips, _ = _step_across_the_road(1.0, 0.5, later)
    assert theta == pytest.approx(math.sqrt(2 / G), abs=1e-9)
    assert flips == 0b011


def test_the_guard_rows_deferred_tail_stops_where_no_guard_can_switch():
    # One tyre whose load deviation decays as a single real mode after the road's last
    # change: guard row = fixed + c·start·d^l at sample k_last + 1 + l. The rows are filled
    # only up to the first block start l0 (on the SAFE_BLOCK grid) where the bound
    # B(l0) = |c·start|·d^l0 is below the room the load has above its smallest value so far.
    n_t, k_last, d, size = 1000, 9, 0.9, 500.0
    g0, low_dev = 1000.0, -200.0          # static load (N); the load's deviation so far
    y = np.zeros((1, 1, n_t))
    y[0, 0, :k_last + 2] = low_dev
    u = np.zeros((1, 4, n_t))
    gd = _guards([np.zeros(N_STATE)], tol=1e-6)
    gd = (*gd[:3], np.array([[g0]]), *gd[4:])
    cg = np.full((1, 1, 1), -size, dtype=complex)
    start = np.ones((1, 1), dtype=complex)
    poles = np.full((1, 1), d, dtype=complex)
    fixed = np.zeros((1, 1))
    margin = np.zeros((1, 1))
    length = fill_guard_tail(y, 0, u, 1000.0, gd, k_last, cg, start, poles, fixed, margin)
    room = fixed[0, 0] + g0 - (g0 + low_dev)                        # 200 N
    l0 = next(lag for lag in range(1, n_t, SAFE_BLOCK) if size * d ** lag < room)
    assert length == l0 - 1 == SAFE_BLOCK
    k_tail = k_last + 2
    q = np.arange(length)
    np.testing.assert_allclose(y[0, 0, k_tail:k_tail + length], -size * d ** (q + 1),
                               rtol=1e-12)
    assert not y[0, 0, k_tail + length:].any()                      # the rest left unfilled
    assert margin[0, 0] == pytest.approx(g0 + 1e-6 - size * d ** (length + 1), rel=1e-12)


def _coasting(x0: np.ndarray, state: int, n_t: int = 1000, fs: float = 1000.0):
    """A state whose modes are its coordinates (A diagonal, rates −3, −10, −20, … 1/s), one
    guard g = x₀ + x₁ (also the one output), coasted from x0 at sample 0
    (fullcar.solver._kernels.coast)."""
    rates = -np.array([3.0, 10.0, *(20.0 * np.arange(1, N_STATE - 1))])
    a = np.diag(rates)
    row = np.zeros(N_STATE)
    row[:2] = 1.0
    pool = list(_pool(a))
    pool[8] = np.ascontiguousarray(row[None, None])            # C: the output is g too
    gd = _guards([row])
    modal = (np.zeros(1, dtype=np.int64), np.empty((1, N_STATE), complex),
             np.empty((1, N_STATE, N_STATE), complex), np.empty((1, N_STATE, N_STATE), complex),
             np.empty((1, N_STATE)), np.empty((1, 2, N_STATE), complex), np.empty((1, 2)))
    assert build_modes(tuple(pool), 0, gd, 0, 1, np.zeros(4), 1.0 / fs, modal) == 1
    y = np.zeros((1, 2, n_t))
    x = x0.astype(float).copy()
    reached, _ = coast(y, 1, np.zeros((1, 4, n_t)), fs, gd, modal, 0, 0, state, x, 0)
    t = np.arange(n_t) / fs
    exact = x0[0] * np.exp(rates[0] * t) + x0[1] * np.exp(rates[1] * t)
    return reached, y[0, 0], exact, x, x0 * np.exp(rates * reached / fs)



def _numpy_tyre_load_stats(y, n_out, u, h, gr, damped, g0, valid_until):
    """The tyre loads' statistics as numpy takes them (the solver's way before the kernel):
    the (N, 4, L) loads, their road rate by np.gradient, +inf past each valid_until."""
    length = int(valid_until.max())
    load = y[:, n_out:n_out + 4, :length] + g0[:, :4, None]
    if damped and u.shape[2] > 1:
        rate = np.gradient(u[:, :, :min(length + 1, u.shape[2])], h, axis=2)
        load += np.einsum("nii->ni", gr[:, :4])[:, :, None] * rate[:, :, :length]
    load[np.arange(length)[None, None, :] >= valid_until[:, None, None]
         + np.zeros((1, 4, 1), dtype=np.int64)] = np.inf
    pulls = load < 0
    return (load.min(axis=2), pulls.sum(axis=2),
            (pulls[:, :, 1:] & ~pulls[:, :, :-1]).sum(axis=2) + pulls[:, :, 0])


@pytest.mark.parametrize("n_t", [1, 2, 3, 50])
@pytest.mark.parametrize("damped", [False, True])
def test_tyre_load_stats_are_numpys_to_the_bit_up_to_each_valid_length(n_t, damped):
    # Loads that cross zero often; past each scenario's valid length the rows hold far lower
    # values, which must not count. Valid lengths at both ends of the run and between, and
    # the run's last sample (one-sided road rate) inside and outside them.
    rng = np.random.default_rng(n_t)
    n, n_out = 7, 2
    valid = np.minimum(np.array([1, 2, n_t - 1, n_t, n_t, max(n_t // 2, 1), 3]), n_t)
    valid = np.maximum(valid, 1).astype(np.int64)
    y = rng.uniform(-400.0, 400.0, (n, n_out + 6, n_t))
    for s in range(n):
        y[s, :, valid[s]:] = -1e6
    u = rng.uniform(-0.05, 0.05, (n, 4, n_t))
    gr = np.zeros((n, 6, 4))
    gr[:, np.arange(4), np.arange(4)] = rng.uniform(0.0, 300.0, (n, 4)) if damped else 0.0
    g0 = rng.uniform(100.0, 300.0, (n, 6))
    low, pulled, rises = np.empty((n, 4)), np.empty((n, 4), np.int64), np.empty((n, 4), np.int64)
    tyre_load_stats(y, n_out, u, 1e-3, gr, damped, g0, valid, low, pulled, rises)
    want = _numpy_tyre_load_stats(y, n_out, u, 1e-3, gr, damped, g0, valid)
    np.testing.assert_array_equal(low, want[0])
    np.testing.assert_array_equal(pulled, want[1])
    np.testing.assert_array_equal(rises, want[2])
    assert (pulled > 0).any() and (low > -1e5).all()


def test_a_coast_keeps_a_velocity_that_decays_to_zero_from_one_side_to_the_end():
    # g = e^{−3t} − 0.5 e^{−10t} > 0 for all t, tending to zero: no bound on |g| clears it, the
    # coast's interval bound (a real mode keeps its sign) does, to the run's end.
    x0 = np.zeros(N_STATE)
    x0[:2] = 1.0, -0.5
    reached, out, exact, x, x_exact = _coasting(x0, state=1)
    assert reached == out.size - 1
    np.testing.assert_allclose(out[1:], exact[1:], rtol=0, atol=1e-13)
    np.testing.assert_allclose(x, x_exact, rtol=0, atol=1e-13)


def test_a_coast_stops_before_the_block_where_the_guard_changes_sign():
    # g = e^{−3t} − 2 e^{−10t} < 0 until t* = ln 2 / 7 (sample 99.02 at 1 kHz): a state on the
    # guard's negative side may coast only up to a sample before t*, and every sample it wrote
    # is the exact solution. Its bounds are tight enough to get within a few blocks of t*.
    x0 = np.zeros(N_STATE)
    x0[:2] = 1.0, -2.0
    reached, out, exact, x, x_exact = _coasting(x0, state=0)
    crossing = math.log(2.0) / 7.0 * 1000.0
    assert 50 <= reached < crossing
    np.testing.assert_allclose(out[1:reached + 1], exact[1:reached + 1], rtol=0, atol=1e-13)
    assert not out[reached + 1:].any()                 # nothing written past it
    np.testing.assert_allclose(x, x_exact, rtol=0, atol=1e-13)


def _block_starts(k0: int, n_t: int) -> list[int]:
    """The samples a coast's certified blocks start at (COAST_BLOCK, doubling to MAX_BLOCK)."""
    starts, kb, block = [], k0, COAST_BLOCK
    while kb < n_t - 1:
        starts.append(kb)
        kb += min(block, n_t - 1 - kb)
        block = min(2 * block, MAX_BLOCK)
    return starts


@pytest.mark.parametrize("dips", [((0, 200.0), (200, 200.0)), ((0, 200.0), None),
                                  ((0, 100.0), (200, 200.0)), ((150, 100.0), (3, 150.0))])
def test_a_coast_stops_the_tyre_rows_where_each_load_stays_above_its_minimum_so_far(dips):
    # Two tyres (static load 1000 N) whose load deviations, 100 e^{−3t} − 50 e^{−10t} and
    # 100 e^{−3t} − 20 e^{−10t}, stay positive from the coast's start (sample 200) on; before
    # it each load was 1000 N but for one dip (sample, depth) or none. The tyre rows stop at
    # the first block start kb where, for both tyres, the bound from below
    # 1000 − Σ_m |a_m(kb)| |d_m| (the coordinates are the modes) is above the smallest load
    # over samples 0 … kb — a full scan here, whatever the coast scans (it stops early).
    n_t, k0, fs, g0 = 1000, 200, 1000.0, 1000.0
    rates = -np.array([3.0, 10.0, *(20.0 * np.arange(1, N_STATE - 1))])
    rows = np.zeros((2, N_STATE))
    rows[0, :2], rows[1, :2] = (100.0, 100.0), (100.0, 40.0)
    pool = list(_pool(np.diag(rates)))
    pool[8] = np.ascontiguousarray(rows[:1][None])             # C: tyre 0's row
    gd = _guards(list(rows), tol=1e-9)
    gd = (*gd[:3], np.full((1, 2), g0), *gd[4:])
    modal = (np.zeros(1, dtype=np.int64), np.empty((1, N_STATE), complex),
             np.empty((1, N_STATE, N_STATE), complex), np.empty((1, N_STATE, N_STATE), complex),
             np.empty((1, N_STATE)), np.empty((1, 3, N_STATE), complex), np.empty((1, 3)))
    assert build_modes(tuple(pool), 0, gd, 0, 1, np.zeros(4), 1.0 / fs, modal) == 1
    y = np.zeros((1, 3, n_t))
    for g, dip in enumerate(dips):
        if dip is not None:
            y[0, 1 + g, dip[0]] = -dip[1]
    history = y[0, 1:, :k0 + 1].copy()
    x0 = np.zeros(N_STATE)
    x0[:2] = 1.0, -0.5
    reached, valid = coast(y, 1, np.zeros((1, 4, n_t)), fs, gd, modal, 0, 0, 0b11, x0.copy(),
                           k0)
    assert reached == n_t - 1
    lag = (np.arange(n_t) - k0) / fs
    exact = rows @ (x0[:, None] * np.exp(rates[:, None] * lag[None, :]))     # (2, n_t)
    loads = g0 + np.concatenate([history, exact[:, k0 + 1:]], axis=1)
    expected = n_t
    for kb in _block_starts(k0, n_t):
        z_abs = np.abs(x0) * np.exp(rates * (kb - k0) / fs)
        future = g0 - np.abs(rows) @ (z_abs * np.exp(rates / fs))
        if np.all(future > np.maximum(loads[:, :kb + 1].min(axis=1), 0.0)):
            expected = kb + 1
            break
    assert valid == expected
    np.testing.assert_allclose(y[0, 1:, k0 + 1:valid], exact[:, k0 + 1:valid], rtol=0,
                               atol=1e-10)
    assert not y[0, 1:, valid:].any()                  # past it the tyre rows are left
    np.testing.assert_allclose(y[0, 0, k0 + 1:], exact[0, k0 + 1:], rtol=0, atol=1e-10)


def _step_maps_reference(a: np.ndarray, dt: float) -> tuple[np.ndarray, ...]:
    """Φ, G1, G2 from one matrix exponential of [[A, I, 0], [0, 0, I], [0, 0, 0]] dt, whose
    top row of blocks is e^{A dt}, ∫₀^dt e^{Aσ} dσ, ∫₀^dt e^{Aσ} (dt − σ) dσ (independent of
    the kernel's series, its term count and its squarings)."""
    n = a.shape[0]
    m = np.zeros((3 * n, 3 * n))
    m[:n, :n], m[:n, n:2 * n], m[n:2 * n, 2 * n:] = a, np.eye(n), np.eye(n)
    e = expm(m * dt)
    return e[:n, :n], e[:n, n:2 * n], e[:n, 2 * n:]


def _car_systems() -> list[np.ndarray]:
    """A of the seed's car in three contact states: every tyre down; the front tyres in the
    air (the body pivoting on the rear axle); a front bump stop engaged (k_stop = 1e8 N/m,
    so stiff that the series takes 3 squarings at 1 kHz; the others none)."""
    import fullcar
    from fullcar.solver.contact import ALL_ON_ROAD, piece_system

    vehicle = fullcar.Vehicle(k_stop_f=1e8)
    kt = fullcar.Scenario().tyre_stiffness[None]
    states = [ALL_ON_ROAD, ALL_ON_ROAD & ~0b0011, ALL_ON_ROAD | (1 << 4)]
    return [piece_system([vehicle], kt, np.array([st]), ["body_acc_FL"]).a[0] for st in states]


@pytest.mark.parametrize("which", [0, 1, 2])
def test_step_maps_match_the_matrix_exponential(which):
    # Φ to a few units of rounding of its largest entry, G1 and G2 likewise, each block
    # row by row in the scale that makes the second-order system's powers bounded (rows of
    # positions × √‖K̃‖ beside rows of velocities): the series' truncation and its
    # Paterson–Stockmeyer sum leave nothing above rounding.
    a = _car_systems()[which]
    dt = 1e-3
    got = step_maps(a, dt)
    ref = _step_maps_reference(a, dt)
    scale = np.ones(N_STATE)
    scale[:N_STATE // 2] = math.sqrt(np.abs(a[N_STATE // 2:, :N_STATE // 2]).sum(1).max())
    for g, r, unit in zip(got, ref, (1.0, dt, dt * dt / 2)):
        d = scale[:, None] * r / scale[None, :]
        err = np.abs(scale[:, None] * (g - r) / scale[None, :]).max() / np.abs(d).max()
        assert err < 2e-15, err
        assert np.abs(d).max() > 0.1 * unit


def test_step_maps_of_a_defective_system_are_the_exact_polynomials():
    # A nilpotent (a falling wheel): Φ = I + A dt, G1 = I dt + A dt²/2, G2 = I dt²/2 + A dt³/6.
    a, _ = _falling_wheel()
    dt = 0.004
    phi, g1, g2 = step_maps(a, dt)
    eye = np.eye(N_STATE)
    np.testing.assert_allclose(phi, eye + a * dt, rtol=0, atol=1e-16)
    np.testing.assert_allclose(g1, eye * dt + a * dt ** 2 / 2, rtol=0, atol=1e-19)
    np.testing.assert_allclose(g2, eye * dt ** 2 / 2 + a * dt ** 3 / 6, rtol=0, atol=1e-22)


def test_series_term_counts_leave_the_first_omitted_term_below_rounding():
    # The closed-form rules, checked term by term: the first omitted term is ≤ 2⁻⁵⁶ / 1.1
    # of the series' scale and the one before it is not (the count is the smallest).
    for theta in (0.5, 0.31, 0.155, 0.05, 1e-3):
        k = series_terms(theta)
        assert 2 * theta ** (k + 1) / math.factorial(k + 3) <= 2.0 ** -56 / 1.1
        assert k == 2 or 2 * theta ** k / math.factorial(k + 2) > 2.0 ** -56 / 1.1
        k = state_terms(theta)
        assert theta ** (k + 1) / math.factorial(k + 1) <= 2.0 ** -56 / 1.1
        assert k == 2 or theta ** k / math.factorial(k) > 2.0 ** -56 / 1.1
    assert series_terms(0.5) == 13 and state_terms(0.5) == 15


def test_the_spectral_bound_covers_a_system_outside_the_mechanical_form():
    # The propagate test's A has a stiff block among the positions, which the second-order
    # bound ‖C̃‖ + √‖K̃‖ does not see: the bound then also covers ‖D A D⁻¹‖∞.
    a, _ = _falling_wheel()
    a[2:6, 2:6] = 30.0
    assert spectral_bound(a) >= 120.0
    car = _car_systems()[0]
    n2 = N_STATE // 2
    k_norm = np.abs(car[n2:, :n2]).sum(1).max()
    c_norm = np.abs(car[n2:, n2:]).sum(1).max()
    assert spectral_bound(car) == c_norm + math.sqrt(k_norm)
