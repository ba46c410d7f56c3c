"""The seed explorer: which assumption would bring the model near the seed's reported figures?

The seed (Hamed et al.) reports that a front tyre at 1.5 bar raises the front-left body
acceleration's energy by +30.5 % (passenger wheel, B), +27 % (driver wheel, C) and +28.2 % (both
front, D). This model, with its documented defaults, finds the opposite sign. Each *variant*
changes one assumption the seed leaves open or states loosely (docs/model.md, "What the model says
about the seed's claim") and reruns Table 3; the table says which variants come within
:data:`NEAR_PCT` points of the seed's figures. Defaults never change to match the seed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..analysis.metrics import signal_energy
from ..model.equations import SIGNALS
from ..model.road import Bump
from ..model.tyre import ContactPatch
from ..model.vehicle import Vehicle
from ..simulation import DEFAULT_SPEED_KMH, Scenario, simulate
from .cases import table3_cases

NEAR_PCT = 5.0
"""A variant's delta is "near" the seed's when within this many percentage points."""

SPEED_HUMP = Bump(shape="half-sine", height=0.075, length=3.7)
"""A long round-top speed hump, 75 mm × 3.7 m (the UK's common road hump; Highways (Road
Humps) Regulations 1999 allow 25–100 mm high, at least 0.9 m long)."""

SEED_BAND_HZ = (0.5, 5.0)


@dataclass(frozen=True)
class Variant:
    """One assumption changed against the defaults.

    ``name`` and ``description`` in words; ``change`` maps a default scenario to the variant's;
    ``signal`` is the analysed output, or ``"softened tyre deflection"`` for the deflection of
    the tyre(s) whose pressure each case lowers; ``band`` an energy band (Hz) or None.
    """

    name: str
    description: str
    change: Callable[[Scenario], Scenario] = lambda s: s
    signal: str = "body_acc_FL"
    band: tuple[float, float] | None = None


def _vehicle(**changes: float) -> Callable[[Scenario], Scenario]:
    return lambda s: s.with_(vehicle=s.vehicle.replace(**changes))


VARIANTS: tuple[Variant, ...] = (
    Variant("model defaults", "half-sine bump, body_acc_FL, full band, point contact"),
    Variant("contact patch", "the road averaged over the tyre's contact length",
            lambda s: s.with_(contact_patch=ContactPatch())),
    Variant("tyre damping 500 N·s/m", "published tyres' upper vertical damping, all wheels",
            _vehicle(ctf=500.0, ctr=500.0)),
    Variant("0.5–5 Hz band", "the energy inside 0.5–5 Hz only", band=SEED_BAND_HZ),
    Variant("wheel acceleration FL", "the front-left wheel's (unsprung) acceleration",
            signal="wheel_acc_FL"),
    Variant("suspension deflection FL", "the front-left suspension's deflection",
            signal="susp_defl_FL"),
    Variant("softened tyre's deflection", "the deflection of the tyre whose pressure is "
            "lowered (FL for B and D, FR for C)", signal="softened tyre deflection"),
    Variant("long speed hump", "a round-top hump 75 mm × 3.7 m instead of the seed's bump",
            lambda s: s.with_(road=SPEED_HUMP)),
    Variant("eq. (3) as printed", "the full track as the roll lever arm (Vehicle.roll_arm = "
            "1), as the seed's eq. (3) is printed", _vehicle(roll_arm=1.0)),
)


def seed_explorer(speed_kmh: float = DEFAULT_SPEED_KMH, fs: float = 1000.0,
                  drive: str = "RHD", vehicle: Vehicle | None = None,
                  variants: tuple[Variant, ...] = VARIANTS) -> list[dict]:
    """Table 3's deltas (%) for every variant beside the seed's, one row per variant, each
    with the unilateral tyre (the default) and with the seed's linear tyre.

    Each row: ``variant``, ``description``, ``delta`` and ``delta_linear`` {B, C, D} (%),
    ``near`` {B, C, D} (either tyre within :data:`NEAR_PCT` points of the seed's
    +30.5 / +27 / +28.2 %), ``lift_off`` (a wheel leaves the road in some case, unilateral).
    All variants' cases run in one batched simulate().
    """
    cases = table3_cases(drive)
    base = Scenario(vehicle=vehicle or Vehicle(), speed_kmh=speed_kmh)
    scenarios = [replace(variant.change(base), pressures=case.pressures, contact=contact,
                         name=f"{variant.name} {case.label} {contact}")
                 for contact in ("unilateral", "linear") for variant in variants
                 for case in cases]
    outputs = sorted({v.signal for v in variants if v.signal in SIGNALS}
                     | {f"tyre_defl_{c}" for c in ("FL", "FR")})
    r = simulate(scenarios, fs=fs, outputs=outputs)
    reported = {c.label: c.reported_delta_pct for c in cases[1:]
                if c.reported_delta_pct is not None}
    rows = []
    for k, variant in enumerate(variants):
        deltas = {}
        for m, contact in enumerate(("unilateral", "linear")):
            first = 4 * (m * len(variants) + k)
            energies = [float(signal_energy(r[_signal_of(variant, case)][first + j], r.fs,
                                            band=variant.band)) for j, case in enumerate(cases)]
            deltas[contact] = {c.label: 100 * (e / energies[0] - 1)
                               for c, e in zip(cases[1:], energies[1:])}
        near = {c: any(abs(d[c] - reported[c]) <= NEAR_PCT for d in deltas.values())
                for c in reported}
        rows.append({"variant": variant.name, "description": variant.description,
                     "delta": deltas["unilateral"], "delta_linear": deltas["linear"],
                     "near": near, "lift_off": bool(np.any(r.lift_off[4 * k:4 * k + 4]))})
    return rows


def _signal_of(variant: Variant, case) -> str:
    """The output a variant analyses for a case; the softened tyre's deflection follows the
    case (FL for B and D, FR for C)."""
    if variant.signal != "softened tyre deflection":
        return variant.signal
    soft = [c for c, p in zip(("FL", "FR"), case.pressures[:2]) if p < max(case.pressures)]
    return f"tyre_defl_{soft[0] if soft else 'FL'}"


def explorer_markdown(rows: list[dict], drive: str = "RHD") -> str:
    """The explorer's rows as a Markdown table, the seed's figures first."""
    cases = table3_cases(drive)[1:]
    head = ("| variant | " + " | ".join(f"Δ {c.label}" for c in cases) + " | "
            + " | ".join(f"Δ {c.label} linear tyre" for c in cases) + " | near the seed |\n")
    head += "|---|" + "---:|" * (2 * len(cases)) + "---|\n"
    seed = ("| **seed reported** | " + " | ".join(f"{c.reported_delta_pct:+.1f} %"
                                                 for c in cases) + " | " * len(cases)
            + " | |\n")
    body = ""
    for row in rows:
        near = [c.label for c in cases if row["near"][c.label]]
        body += (f"| {row['variant']} | "
                 + " | ".join(f"{row['delta'][c.label]:+.1f} %" for c in cases) + " | "
                 + " | ".join(f"{row['delta_linear'][c.label]:+.1f} %" for c in cases)
                 + f" | {', '.join(near) if near else '—'} |\n")
    return head + seed + body
