"""State-space matrices and modes against the scalar equations and Table 1's expectations."""

import numpy as np
import pytest

import fullcar
from fullcar.model.equations import output_matrices
from tests.reference import accelerations

KT = np.array([182470.0, 150000.0, 170000.0, 182470.0])


def _reference_ab(v, kt):
    """A and B column by column: the scalar equations are linear, so unit states give columns."""
    a = np.zeros((14, 14))
    b = np.zeros((14, 4))
    for j in range(14):
        x = np.zeros(14)
        x[j] = 1.0
        a[:7, j] = x[7:]
        a[7:, j] = accelerations(v, kt, x[:7], x[7:], np.zeros(4))
    for i in range(4):
        zr = np.zeros(4)
        zr[i] = 1.0
        b[7:, i] = accelerations(v, kt, np.zeros(7), np.zeros(7), zr)
    return a, b


def test_state_space_matches_scalar_equations(table1):
    a, b = fullcar.state_space(table1, KT)
    a_ref, b_ref = _reference_ab(table1, KT)
    assert a.shape == (14, 14) and b.shape == (14, 4)
    np.testing.assert_allclose(a, a_ref, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(b, b_ref, rtol=1e-12, atol=1e-9)


def test_state_space_batch_shapes_and_rows(table1):
    kt = np.stack([KT, KT[::-1], np.full(4, 1e5)])
    a, b = fullcar.state_space(table1, kt)
    assert a.shape == (3, 14, 14) and b.shape == (3, 14, 4)
    for n in range(3):
        a_ref, b_ref = _reference_ab(table1, kt[n])
        np.testing.assert_allclose(a[n], a_ref, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(b[n], b_ref, rtol=1e-12, atol=1e-9)


def test_tyre_damping_enters_a_and_rate_input():
    v = fullcar.Vehicle(ctf=300.0, ctr=200.0)
    a, _ = fullcar.state_space(v, KT)
    x = np.zeros(14)
    x[7 + 3] = 1.0  # unit FL wheel velocity
    ref = accelerations(v, KT, np.zeros(7), x[7:], np.zeros(4))
    np.testing.assert_allclose(a[7:, 10], ref, rtol=1e-12)
    _, _, b_rate = fullcar.model.equations.state_space_full(v, KT[None])
    ref_rate = accelerations(v, KT, np.zeros(7), np.zeros(7), np.zeros(4), zrd=(1, 0, 0, 0))
    np.testing.assert_allclose(b_rate[0, 7:, 0], ref_rate, rtol=1e-12)


def test_output_rows_body_acc_and_tyre_force(table1):
    rng = np.random.default_rng(1)
    q, qd, zr = rng.normal(size=7), rng.normal(size=7), rng.normal(size=4)
    c, d, _ = output_matrices(table1, KT[None], ["body_acc_FL", "tyre_force_RR", "susp_defl_FR"])
    y = c[0] @ np.concatenate([q, qd]) + d[0] @ zr
    qdd = accelerations(table1, KT, q, qd, zr)
    assert y[0] == pytest.approx(qdd[0] + table1.l1 * qdd[1] + table1.wf / 2 * qdd[2], rel=1e-12)
    assert y[1] == pytest.approx(KT[3] * (zr[3] - q[6]), rel=1e-12)
    assert y[2] == pytest.approx(q[4] - (q[0] + table1.l1 * q[1] - table1.wf / 2 * q[2]),
                                 rel=1e-12)


def test_table1_modes_in_expected_bands(table1):
    m = fullcar.modes(table1, table1.nominal_tyre_stiffness)
    names = m.names[0]
    assert names[:3] == ("heave", "pitch", "roll")
    assert len(set(names)) == 7
    body, wheel = m.frequency_hz[0, :3], m.frequency_hz[0, 3:]
    assert np.all((body > 1.0) & (body < 2.5)), body
    assert np.all((wheel > 7.0) & (wheel < 10.0)), wheel
    assert np.all((m.damping_ratio > 0) & (m.damping_ratio < 1))


def test_single_wheel_hop_mode_named_by_corner(table1):
    v = table1.replace(cf=0.0, cr=0.0)
    kt = v.nominal_tyre_stiffness * np.array([0.5, 1, 1, 1])
    m = fullcar.modes(v, kt)
    assert "wheel hop FL" in m.names[0]
    fl = m.names[0].index("wheel hop FL")
    # Undamped and nearly decoupled from the body: the wheel on its spring and tyre,
    # sqrt((kf + kt) / mf) / 2π (quarter-car wheel hop).
    approx = np.sqrt((v.kf + kt[0]) / v.mf) / (2 * np.pi)
    assert m.frequency_hz[0, fl] == pytest.approx(approx, rel=0.02)   # measured 0.8 %


def test_undamped_modes_match_generalised_eigenproblem(table1):
    v = table1.replace(cf=0.0, cr=0.0)
    mass, _, stiff, _, _ = fullcar.model.equations.matrices(v, v.nominal_tyre_stiffness[None])
    import scipy.linalg
    w2 = scipy.linalg.eigh(stiff[0], mass[0], eigvals_only=True)
    m = fullcar.modes(v, v.nominal_tyre_stiffness)
    np.testing.assert_allclose(np.sort(m.frequency_hz[0]), np.sqrt(w2) / (2 * np.pi), rtol=1e-9)
    np.testing.assert_allclose(m.damping_ratio, 0.0, atol=1e-9)


def test_kt_shape_validated(table1):
    with pytest.raises(ValueError, match="shape"):
        fullcar.state_space(table1, np.ones(3))
    with pytest.raises(ValueError, match="> 0"):
        fullcar.state_space(table1, [1.0, 1.0, -1.0, 1.0])


def test_the_signal_registry_is_one_table():
    from fullcar.model.equations import SIGNAL_SPECS, SIGNAL_UNITS, SIGNALS
    assert len(SIGNALS) == 8 * 4 + 6 and SIGNALS[0] == "body_acc_FL"   # 8 per wheel, 6 body
    assert SIGNALS == tuple(SIGNAL_SPECS) and set(SIGNAL_UNITS) == set(SIGNALS)
    spec = SIGNAL_SPECS["tyre_force_RR"]
    assert (spec.kind, spec.corner, spec.unit) == ("tyre_force", "RR", "N")
    assert SIGNAL_SPECS["pitch_acc"].corner is None and SIGNAL_UNITS["pitch_acc"] == "rad/s²"


def test_body_modes_are_matched_as_the_assignment_problem_solves_it():
    # _name_modes solves the 3 × 3 assignment over its 3! orders (scipy.optimize's import
    # costs every start): against scipy's linear_sum_assignment on random energy shares.
    from scipy.optimize import linear_sum_assignment

    from fullcar.model.equations import _name_modes

    rng = np.random.default_rng(7)
    for _ in range(200):
        shares = rng.random((7, 7))
        shares /= shares.sum(axis=1, keepdims=True)
        order, names = _name_modes(shares, None)
        body = list(np.argsort(-shares[:, :3].sum(1))[:3])
        rows, cols = linear_sum_assignment(-shares[body][:, :3])
        expected = [0] * 3
        for r, c in zip(rows, cols):
            expected[c] = body[r]
        assert order[:3] == expected and names[:3] == ["heave", "pitch", "roll"]
