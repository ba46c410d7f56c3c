"""Frequency responses and modes against independent references: matrices from the scalar
equations (tests/reference.py), the quarter-car closed form, and ASTM E1926's golden car."""

import numpy as np
import pytest
import scipy.signal

import fullcar
from tests.reference import accelerations

F = np.array([0.3, 0.7, 1.0, 1.5, 2.7, 5.0, 8.5, 12.0, 25.0])


def _reference_system(v, kt):
    """A, B, B_rate and the body_acc_FL row, column by column from the scalar equations."""
    a = np.zeros((14, 14))
    a[:7, 7:] = np.eye(7)
    z4 = np.zeros(4)
    for j in range(7):
        e = np.eye(7)[j]
        a[7:, j] = accelerations(v, kt, e, np.zeros(7), z4)
        a[7:, 7 + j] = accelerations(v, kt, np.zeros(7), e, z4)
    b = np.zeros((14, 4))
    br = np.zeros((14, 4))
    for i in range(4):
        b[7:, i] = accelerations(v, kt, np.zeros(7), np.zeros(7), np.eye(4)[i])
        br[7:, i] = accelerations(v, kt, np.zeros(7), np.zeros(7), z4, np.eye(4)[i])
    # body_acc_FL = weights · q̈ body rows: C from A's rows, D from B's.
    w = np.array([1.0, v.l1, v.wf / 2])
    return a, b, br, w @ a[7:10], w @ b[7:10], w @ br[7:10]


@pytest.mark.parametrize("ct", [0.0, 400.0])
def test_frf_against_resolvent_of_the_scalar_equations(ct):
    v = fullcar.Vehicle(ctf=ct, ctr=ct)
    sc = fullcar.Scenario(vehicle=v, pressures=(1.5, 2.3, 2.0, 2.3))
    a, b, br, c, d, dr = _reference_system(v, sc.tyre_stiffness)
    fr = fullcar.frequency_response(sc, F, outputs=["body_acc_FL"])
    for k, f in enumerate(F):
        jw = 2j * np.pi * f
        ref = c @ np.linalg.solve(jw * np.eye(14) - a, b + jw * br) + d + jw * dr
        np.testing.assert_allclose(fr["body_acc_FL"][0, :, k], ref, rtol=1e-8,
                                   atol=1e-10 * np.abs(ref).max())


def test_frf_against_scipy_freqresp_and_the_sign_of_the_seed_delta():
    cases = [fullcar.Scenario(), fullcar.Scenario(pressures=(1.5, 2.3, 2.3, 2.3))]
    fr = fullcar.frequency_response(cases, F, outputs=["body_acc_FL", "susp_defl_FL"])
    for j, sc in enumerate(cases):
        a, b = fullcar.state_space(sc.vehicle, sc.tyre_stiffness)
        c, d, _ = fullcar.output_matrices(sc.vehicle, sc.tyre_stiffness[None], ["body_acc_FL"])
        _, h = scipy.signal.freqresp((a, b[:, :1], c[0], d[0][:, :1]), w=2 * np.pi * F)
        np.testing.assert_allclose(fr["body_acc_FL"][j, 0], h, rtol=1e-8)
    # MODEL.md: a softer FL tyre raises |H| between ≈ 0.7 and 2.7 Hz and lowers it above.
    ratio = np.abs(fr["body_acc_FL"][1, 0]) / np.abs(fr["body_acc_FL"][0, 0])
    assert np.all(ratio[(F >= 1.0) & (F <= 1.5)] > 1.0)
    assert ratio[F == 5.0][0] == pytest.approx(0.88, abs=0.02)
    assert ratio[F == 8.5][0] == pytest.approx(0.73, abs=0.02)


def test_shared_road_lags_the_rear_by_the_wheelbase_over_the_speed():
    sc = fullcar.Scenario()
    fr = fullcar.frequency_response(sc, F)
    h = fr["body_acc_FL"][0]
    v = 36.0 / 3.6
    lag = np.exp(-2j * np.pi * F * sc.vehicle.wheelbase / v)
    np.testing.assert_allclose(fr.shared_road("body_acc_FL", 36.0)[0],
                               h[0] + h[1] + (h[2] + h[3]) * lag, rtol=1e-12)


def test_undamped_frequencies_and_labels_against_the_eigenproblem():
    v = fullcar.Vehicle()
    kt = v.nominal_tyre_stiffness
    a, *_ = _reference_system(v, kt)
    minv_k = -a[7:, :7]
    w2, vecs = np.linalg.eig(minv_k)
    f_ref = np.sqrt(w2.real) / (2 * np.pi)
    m = fullcar.modes(v, kt)
    np.testing.assert_allclose(np.sort(m.frequency_hz[0]), np.sort(f_ref), rtol=1e-6)
    # MODEL.md: undamped 1.33 (pitch), 1.49 (heave), 1.87 Hz (roll); damped poles differ.
    table = {r["mode"]: r for r in m.table()}
    assert table["pitch"]["frequency_hz"] == pytest.approx(1.33, abs=0.01)
    assert table["heave"]["frequency_hz"] == pytest.approx(1.49, abs=0.01)
    assert table["roll"]["frequency_hz"] == pytest.approx(1.87, abs=0.01)
    assert table["roll"]["pole_frequency_hz"] == pytest.approx(2.35, abs=0.01)
    # Each in/anti-phase label against the independent eigenvector at that frequency.
    for name, row in table.items():
        if "phase" not in name:
            continue
        k = int(np.argmin(np.abs(f_ref - row["frequency_hz"])))
        shape = vecs[:, k].real
        i0 = 3 if name.startswith("front") else 5
        same = shape[i0] * shape[i0 + 1] > 0
        assert same == name.endswith("in phase"), (name, shape[3:])


def _quarter_car(ms, mu, k, c, kt, f):
    """Body acceleration per metre of road for the quarter car, closed form."""
    jw = 2j * np.pi * f
    ks = k + jw * c
    z = kt * ks / ((ms * jw ** 2 + ks) * (mu * jw ** 2 + ks + kt) - ks ** 2)
    return jw ** 2 * z


def _decoupled_car(**corner):
    """A full car whose axles decouple (dynamic index Ip = ms l1 l2): a road shared by the two
    front wheels moves the front corners as a quarter car with sprung mass ms l2 / (2 L)."""
    v = fullcar.Vehicle(**corner)
    return v.replace(Ip=v.ms * v.l1 * v.l2)


def test_quarter_car_transmissibility_from_the_decoupled_full_car():
    v = _decoupled_car()
    fr = fullcar.frequency_response(fullcar.Scenario(vehicle=v), F)
    h = fr["body_acc_FL"][0]
    front = h[0] + h[1]                                       # both front wheels, in phase
    ms_corner = v.ms * v.l2 / (2 * v.wheelbase)
    ref = _quarter_car(ms_corner, v.mf, v.kf, v.cf, v.ktf, F)
    np.testing.assert_allclose(front, ref, rtol=1e-8)
    undamped = fullcar.modes(v.replace(cf=0.0, cr=0.0), v.nominal_tyre_stiffness)
    mass = np.diag([ms_corner, v.mf])
    stiff = np.array([[v.kf, -v.kf], [-v.kf, v.kf + v.ktf]])
    f_qc = np.sqrt(np.linalg.eigvals(np.linalg.solve(mass, stiff))) / (2 * np.pi)
    for f in f_qc:
        assert np.min(np.abs(undamped.frequency_hz[0] - f)) < 1e-9 * f


def test_astm_e1926_golden_car():
    # Per unit sprung mass: k1 = k_t/m_s = 653, k2 = k/m_s = 63.3, c = 6.0, μ = m_u/m_s = 0.15
    # (ASTM E1926). Its damped natural frequencies are ≈ 1.17 and ≈ 10.25 Hz.
    ms, l1, l2 = 1000.0, 1.25, 1.25
    corner = ms * l2 / (l1 + l2) / 2
    v = _decoupled_car(ms=ms, l1=l1, l2=l2, wf=1.5, wr=1.5, kf=63.3 * corner, kr=63.3 * corner,
                       cf=6.0 * corner, cr=6.0 * corner, ktf=653 * corner, ktr=653 * corner,
                       mf=0.15 * corner, mr=0.15 * corner)
    m = fullcar.modes(v, v.nominal_tyre_stiffness)
    damped = m.damped_frequency_hz[0]
    assert np.min(np.abs(damped - 1.17)) < 0.01
    assert np.min(np.abs(damped - 10.25)) < 0.01


def test_frequency_response_validates_its_inputs():
    with pytest.raises(ValueError, match="frequencies"):
        fullcar.frequency_response(fullcar.Scenario(), [1.0, np.nan])
    with pytest.raises(ValueError, match="unknown output"):
        fullcar.frequency_response(fullcar.Scenario(), [1.0], outputs=["body_acc_XX"])
    with pytest.raises(ValueError, match="speed_kmh"):
        fullcar.frequency_response(fullcar.Scenario(), [1.0]).shared_road("body_acc_FL", 0.0)
