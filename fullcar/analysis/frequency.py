"""Frequency responses of the linear (all tyres on the road) model: why pressure changes the ride.

For the state space ẋ = A x + B u + B_rate u̇, y = C x + D u + D_rate u̇
(:mod:`fullcar.model.equations`), the response of output y to a unit road displacement under
wheel i at frequency f is

    H_i(jω) = C (jωI − A)⁻¹ (B_i + jω B_rate,i) + D_i + jω D_rate,i,   ω = 2πf,

in the output's unit per metre (docs/model.md, "Modes and frequency responses"). It is evaluated in
modal coordinates, A = V Λ V⁻¹: H = (C V) diag(1/(jω − λ)) (V⁻¹ (B + jω B_rate)) + D + jω D_rate,
one eigen-decomposition per scenario and a product over frequencies, with a direct solve for
a scenario whose V is ill-conditioned. Over a road both tracks share at speed v the rear wheels
see the front's input (l1 + l2)/v later: H_road = H_FL + H_FR + (H_RL + H_RR) e^{−jω(l1+l2)/v}
(both tracks the same profile, i.e. full left/right coherence).

The unilateral tyre is not linear; these responses describe the car while every wheel is on
the road, which is what the transmissibility argument for the sign of the seed's deltas needs.
"""

from __future__ import annotations

import functools
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np

from ..errors import InputError
from ..model.equations import SIGNALS, output_matrices, state_space_full
from ..model.road import RoadFeature

if TYPE_CHECKING:   # simulation imports this module's callers; only the type is needed here
    from ..simulation import Scenario

_COND_LIMIT = 1e8
_CHUNK_ELEMENTS = 400_000   # complex resolvent entries per chunk (6.4 MB)


@dataclass(frozen=True)
class FrequencyResponse:
    """Responses of N scenarios at F frequencies.

    Attributes:
        f: (F,) frequencies in Hz.
        responses: output name → complex (N, 4, F): the response to a unit road displacement
            under FL, FR, RL, RR (output unit per m).
        wheelbase: (N,) l1 + l2 in m, for :meth:`shared_road`.
    """

    f: np.ndarray
    responses: dict[str, np.ndarray]
    wheelbase: np.ndarray

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.responses[name]
        except KeyError:
            raise KeyError(f"{name!r} was not computed; available: "
                           f"{', '.join(self.responses)}") from None

    def shared_road(self, name: str, speed_kmh: float | np.ndarray) -> np.ndarray:
        """Response (N, F) to a road profile that both tracks share, driven at ``speed_kmh``:
        the front inputs at once, the rear ones (l1 + l2)/v later.

        Args:
            name: an output computed (a key of ``responses``); KeyError otherwise.
            speed_kmh: driving speed (km/h), > 0: a scalar or one per scenario, shape (N,).

        Returns:
            Complex (N, F), in the output's unit per m of road height.
        """
        v = np.broadcast_to(np.asarray(speed_kmh, dtype=float) / 3.6, self.wheelbase.shape)
        if np.any(~np.isfinite(v)) or np.any(v <= 0):
            raise InputError(f"shared_road: speed_kmh must be > 0, got {speed_kmh!r}")
        h = self[name]
        lag = np.exp(-2j * np.pi * self.f[None, :] * (self.wheelbase / v)[:, None])
        return h[:, 0] + h[:, 1] + (h[:, 2] + h[:, 3]) * lag


def frequency_response(scenarios, f: Sequence[float] | np.ndarray,
                       *, outputs: Sequence[str] = ("body_acc_FL",)) -> FrequencyResponse:
    """Frequency responses of the linear model for N scenarios (their vehicles and pressures).

    Args:
        scenarios: one :class:`fullcar.Scenario` or a sequence (the road, speed and contact
            setting do not enter: the response is per unit road input, all tyres down).
        f: frequencies in Hz, finite and ≥ 0, shape (F,).
        outputs: names from :data:`fullcar.model.equations.SIGNALS`.

    Returns:
        :class:`FrequencyResponse`; ``fr[name]`` is complex (N, 4, F).

    Example:
        >>> import fullcar, numpy as np
        >>> fr = fullcar.frequency_response(fullcar.Scenario(), np.linspace(0.5, 20, 40))
        >>> fr["body_acc_FL"].shape
        (1, 4, 40)
    """
    from ..simulation import _as_list

    items = _as_list(scenarios)
    freq = np.atleast_1d(np.asarray(f, dtype=float))
    if freq.ndim != 1 or freq.size == 0 or not np.all(np.isfinite(freq)) or np.any(freq < 0):
        raise InputError("frequency_response: f must be a 1-D array of finite frequencies "
                         f"≥ 0 Hz, got {f!r}")
    names = list(outputs)
    unknown = [s for s in names if s not in SIGNALS]
    if not names or unknown:
        raise InputError(f"frequency_response: unknown output(s) {', '.join(unknown) or '—'}; "
                         f"expected names from {', '.join(SIGNALS)}")
    vehicles = [s.vehicle for s in items]
    kt = np.stack([s.tyre_stiffness for s in items])
    a, b, b_rate = state_space_full(vehicles, kt)
    c, d, d_rate = output_matrices(vehicles, kt, names)
    jw = 2j * np.pi * freq                                              # (F,)
    # In chunks of scenarios: the resolvent (n, 14, F) stays a few MB (no page-fault storm).
    step = max(1, _CHUNK_ELEMENTS // (a.shape[1] * freq.size))
    h = np.concatenate([_modal_response(a[i:i + step], b[i:i + step], b_rate[i:i + step],
                                        c[i:i + step], jw) for i in range(0, len(items), step)])
    h += d[..., None] + d_rate[..., None] * jw                          # (N, p, 4, F)
    return FrequencyResponse(f=freq, responses={n: h[:, j] for j, n in enumerate(names)},
                             wheelbase=np.array([v.wheelbase for v in vehicles]))


def _modal_response(a, b, b_rate, c, jw) -> np.ndarray:
    """C (jωI − A)⁻¹ (B + jω B_rate) for N systems at F frequencies: (N, p, m, F)."""
    lam, vec = np.linalg.eig(a)
    vinv = np.linalg.inv(vec)
    cond = np.abs(vec).sum(1).max(1) * np.abs(vinv).sum(1).max(1)
    good = np.isfinite(cond) & (cond < _COND_LIMIT)
    n, p, m = a.shape[0], c.shape[1], b.shape[2]
    out = np.empty((n, p, m, jw.size), dtype=complex)
    if good.any():
        g = int(good.sum())
        cv = c[good] @ vec[good]                                        # (n, p, M)
        vb = vinv[good] @ b[good]                                       # (n, M, m)
        resolvent = 1.0 / (jw[None, None, :] - lam[good][:, :, None])   # (n, M, F)
        # Residues (C v_k)(V⁻¹ B)_k per output and input, then one product over the modes.
        coef = (cv[:, :, None, :] * np.swapaxes(vb, 1, 2)[:, None]).reshape(g, p * m, -1)
        h = coef @ resolvent
        if np.any(b_rate[good]):
            vr = vinv[good] @ b_rate[good]
            coef_r = (cv[:, :, None, :] * np.swapaxes(vr, 1, 2)[:, None]).reshape(g, p * m, -1)
            h += (coef_r @ resolvent) * jw
        out[good] = h.reshape(g, p, m, -1)
    for s in np.flatnonzero(~good):  # a defective A: solve at each frequency
        eye = np.eye(a.shape[1])
        sys = jw[:, None, None] * eye - a[s]
        rhs = b[s][None] + jw[:, None, None] * b_rate[s][None]
        out[s] = np.moveaxis(c[s][None] @ np.linalg.solve(sys, rhs), 0, -1)
    return out


FRF_HZ = np.logspace(np.log10(0.3), np.log10(30.0), 240)
"""A default grid for the ride's frequency responses (Hz): 240 points, log-spaced 0.3–30 Hz
(body modes near 1–2 Hz, wheel hop near 10–15 Hz, the seed's STFT band to 30 Hz)."""


def road_energy_share(road: RoadFeature, speed_kmh: float, f: np.ndarray,
                      y: float = 0.0) -> np.ndarray:
    """The road feature's energy spectral density under a wheel at lateral position ``y`` (m,
    left positive) at ``speed_kmh``, as % of its peak over ``f`` (Hz, shape (F,)): |Z(f)|², Z
    the Fourier transform of the height over time, evaluated directly over the feature's
    support every 2 cm (1 000 points at least, 25 000 at most). Shape (F,)."""
    lo, hi = road.support
    x = np.linspace(lo, hi, int(np.clip((hi - lo) / 0.02, 1000, 25_000)))
    z = road.elevation(x, y)
    t = x / (speed_kmh / 3.6)
    dt = t[1] - t[0]
    spectrum = np.abs(np.exp(-2j * np.pi * f[:, None] * t[None, :]) @ z * dt) ** 2
    peak = spectrum.max()
    return 100 * spectrum / peak if peak > 0 else np.zeros_like(f)


@functools.lru_cache(maxsize=64)
def _road_share_on_grid(road: RoadFeature, speed_kmh: float, y: float) -> np.ndarray:
    # Road features are frozen dataclasses, hashable: a pressure change re-uses the share.
    return road_energy_share(road, speed_kmh, FRF_HZ, y)


def case_responses(cases: Mapping[str, Scenario], signal: str, *, baseline: str = "A",
                   current: str = "current") -> dict:
    """Frequency responses of ``signal`` to the FL road input for named cases on
    :data:`FRF_HZ`, and why a setting changes the ride there.

    Returns a dict: ``f`` (F,) Hz; ``magnitude`` and ``phase_deg`` (label → (F,), |H| in the
    signal's unit per m and the unwrapped phase in degrees); ``change_pct`` (F,), the
    ``current`` case's |H| against the ``baseline`` case's, 100 (|H_cur|/|H_base| − 1);
    ``bump_share_pct`` (F,), the current road's energy spectral density under the FL wheel at
    the current speed, % of its peak (:func:`road_energy_share`)."""
    labels = list(cases)
    fr = frequency_response(list(cases.values()), FRF_HZ, outputs=[signal])
    mag = np.abs(fr[signal][:, 0])
    phase = np.degrees(np.unwrap(np.angle(fr[signal][:, 0]), axis=1))
    base = mag[labels.index(baseline)]
    cur = cases[current]
    return {"f": FRF_HZ, "magnitude": dict(zip(labels, mag)),
            "phase_deg": dict(zip(labels, phase)),
            "change_pct": 100 * (mag[labels.index(current)] / np.where(base > 0, base, np.nan)
                                 - 1),
            "bump_share_pct": _road_share_on_grid(cast(Hashable, cur.road),
                                                  float(cur.speed_kmh),
                                                  float(cur.vehicle.wheel_y[0]))}
