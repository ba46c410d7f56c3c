"""Reproduce the seed's study: Table 3's cases A–D, energy deltas beside the reported ones.

Run ``fullcar reproduce`` (or ``python -m fullcar.seed.reproduce``). Every setting the seed leaves
open is printed with the value used; change them with the options (``--help``).
"""

from __future__ import annotations

import argparse

import numpy as np

from ..analysis.metrics import DEFAULT_LOW_BAND_HZ, energy_table
from ..model.road import BUMP_SHAPES, Bump
from ..model.tyre import MagicFormula, Proportional
from ..model.vehicle import Vehicle
from ..simulation import DEFAULT_SPEED_KMH, Scenario, simulate
from ..solver.contact import ContactModel
from .cases import table3_cases
from .explorer import NEAR_PCT, explorer_markdown, seed_explorer


def table3_report(speed_kmh: float = DEFAULT_SPEED_KMH, bump: Bump | None = None,
                  signal: str = "body_acc_FL", fs: float = 1000.0,
                  low_band_hz: float = DEFAULT_LOW_BAND_HZ, drive: str = "RHD",
                  tyre_law=None, vehicle: Vehicle | None = None,
                  contact: ContactModel = "unilateral") -> list[dict]:
    """Rows for cases A–D: the model's energies and deltas and the seed's reported delta.

    ``contact``: ``"unilateral"`` (a tyre that only pushes, the default) or ``"linear"`` (the
    seed's tyre). Each row also says whether a wheel left the road and for how long (ms, the
    longest of the four wheels)."""
    cases = table3_cases(drive)
    law = tyre_law or MagicFormula()
    sc = [Scenario(vehicle=vehicle or Vehicle(), pressures=c.pressures, speed_kmh=speed_kmh,
                   road=bump or Bump(), tyre_law=law, name=c.label, contact=contact)
          for c in cases]
    r = simulate(sc, fs=fs, outputs=[signal])
    rows = energy_table(r[signal], r.fs, [c.label for c in cases], low_band_hz=low_band_hz)
    for row, case, lifted, airborne in zip(rows, cases, r.lifted, r.airborne_s):
        row["description"] = case.description
        row["reported_delta_pct"] = case.reported_delta_pct
        row["lift_off"] = bool(lifted)
        row["airborne_ms"] = float(1000 * airborne.max())
        row["contact"] = contact
    return rows


def speed_sweep(speeds_kmh, **kwargs) -> dict[float, list[dict]]:
    """:func:`table3_report` at several speeds (the sign of the effect depends on speed)."""
    return {float(v): table3_report(speed_kmh=float(v), **kwargs) for v in speeds_kmh}


def _fmt(v: float | None) -> str:
    return "—" if v is None else f"{v:+.1f} %"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="fullcar reproduce", description=__doc__.split("\n")[0])
    ap.add_argument("--speed-kmh", type=float, default=DEFAULT_SPEED_KMH)
    ap.add_argument("--speeds-kmh", type=float, nargs="*", default=[5, 10, 15, 20, 30, 40])
    ap.add_argument("--bump-shape", choices=BUMP_SHAPES, default="half-sine")
    ap.add_argument("--bump-height", type=float, default=0.05, help="m")
    ap.add_argument("--bump-length", type=float, default=0.45, help="m")
    ap.add_argument("--signal", default="body_acc_FL")
    ap.add_argument("--fs", type=float, default=1000.0, help="Hz")
    ap.add_argument("--low-band-hz", type=float, default=DEFAULT_LOW_BAND_HZ)
    ap.add_argument("--drive", choices=("RHD", "LHD"), default="RHD")
    ap.add_argument("--tyre-law", choices=("magic-formula", "proportional"),
                    default="magic-formula")
    args = ap.parse_args(argv)
    bump = Bump(shape=args.bump_shape, height=args.bump_height, length=args.bump_length)
    law = MagicFormula() if args.tyre_law == "magic-formula" else Proportional()
    kw = dict(bump=bump, signal=args.signal, fs=args.fs, low_band_hz=args.low_band_hz,
              drive=args.drive, tyre_law=law)
    print("Settings the seed leaves open (docs/model.md, erratum 5):")
    print(f"  speed {args.speed_kmh:g} km/h; bump {bump.shape}, {bump.height:g} m high, "
          f"{bump.length:g} m long, {bump.width:g} m wide; fs {args.fs:g} Hz; signal "
          f"{args.signal}; low band 0–{args.low_band_hz:g} Hz; tyre law {law}; "
          f"{args.drive} (driver's wheel {'FR' if args.drive == 'RHD' else 'FL'}); "
          "vehicle Table 1; point contact")
    print()
    uni = table3_report(speed_kmh=args.speed_kmh, contact="unilateral", **kw)
    lin = table3_report(speed_kmh=args.speed_kmh, contact="linear", **kw)
    print("Table 3 at the speed above: the model with a tyre that only pushes (unilateral, the "
          "default) and with the seed's linear tyre, beside the seed's reported change:")
    print()
    print("| case | pressures | energy, unilateral (m/s²)²·s | Δ unilateral | Δ low band "
          "unilateral | longest flight | energy, linear | Δ linear | seed reported Δ |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for u_row, l_row, case in zip(uni, lin, table3_cases(args.drive)):
        p = "/".join(f"{x:g}" for x in case.pressures)
        base = u_row["case"] == "A"
        print(f"| {u_row['case']} {u_row['description']} | {p} | {u_row['energy']:.4g} | "
              f"{_fmt(None if base else u_row['delta_pct'])} | "
              f"{_fmt(None if base else u_row['delta_low_pct'])} | "
              f"{u_row['airborne_ms']:.0f} ms | {l_row['energy']:.4g} | "
              f"{_fmt(None if base else l_row['delta_pct'])} | "
              f"{_fmt(u_row['reported_delta_pct'])} |")
    if any(r["lift_off"] for r in uni):
        print("\nThe wheels leave the road over this bump (longest flight in the table); the "
              "unilateral rows follow them off the road, the linear rows let the tyre pull.")
    print()
    print("Energy change of the full band against case A, by speed (unilateral | linear):")
    print("| speed km/h | B | C | D | B linear | C linear | D linear |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    speeds = np.asarray(args.speeds_kmh)
    by_speed_lin = speed_sweep(speeds, contact="linear", **kw)
    for v, rs in speed_sweep(speeds, contact="unilateral", **kw).items():
        print(f"| {v:g} | " + " | ".join(_fmt(r["delta_pct"]) for r in rs[1:]) + " | "
              + " | ".join(_fmt(r["delta_pct"]) for r in by_speed_lin[v][1:]) + " |")
    print()
    print(f"Seed explorer at {args.speed_kmh:g} km/h: each variant changes one assumption "
          "(fullcar/seed/explorer.py); 'near the seed' marks deltas within ±"
          f"{NEAR_PCT:g} points of the seed's (either tyre):")
    print()
    print(explorer_markdown(seed_explorer(speed_kmh=args.speed_kmh, fs=args.fs,
                                          drive=args.drive), args.drive), end="")
    print("\nThe model is not tuned to the seed's figures; see README, 'Reproducing the seed'.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
