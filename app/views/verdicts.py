"""Plain verdicts on a comparison and on a fit, and what each metric means.

A researcher reading "energy ratio 0.457, 0.177 above its noise floor" has to read the code
to know whether that is good. Here each comparison and each estimate ends in one sentence
("the model explains 62 % of this crossing's energy; estimate usable / not usable: …") and
every metric's name carries a tooltip (:func:`metric`: an HTML ``title``) saying what it is
and which values are good. Pure functions of the library's results, for the tests to call.
"""

from __future__ import annotations

import math

import numpy as np

import fullcar
from fullcar.recordings.compare import Comparison

METRICS = {
    "noise floor": "The recording's noise: RMS of the 0.5 Hz high-passed acceleration on its "
                   "quiet stretches (outside every crossing's window). The same number in the "
                   "crossings table, the comparison, the estimate and detectability. A phone "
                   "in a car: 0.02–0.3 m/s²; lower is better.",
    "explained": "Share of the measured energy the simulation accounts for: 1 − energy of "
                 "(measured − simulated) / energy of measured. 100 % is a perfect model, "
                 "≥ 60 % a close one, below 30 % the model does not describe this drive.",
    "RMS error": "RMS of measured − simulated over the overlap (m/s²). Good: close to the "
                 "noise floor.",
    "correlation": "Pearson correlation of the aligned signals: 1 identical shape, 0 "
                   "unrelated. Good: above 0.7.",
    "peak ratio": "Largest |measured| / largest |simulated|. Good: near 1 (0.8–1.25).",
    "energy ratio": "Measured energy / simulated energy over the overlap. Good: near 1; the "
                    "sensor's noise adds to the measured side.",
    "above noise": "(measured energy − noise floor² × duration) / simulated energy: the "
                   "energy ratio once the sensor's own noise is taken out. Good: near 1.",
    "low band": "The energy ratio below the low-band edge (the body's modes). Good: near 1.",
    "spectrogram difference": "Mean |measured − simulated| in dB over the spectrogram's loud "
                              "cells. Good: below 3 dB; above 6 dB the spectra differ.",
    "lag": "Where the simulation's t = 0 falls in the recording (s), found by "
           "cross-correlation.",
    "residual": "RMS of measured − fitted over the crossings (m/s²). Good: close to the noise "
                "floor (1× it).",
    "misfit": "Residual RMS over the crossings / the noise floor. 1× is all the model can do; "
              "the misfit test says whether the excess is more than noise leaves.",
    "interval": "95 % interval: the pressure lies in it 19 times in 20 if the model is right.",
}
"""Each metric's tooltip: what it is and which values are good."""

EXPLAINED_CLOSE, EXPLAINED_SOME = 0.6, 0.3
"""The shares of the measured energy at which the model is called close / partly right."""


def metric(name: str, label: str | None = None) -> str:
    """``label`` (default ``name``) as HTML with :data:`METRICS`' text as its tooltip; the
    dotted underline says that it has one. Only our own text goes in: no user text here."""
    tip = METRICS[name].replace('"', "&quot;")
    return f'<span class="metric" title="{tip}">{label or name}</span>'


def explained_share(measured: np.ndarray, fitted: np.ndarray) -> float:
    """1 − Σ(measured − fitted)² / Σ measured² (NaN for a silent recording)."""
    m, f = np.asarray(measured, float), np.asarray(fitted, float)
    e = float(np.sum(m ** 2))
    return 1.0 - float(np.sum((m - f) ** 2)) / e if e > 0 else math.nan


def _share_words(share: float, what: str) -> str:
    if not math.isfinite(share):
        return f"the {what} is silent: nothing to explain"
    return f"the model explains {100 * max(share, 0.0):.0f} % of {what}'s energy"


def comparison_verdict(c: Comparison, where: str) -> str:
    """One sentence on a comparison: how much of the measured energy the current setting
    explains and whether the two agree (``where``: "this crossing", "the whole recording")."""
    share = c.metrics.get("explained", math.nan)
    words = _share_words(share, where)
    if not math.isfinite(share):
        return words[0].upper() + words[1:] + "."
    if share >= EXPLAINED_CLOSE:
        tail = "close agreement"
    elif share >= EXPLAINED_SOME:
        tail = "partial agreement: the speed, the bump or the car differ somewhat"
    else:
        tail = ("poor agreement: this setting does not describe the drive — set the speed "
                "(Use this speed), the bump and the car, or choose a crossing")
    return f"**Verdict:** {words}; {tail}."


def estimate_verdict(est: fullcar.Estimation) -> str:
    """One sentence on a fit: the share of the crossing's energy it explains, then "estimate
    usable" or "not usable" with the first reason (the misfit test, a bound, no noise)."""
    share = explained_share(est.measured, est.fitted)
    words = _share_words(share, "this crossing")
    reasons = []
    test = est.misfit_test
    if test is not None and test.rejects:
        reasons.append(f"the residual is {test.ratio:.2f}× the noise floor, more than noise "
                       f"leaves (misfit test, p = {test.p_value:.2g})")
    if any("ended on the bound" in w for w in est.warnings):
        reasons.append("a pressure ended on the searched range's bound")
    if math.isfinite(share) and share < EXPLAINED_SOME:
        reasons.append("the fit explains too little of the crossing")
    if est.noise_rms is None:
        reasons.append("no quiet stretch to measure the noise on, so the fit cannot be judged")
    if reasons:
        return f"**Verdict:** {words}; estimate **not usable**: {'; '.join(reasons)}."
    how = (f"the residual is {test.ratio:.2f}× the noise floor (p = {test.p_value:.2g})"
           if test is not None else "too few samples for the misfit test")
    return f"**Verdict:** {words}; estimate **usable**: {how}."
