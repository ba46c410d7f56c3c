"""The misfit test's size and power on coloured noise (fullcar/estimation/misfit.py)."""

import numpy as np
import pytest
import scipy.signal
import scipy.stats

from fullcar.estimation.misfit import effective_dof, misfit_test

FS = 200.0


def _coloured(rng, n, rho=0.9):
    """AR(1) noise, high-passed at 0.5 Hz as the sensor's is."""
    e = rng.normal(size=n + 500)
    x = scipy.signal.lfilter([1.0], [1.0, -rho], e)[500:]
    sos = scipy.signal.butter(2, 0.5, "highpass", fs=FS, output="sos")
    return scipy.signal.sosfiltfilt(sos, x)


def test_effective_dof_of_ar1_noise_is_the_analytic_value():
    # AR(1): ρ_k = ρ^k, so ν/n = 1 / (1 + 2 Σ ρ^{2k}) = (1 − ρ²)/(1 + ρ²) for n ≫ 1/(1 − ρ).
    rng = np.random.default_rng(0)
    e = rng.normal(size=200_000)
    x = scipy.signal.lfilter([1.0], [1.0, -0.8], e)
    nu = effective_dof(x, FS)
    assert nu / x.size == pytest.approx((1 - 0.64) / (1 + 0.64), rel=0.03)
    assert effective_dof(e, FS) / e.size == pytest.approx(1.0, rel=0.02)


def test_false_alarms_on_noise_the_model_explains_stay_at_the_level():
    # 400 right-model fits: the residual is the noise itself (n = 600, quiet m = 1,500).
    rng = np.random.default_rng(1)
    rejects, strict, naive = 0, 0, 0
    for _ in range(400):
        x = _coloured(rng, 2100)
        test = misfit_test(x[:600], x[600:], FS, n_params=0, level=0.05)
        rejects += test.rejects
        strict += misfit_test(x[:600], x[600:], FS, n_params=0).rejects   # the 1 % default
        # The white-noise F test (every sample independent) on the same data:
        f = np.mean(x[:600] ** 2) / np.mean(x[600:] ** 2)
        naive += f > scipy.stats.f(600, 1500).ppf(0.95)
    assert 0.02 <= rejects / 400 <= 0.08, rejects / 400
    assert strict / 400 <= 0.03, strict / 400
    assert naive / 400 > 0.2   # what ignoring the colour would claim: why ν matters


def test_a_residual_above_the_noise_is_rejected_and_said_in_words():
    rng = np.random.default_rng(2)
    x = _coloured(rng, 4000)
    test = misfit_test(1.6 * x[:2000], x[2000:], FS, n_params=8)
    assert test.rejects and test.ratio == pytest.approx(1.6, rel=0.2)
    assert "does not explain this recording" in test.words()
    assert "1.6" in test.words() or "1.5" in test.words() or "1.7" in test.words()

