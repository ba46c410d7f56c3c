"""Does the model explain a recording? A misfit test of known size for coloured noise.

After a fit, the residual r (n samples over the crossings) should be the sensor's noise. The
noise is measured where the road is quiet (m samples, variance s²); the test compares the two
mean squares, F = (Σr²/(n − p)) / s², p the fitted parameters. For white Gaussian noise F
follows Fisher's F(n − p, m). The noise after the 0.5 Hz high-pass is coloured: neighbouring
samples are correlated and a mean square of n samples varies as one of fewer independent
ones. For a stationary Gaussian process with autocorrelation ρ_k, var(Σ x²) = 2 σ⁴ Σ_ij ρ_ij²,
so the mean square has Satterthwaite's effective degrees of freedom

    ν = n / (1 + 2 Σ_{k≥1} (1 − k/n) ρ_k²)

(Satterthwaite, *Biometrics Bulletin* 2(6), 1946; Bayley & Hammersley, *J. R. Stat. Soc.
Suppl.* 8(2), 1946), with ρ_k measured on the quiet stretches themselves. The test rejects
at level α when F exceeds the (1 − α) quantile of F(ν_r − p, ν_q): its false-alarm rate on
data the model explains is α (checked in tests/estimation/test_misfit.py on AR(1) noise).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

MISFIT_LEVEL = 0.01
"""The test's size: the chance it rejects a model that explains the data (1 %: a tool that
warns on one right fit in twenty is soon ignored; the soft-spring car of issue 29 is rejected
with p < 1e-6)."""
MAX_LAG_S = 0.5
"""The noise's autocorrelation is summed over lags up to 0.5 s (the high-pass at 0.5 Hz
leaves correlations of about that reach), and at most a tenth of the quiet samples."""


@dataclass(frozen=True)
class MisfitTest:
    """The outcome of :func:`misfit_test`.

    ratio: residual RMS / noise RMS (1 for a model that explains the data). statistic: F,
    the mean squares' ratio with the fitted parameters' degrees of freedom removed.
    dof_residual, dof_noise: the effective degrees of freedom (ν_r − p, ν_q) the noise's
    colour leaves. threshold: F's (1 − level) quantile. p_value: P(F ≥ statistic) for a model
    that explains the data. rejects: statistic > threshold. level: the test's size.
    """

    ratio: float
    statistic: float
    dof_residual: float
    dof_noise: float
    threshold: float
    p_value: float
    rejects: bool
    level: float

    def words(self, what: str = "the model") -> str:
        """A plain sentence: the verdict, the ratio and the chance of the verdict by noise."""
        if self.rejects:
            return (f"{what} does not explain this recording: its residual is {self.ratio:.2f}× "
                    f"the noise measured where the road is quiet, more than noise leaves "
                    f"(p = {self.p_value:.2g} over {self.dof_residual:.0f} effective degrees "
                    f"of freedom); the estimate is for a car that does not match this one — "
                    "calibrate the car (fullcar.calibrate) or check the speed and the bump.")
        return (f"{what} explains this recording to its noise (residual {self.ratio:.2f}× the "
                f"quiet stretches' noise, p = {self.p_value:.2g}).")


def effective_dof(noise: np.ndarray, fs: float, n: int | None = None) -> float:
    """Satterthwaite's effective degrees of freedom of a mean square of ``n`` samples (default
    the noise's own length) of the process ``noise`` (m,) sampled at ``fs`` (Hz), from its
    autocorrelation up to :data:`MAX_LAG_S`."""
    x = np.asarray(noise, dtype=float) - np.mean(noise)
    m = x.size
    n = m if n is None else n
    max_lag = int(min(MAX_LAG_S * fs, m // 10, n - 1))
    if max_lag < 1 or not np.any(x):
        return float(n)
    spectrum = np.fft.rfft(x, 2 * m)
    acov = np.fft.irfft(np.abs(spectrum) ** 2)[:max_lag + 1] / m
    rho = acov[1:] / acov[0]
    lags = np.arange(1, max_lag + 1)
    return float(n / (1 + 2 * np.sum((1 - lags / n) * rho ** 2)))


def misfit_test(residual: np.ndarray, noise: np.ndarray, fs: float, n_params: int, *,
                level: float = MISFIT_LEVEL) -> MisfitTest:
    """Test whether ``residual`` (n,) is no larger than ``noise`` (m,) leaves (see the module).

    Args:
        residual: the fit's residual over the crossings (m/s²), n samples at ``fs``.
        noise: the recording's high-passed signal where the road is quiet (m/s²), m samples.
        fs: the sampling rate of both (Hz).
        n_params: parameters fitted (their degrees of freedom are removed from the residual's).
        level: the test's size, 0 < level < 1.

    Raises:
        InputError: fewer than ``n_params`` + 10 residual samples, or under 10 noise samples.
    """
    import scipy.stats
    r, q = np.asarray(residual, dtype=float), np.asarray(noise, dtype=float)
    if r.size < n_params + 10 or q.size < 10 or not 0 < level < 1:
        raise InputError(f"misfit_test: needs ≥ {n_params + 10} residual and ≥ 10 noise "
                         f"samples and 0 < level < 1, got {r.size}, {q.size}, {level}")
    noise_ms = float(np.mean((q - q.mean()) ** 2))
    nu_r = max(effective_dof(q, fs, r.size) - n_params, 1.0)
    nu_q = effective_dof(q, fs)
    ms_r = float(np.sum(r ** 2)) / max(r.size - n_params, 1)
    stat = ms_r / noise_ms if noise_ms > 0 else np.inf
    dist = scipy.stats.f(nu_r, nu_q)
    threshold = float(dist.ppf(1 - level))
    return MisfitTest(ratio=float(np.sqrt(np.mean(r ** 2) / noise_ms)) if noise_ms > 0 else np.inf,
                      statistic=float(stat), dof_residual=nu_r, dof_noise=nu_q,
                      threshold=threshold, p_value=float(dist.sf(stat)),
                      rejects=bool(stat > threshold), level=level)
