"""Tyre inflation pressure → vertical stiffness, and the contact length.

Laws (all anchored at the vehicle's nominal stiffness ``k_t,nom`` at ``p_nom``):

* :class:`MagicFormula` (default): the pressure term of the Magic Formula 6.1/6.2 tyre model,
  Besselink, Schmeitz & Pacejka (2010), Vehicle System Dynamics 48:S1, 337–352:
  ``k_t(p) = k_t,nom · (1 + p_Fz1 · (p − p_nom) / p_nom)``, with ``p_Fz1 = 0.7097`` from TNO's
  published example tyre file (205/60R15).
* :class:`Proportional`: ``k_t ∝ p`` (the Magic Formula term with ``p_Fz1 = 1``).
* :class:`MeasuredTable`: a user's measured (pressure, stiffness) pairs, linearly interpolated,
  an error outside the measured range.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

P_MAX_BAR = 6.0
"""Highest accepted inflation pressure (bar, gauge). Passenger-car tyres are rated for at most
about 3.5–4.5 bar (ETRTO); above 6 bar a value is a typing error, not a tyre."""


def check_pressures(pressure_bar: np.ndarray | float, *, field: str = "pressure_bar") -> np.ndarray:
    """Validate gauge pressures in bar: finite, > 0 and ≤ :data:`P_MAX_BAR`; returns an array."""
    p = np.asarray(pressure_bar, dtype=float)
    bad = ~np.isfinite(p) | (p <= 0) | (p > P_MAX_BAR)
    if np.any(bad):
        value = p[bad].flat[0] if p.ndim else float(p)
        raise InputError(f"{field}: tyre pressure must be > 0 and ≤ {P_MAX_BAR:g} bar, "
                         f"got {value!r}")
    return p


@dataclass(frozen=True)
class MagicFormula:
    """Magic Formula 6.1 pressure term; ``p_fz1`` is PFZ1 (dimensionless), default 0.7097."""

    p_fz1: float = 0.7097

    def __post_init__(self) -> None:
        if not np.isfinite(self.p_fz1) or self.p_fz1 < 0 or self.p_fz1 > 5:
            raise InputError(f"MagicFormula.p_fz1 must be between 0 and 5, got {self.p_fz1!r}")

    def factor(self, pressure_bar: np.ndarray, p_nom_bar: float) -> np.ndarray:
        """k_t(p) / k_t,nom: ``1 + p_fz1 · (p − p_nom) / p_nom``, dimensionless.

        Args:
            pressure_bar: gauge pressures p (bar), any shape; not range-checked here.
            p_nom_bar: nominal gauge pressure p_nom (bar) at which the factor is 1.

        Returns:
            The factor, shape of ``pressure_bar``. Raises :class:`~fullcar.FullCarInputError`
            where it would be ≤ 0 (a stiffness that is not positive).
        """
        f = 1.0 + self.p_fz1 * (pressure_bar - p_nom_bar) / p_nom_bar
        if np.any(f <= 0):
            raise InputError(f"MagicFormula with p_Fz1 = {self.p_fz1:g}: a pressure of "
                             f"{np.min(pressure_bar):g} bar gives a non-positive tyre stiffness")
        return f

    def stiffness(self, pressure_bar: np.ndarray, kt_nom: np.ndarray, p_nom_bar: float
                  ) -> np.ndarray:
        """Tyre vertical stiffness (N/m); broadcasts ``pressure_bar`` against ``kt_nom``.

        Args:
            pressure_bar: gauge pressures (bar), any shape; each > 0 and ≤ :data:`P_MAX_BAR`.
            kt_nom: nominal stiffnesses (N/m), the stiffness at ``p_nom_bar``, e.g. shape (4,).
            p_nom_bar: nominal gauge pressure (bar).

        Returns:
            ``kt_nom · factor(pressure_bar, p_nom_bar)`` (N/m), the broadcast shape.
        """
        p = check_pressures(pressure_bar)
        return np.asarray(kt_nom, dtype=float) * self.factor(p, p_nom_bar)


@dataclass(frozen=True)
class Proportional(MagicFormula):
    """k_t ∝ p: the Magic Formula term with ``p_fz1 = 1`` (at 1.5 bar: 0.652 · k_t,nom)."""

    p_fz1: float = 1.0


@dataclass(frozen=True)
class MeasuredTable:
    """Measured (pressure in bar, stiffness in N/m) pairs for one tyre, interpolated linearly.

    The table's shape is what is used: ``k_t = kt_nom · table(p) / table(p_nom)``, so one table
    serves both axles and ``kt_nom`` (Table 1's ktf, ktr) stays the stiffness at ``p_nom``.
    ``p_nom`` must lie inside the measured range.
    """

    pressures_bar: tuple[float, ...]
    """Measured gauge pressures (bar), shape (P,) with P ≥ 2, strictly increasing."""
    stiffnesses: tuple[float, ...]
    """Measured vertical stiffnesses (N/m), shape (P,), each > 0: one per pressure."""

    def __post_init__(self) -> None:
        p = np.asarray(self.pressures_bar, dtype=float)
        k = np.asarray(self.stiffnesses, dtype=float)
        if p.ndim != 1 or p.shape != k.shape or p.size < 2:
            raise InputError("MeasuredTable: need at least two (pressure, stiffness) pairs of "
                             f"equal length, got {p.size} pressures and {k.size} stiffnesses")
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(k))):
            raise InputError("MeasuredTable: pressures and stiffnesses must be finite numbers")
        if np.any(np.diff(p) <= 0):
            raise InputError("MeasuredTable: pressures must be strictly increasing, got "
                             f"{list(p)}")
        if np.any(k <= 0):
            raise InputError(f"MeasuredTable: stiffnesses must be > 0 N/m, got {list(k)}")
        object.__setattr__(self, "pressures_bar", tuple(float(x) for x in p))
        object.__setattr__(self, "stiffnesses", tuple(float(x) for x in k))

    def _interp(self, pressure_bar: np.ndarray) -> np.ndarray:
        lo, hi = self.pressures_bar[0], self.pressures_bar[-1]
        p = np.asarray(pressure_bar, dtype=float)
        if np.any((p < lo) | (p > hi)):
            bad = p[(p < lo) | (p > hi)].flat[0]
            raise InputError(f"MeasuredTable: pressure {bad:g} bar is outside the measured range "
                             f"{lo:g}–{hi:g} bar")
        return np.interp(p, self.pressures_bar, self.stiffnesses)

    def factor(self, pressure_bar: np.ndarray, p_nom_bar: float) -> np.ndarray:
        """k_t(p) / k_t(p_nom) from the table, dimensionless.

        Args:
            pressure_bar: gauge pressures p (bar), any shape, inside the measured range.
            p_nom_bar: nominal gauge pressure p_nom (bar), inside the measured range.

        Returns:
            The ratio, shape of ``pressure_bar``. A pressure outside ``pressures_bar``'s range
            raises :class:`~fullcar.FullCarInputError`.
        """
        return self._interp(pressure_bar) / self._interp(np.asarray(p_nom_bar))

    def stiffness(self, pressure_bar: np.ndarray, kt_nom: np.ndarray, p_nom_bar: float
                  ) -> np.ndarray:
        """Tyre stiffness (N/m): the table's ratio to its nominal value times ``kt_nom``.

        Args:
            pressure_bar: gauge pressures (bar), any shape; each > 0, ≤ :data:`P_MAX_BAR` and
                inside the measured range.
            kt_nom: nominal stiffnesses (N/m), the stiffness at ``p_nom_bar``, e.g. shape (4,).
            p_nom_bar: nominal gauge pressure (bar), inside the measured range.

        Returns:
            ``kt_nom · factor(pressure_bar, p_nom_bar)`` (N/m), the broadcast shape.
        """
        p = check_pressures(pressure_bar)
        return np.asarray(kt_nom, dtype=float) * self.factor(p, p_nom_bar)


TyreLaw = MagicFormula | MeasuredTable


def tyre_stiffness(pressure_bar: np.ndarray | float, kt_nom: np.ndarray | float,
                   *, p_nom_bar: float = 2.3, law: TyreLaw | None = None) -> np.ndarray:
    """Tyre vertical stiffness (N/m) at the given gauge pressures (bar).

    ``pressure_bar`` and ``kt_nom`` broadcast (e.g. (N, 4) against (4,)). ``law`` defaults to
    :class:`MagicFormula`. At 1.5 bar, Table 1's 182470 N/m becomes 137 437 N/m (×0.753).

    Args:
        pressure_bar: gauge pressures (bar), e.g. shape (N, 4); each > 0 and ≤ :data:`P_MAX_BAR`.
        kt_nom: nominal tyre stiffnesses (N/m) at ``p_nom_bar``, e.g. shape (4,).
        p_nom_bar: nominal gauge pressure (bar) at which the stiffness is ``kt_nom``; default
            2.3 bar.
        law: the pressure–stiffness law (:class:`MagicFormula`, :class:`Proportional` or
            :class:`MeasuredTable`); default :class:`MagicFormula`.

    Returns:
        Stiffnesses (N/m), the broadcast shape of ``pressure_bar`` and ``kt_nom``.
    """
    return (law or MagicFormula()).stiffness(np.asarray(pressure_bar, dtype=float),
                                             np.asarray(kt_nom, dtype=float), p_nom_bar)


@dataclass(frozen=True)
class ContactPatch:
    """Contact-patch road smoothing: a moving average over the contact length.

    The contact half-length follows the MF-Swift 6.1 formula (Besselink et al. 2010;
    Schmeitz, PhD thesis, TU Delft 2004):
    ``a = R0 · (q_ra2 · ρ/R0 + q_ra1 · sqrt(ρ/R0))`` with tyre deflection ``ρ = F_z / k_t``,
    so a softer (under-inflated) tyre has a longer patch. ``q_ra1 = 0.671`` and
    ``q_ra2 = 0.733`` are TNO's example-file values; ``unloaded_radius`` R0 (m) defaults to
    0.29 m (a 175/65 R14 tyre, the 2003 Polo's size). At Table 1's front load and stiffness
    the contact length 2a is ≈ 0.14 m, inside Pacejka's 0.13–0.15 m for such a car.
    """

    unloaded_radius: float = 0.29
    q_ra1: float = 0.671
    q_ra2: float = 0.733

    def __post_init__(self) -> None:
        for name in ("unloaded_radius", "q_ra1", "q_ra2"):
            v = getattr(self, name)
            if not np.isfinite(v) or v <= 0:
                raise InputError(f"ContactPatch.{name} must be > 0, got {v!r}")

    def contact_length(self, load: np.ndarray, kt: np.ndarray) -> np.ndarray:
        """Contact length 2a (m) for vertical load (N) and tyre stiffness (N/m), broadcasting.

        Args:
            load: vertical wheel load F_z (N), any shape.
            kt: tyre vertical stiffness k_t (N/m), broadcasting against ``load``.

        Returns:
            2a (m), the broadcast shape, with deflection ρ = load / kt (m).
        """
        rho = np.asarray(load, dtype=float) / np.asarray(kt, dtype=float)
        r0 = self.unloaded_radius
        return 2.0 * r0 * (self.q_ra2 * rho / r0 + self.q_ra1 * np.sqrt(rho / r0))
