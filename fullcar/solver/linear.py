"""Exact discretisation and the batched time-stepping kernel (the hot path).

For ẋ = A x + B u + B_rate u̇ with the road u sampled at fs and held first-order (linear between
samples, as ``scipy.signal.lsim`` does), the exact step is

    x[k+1] = Φ x[k] + Γ1 B u[k] + Γ2 B (u[k+1] − u[k]) + Γ1 B_rate (u[k+1] − u[k]) / h

with h = 1/fs, Φ = e^{Ah}, Γ1 = ∫₀ʰ e^{Aσ} dσ, Γ2 = ∫₀ʰ e^{Aσ} (h − σ)/h dσ (Franklin, Powell &
Workman, Digital Control of Dynamic Systems, §6.3). The matrix exponential is evaluated in
modal coordinates, A = V Λ V⁻¹, where each of Φ, Γ1, Γ2 is diagonal and closed-form:
e^{λh}, (e^{λh} − 1)/λ, (e^{λh} − 1 − λh)/(λ² h)
(:func:`fullcar.solver._kernels.linear.modal_setup`). The
14 decoupled scalar recurrences z[k+1] = e^{λh} z[k] + w[k] are then run over the samples where
the road changes, in one compiled pass with the outputs
(:func:`fullcar.solver._kernels.linear.modal_scan`);
before them the state is at rest and after them a fixed point plus free decay, both in closed
form. Complex-conjugate modes are computed once and doubled. A scenario whose eigenvector
matrix is ill-conditioned (a defective A) falls back to the direct state recurrence with
``scipy.linalg.expm`` of the augmented matrix.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ._kernels.direct import direct_terms
from ._kernels.linear import add_direct, change_span, modal_scan, modal_setup

_COND_LIMIT = 1e8


def discretise_foh(a: np.ndarray, b: np.ndarray, fs: float) -> tuple[np.ndarray, ...]:
    """Φ, Γ1·B, Γ2·B by ``scipy.linalg.expm`` of the augmented matrix (reference path).

    ``a`` (N, n, n), ``b`` (N, n, m). expm([[A h, B h, 0], [0, 0, I], [0, 0, 0]]) holds Φ, Γ1B,
    Γ2B in its first block row.
    """
    n_s, n, m = b.shape
    h = 1.0 / fs
    big = np.zeros((n_s, n + 2 * m, n + 2 * m))
    big[:, :n, :n] = a * h
    big[:, :n, n:n + m] = b * h
    big[:, n:n + m, n + m:] = np.eye(m)
    e = scipy.linalg.expm(big)
    return e[:, :n, :n], e[:, :n, n:n + m], e[:, :n, n + m:]


def _direct(a: np.ndarray, b: np.ndarray, b_rate: np.ndarray, c: np.ndarray, u: np.ndarray,
            x0: np.ndarray, fs: float) -> np.ndarray:
    """State recurrence in the original coordinates; (N, p, T) from u (N, m, T)."""
    h = 1.0 / fs
    phi, g1b, g2b = discretise_foh(a, b, fs)
    _, g1r, _ = discretise_foh(a, b_rate, fs)
    p0 = g1b - g2b - g1r / h
    p1 = g2b + g1r / h
    drive = p0 @ u[:, :, :-1] + p1 @ u[:, :, 1:]                  # (N, n, T−1)
    x = np.empty((u.shape[0], a.shape[1], u.shape[2]))
    x[:, :, 0] = x0
    for k in range(u.shape[2] - 1):
        x[:, :, k + 1] = (phi @ x[:, :, k, None])[..., 0] + drive[:, :, k]
    return c @ x


@dataclass(frozen=True)
class Tail:
    """The linear solution after the road's last change (sample k_last), where the outputs are
    Re(cv z_fixed) + Re Σ_m cv_m start_m d_m^l at sample k_last + 1 + l, plus the direct term
    D u of the final road height: cv (N, p, M), z_fixed and start (N, M), d (N, M) = e^{λh}."""

    k_last: int
    cv: np.ndarray
    z_fixed: np.ndarray
    start: np.ndarray
    d: np.ndarray


class LinearTrajectory:
    """The states of :func:`simulate_lti`'s solution, readable at any sample afterwards.

    Kept in modal coordinates (the scan's buffer over the samples where the road changes,
    closed form before and after), so reading a state costs one small product
    (:func:`fullcar.solver._kernels.instant.linear_state`, on :meth:`kernel_view`); scenarios on the
    direct fallback keep their full state history. ``modal`` (N,) says which is which;
    for those, ``vectors`` (N, 14, M) (columns of V, conjugate pairs doubled), ``inverse``
    (N, M, 14) (rows of V⁻¹) and ``poles`` (N, M) = e^{λh} describe the free response.
    """

    def __init__(self, n: int, n_state: int) -> None:
        self.modal = np.ones(n, dtype=bool)
        self.n_state = n_state
        self._parts: list[tuple[np.ndarray, dict]] = []
        self.vectors = np.zeros((n, n_state, 0), dtype=complex)
        self.inverse = np.zeros((n, 0, n_state), dtype=complex)
        self.poles = np.zeros((n, 0), dtype=complex)
        self.tail: Tail | None = None     # set where rows' tails were left to the caller

    def add_modal(self, rows: np.ndarray, data: dict) -> None:
        self._parts.append((rows, data))
        m = data["vec"].shape[2]
        if self.vectors.shape[2] < m:   # a chunk part with more kept modes: widen
            pad = m - self.vectors.shape[2]
            n = self.vectors.shape[0]
            self.vectors = np.concatenate(
                [self.vectors, np.zeros((n, self.n_state, pad), complex)], 2)
            self.inverse = np.concatenate(
                [self.inverse, np.zeros((n, pad, self.n_state), complex)], 1)
            self.poles = np.concatenate([self.poles, np.ones((n, pad), complex)], 1)
        self.vectors[rows, :, :m] = data["vec"] * data["weight"][:, None, :]
        self.inverse[rows, :m] = data["vinv"]
        self.poles[rows, :m] = data["d"]

    def add_direct(self, rows: np.ndarray, x: np.ndarray) -> None:
        self.modal[rows] = False
        self._parts.append((rows, {"x": x}))

    def kernel_view(self) -> tuple:
        """The solution as flat arrays for :func:`fullcar.solver._kernels.instant.linear_state`:
        (modal (N,), vectors (N, 14, M), poles (N, M), z0 (N, M), the scan buffer (N, M, L)
        (L = 0 where the road never changes), k_first, k_last, z_fixed (N, M), start (N, M),
        the direct rows' state histories (N_direct, 14, T) and each row's index into them
        (−1: modal))."""
        n, m = self.poles.shape
        z0 = np.zeros((n, m), complex)
        z_fixed, start = np.zeros((n, m), complex), np.zeros((n, m), complex)
        zbuf, k_first, k_last = np.zeros((n, m, 0), complex), 0, 0
        hist, hidx = np.zeros((0, self.n_state, 0)), np.full(n, -1, dtype=np.int64)
        for rows, data in self._parts:
            if "x" in data:
                hist, hidx[rows] = data["x"], np.arange(rows.size)
                continue
            mm = data["z0"].shape[1]
            z0[rows, :mm] = data["z0"]
            if data["z"] is None:
                continue
            k_first, k_last = data["k_first"], data["k_last"]
            if rows.size == n and mm == m:
                zbuf = data["z"]
            else:
                zbuf = np.zeros((n, m, data["z"].shape[2]), complex)
                zbuf[rows, :mm] = data["z"]
            z_fixed[rows, :mm], start[rows, :mm] = data["z_fixed"], data["start"]
        return (self.modal, self.vectors, self.poles, z0, zbuf, int(k_first), int(k_last),
                z_fixed, start, np.ascontiguousarray(hist), hidx)


def modes_of(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A = V Λ V⁻¹ for N matrices (N, n, n): eigenvalues (N, n), V and V⁻¹ (N, n, n), complex
    (eig returns real arrays where every eigenvalue is real; the kernels take complex)."""
    lam, vec = np.linalg.eig(a)
    lam, vec = lam.astype(complex, copy=False), vec.astype(complex, copy=False)
    return lam, vec, np.linalg.inv(vec)


def simulate_lti(a: np.ndarray, b: np.ndarray, b_rate: np.ndarray, c: np.ndarray,
                 d: np.ndarray, d_rate: np.ndarray, u: np.ndarray, fs: float,
                 trajectory: LinearTrajectory | None = None,
                 tail_rows: int | None = None,
                 modes: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
                 span: tuple[int, int] | None = None) -> np.ndarray:
    """Outputs y = C x + D u + D_rate u̇ of N linear systems driven by sampled inputs.

    Args:
        a (N, n, n), b (N, n, m), b_rate (N, n, m): ẋ = A x + B u + B_rate u̇.
        c (N, p, n), d (N, p, m), d_rate (N, p, m): output rows.
        u: (N, m, T) inputs at fs (Hz), first-order hold between samples. The state starts at
            the static equilibrium of u[:, :, 0].
        fs: sampling rate (Hz).

    Returns:
        (N, p, T) outputs. u̇ in the output's direct term is the central difference of u
        (one-sided at the ends); inside the solver it is the exact slope of each hold segment.
        With ``trajectory`` given, the solution's states are recorded in it for later reads;
        with ``tail_rows`` too, rows from ``tail_rows`` on are left at the direct term D u
        (zero for the state rows) after the road's last change, for the caller to fill as far
        as it needs (``trajectory.tail``; :func:`linear_tail`). ``tail_rows=0``: every row.
        ``modes``: A's eigenvalues, eigenvectors and their inverse (complex), where the
        caller has them (:mod:`fullcar.solver.systems`); computed here otherwise.
        ``span``: the first and last sample where u changes, as
        :func:`fullcar.solver._kernels.linear.change_span` gives it, where the caller knows it
        (:func:`fullcar.solver.road_inputs.road_inputs_and_span`); found here otherwise.
    """
    n_s, _m, n_t = u.shape
    h = 1.0 / fs
    lam, vec, vinv = modes_of(a) if modes is None else modes
    # 1-norm condition number of V from the inverse we need anyway (an SVD would cost more).
    cond = np.abs(vec).sum(1).max(1) * np.abs(vinv).sum(1).max(1)
    # The modal path starts from z0 = −Λ⁻¹ V⁻¹ B u0: it needs every λ ≠ 0.
    good = np.isfinite(cond) & (cond < _COND_LIMIT) & np.all(lam != 0, axis=1)
    if np.all(good):
        span = change_span(u) if span is None else span
        y, unwritten = _modal(a, b, b_rate, c, u, fs, lam, vec, vinv, trajectory,
                              np.arange(n_s), tail_rows, span)
        # Rows from unwritten[0] on, samples from unwritten[1] on: D u alone, in the pass
        # that adds D u everywhere else (no zeroing pass first; u read once where level).
        direct_terms(y, d, u, *unwritten, *span)
    else:
        y = np.empty((n_s, c.shape[1], n_t))
        bad = ~good
        x0 = -np.linalg.solve(a[bad], b[bad] @ u[bad][:, :, :1])[..., 0]
        if trajectory is not None:
            x_bad = _direct(a[bad], b[bad], b_rate[bad], np.broadcast_to(
                np.eye(a.shape[1]), (int(bad.sum()), *a.shape[1:])), u[bad], x0, fs)
            trajectory.add_direct(np.flatnonzero(bad), x_bad)
            y[bad] = c[bad] @ x_bad
        else:
            y[bad] = _direct(a[bad], b[bad], b_rate[bad], c[bad], u[bad], x0, fs)
        if np.any(good):
            y[good] = _modal(a[good], b[good], b_rate[good], c[good], u[good], fs, lam[good],
                             vec[good], vinv[good], trajectory, np.flatnonzero(good))[0]
        add_direct(y, d, u)
    if np.any(d_rate):
        y += d_rate @ np.gradient(u, h, axis=2)
    return y


def _modal(a, b, b_rate, c, u, fs, lam, vec, vinv, trajectory=None, rows=None,
           tail_rows=None, span=None) -> tuple[np.ndarray, tuple[int, int]]:
    """The modal solution's outputs (N, P, T) without the direct term, and (p, k): rows p and
    on are left unwritten (not even zeroed) from sample k on, the tail ``tail_rows`` leaves
    to the caller ((P, T): none); the caller writes D u there (:func:`simulate_lti`)."""
    h = 1.0 / fs
    # One of each complex-conjugate pair (doubled at the output) and every real mode; the
    # modal drive, poles and output rows in one compiled pass (lti_kernel.modal_setup).
    weight, vinv_k, vec_k, p0, p1, d_pole, cv, z0 = modal_setup(
        lam, vec, vinv, b, b_rate, c, np.ascontiguousarray(u[:, :, 0]), h)
    n_s, _m, n_t = u.shape
    # Where the road is level (constant input) the modal states are known in closed form:
    # at rest before the first change, and a fixed point plus free decay after the last. Only
    # the samples in between need the scan — for a bump, a small share of the run.
    k_first, k_last = change_span(u) if span is None else span
    record = {"vec": vec_k, "weight": weight, "vinv": vinv_k, "d": d_pole, "z0": z0,
              "z": None}
    if trajectory is not None:
        trajectory.add_modal(rows, record)
    if k_first < 0:
        return np.repeat((cv @ z0[:, :, None]).real, n_t, axis=2), (c.shape[1], n_t)
    n_tail = n_t - (k_last + 2)
    y = np.empty((n_s, c.shape[1], n_t))
    z, z_fixed = modal_scan(d_pole, p0, p1, cv, u, z0, k_first, k_last, y)
    start = z[:, :, -1] - z_fixed
    record.update(z=z, k_first=k_first, k_last=k_last, z_fixed=z_fixed, start=start)
    p_tail = c.shape[1] if tail_rows is None or trajectory is None else tail_rows
    unwritten = (c.shape[1], n_t)
    if trajectory is not None and p_tail < c.shape[1]:
        unwritten = (p_tail, k_last + 2)
        trajectory.tail = Tail(k_last=k_last, cv=cv, z_fixed=z_fixed, start=start, d=d_pole)
    if n_tail > 0 and p_tail:
        linear_tail(cv[:, :p_tail], start, z_fixed, d_pole, n_tail, y[:, :p_tail, k_last + 2:])
    return y, unwritten


def linear_tail(cv: np.ndarray, start: np.ndarray, z_fixed: np.ndarray, d: np.ndarray,
                n_tail: int, out: np.ndarray) -> None:
    """Write the linear outputs after the road's last change, without the direct term:
    Re Σ_m cv_m start_m d_m^l + Re(cv z_fixed) at l = 1 … L into ``out`` (N, p, L), L ≤ the
    ``n_tail`` samples the tail has (the same values whatever L: the blocking follows
    ``n_tail``). cv (N, p, M); start, z_fixed, d (N, M) as in :class:`Tail`."""
    block = min(max(n_tail, 1), 256)
    free_response(cv * start[:, None, :], d, block, out=out)
    out += (cv @ z_fixed[:, :, None]).real


def free_response(g: np.ndarray, d: np.ndarray, block: int, out: np.ndarray) -> None:
    """Write Re Σ_m g[:, p, m] d_m^j, j = 1 … L_out, into ``out`` (N, p, L_out).

    The free decay of the modal states, blocked so the work is one real matrix product with a
    short inner dimension: per block b, the coefficients g d^{Lb} (small) times the in-block
    powers d^i, i = 1 … L (shared by all blocks, so they stay in cache) — instead of
    materialising d^j for every sample. A last partial block is written from a padded one.
    """
    n_s, p, _m = g.shape
    length = out.shape[2]
    nb = -(-length // block)
    logd = np.log(d)
    inner = np.exp(logd[:, :, None] * np.arange(1, block + 1))           # (N, M, L)
    starts = np.exp(logd[:, None, :] * (block * np.arange(nb))[None, :, None])  # (N, nb, M)
    coef = g[:, :, None, :] * starts[:, None, :, :]                       # (N, p, nb, M)
    # Re(c · w) = c_re w_re − c_im w_im, one real product on stacked (re, im) parts.
    coef_ri = np.concatenate([coef.real, -coef.imag], axis=3)             # (N, p, nb, 2M)
    inner_ri = np.concatenate([inner.real, inner.imag], axis=1)[:, None]  # (N, 1, 2M, L)
    whole = length // block
    if whole:   # splitting the last axis of a slice is a view: written in place
        np.matmul(coef_ri[:, :, :whole], inner_ri,
                  out=out[:, :, :whole * block].reshape(n_s, p, whole, block))
    if whole < nb:
        out[:, :, whole * block:] = (coef_ri[:, :, whole:] @ inner_ri)[:, :, 0,
                                                                      :length - whole * block]
