"""``fullcar events`` and ``fullcar estimate``: a measured drive from the command line.

    fullcar events drive.csv [import options] [-o events.csv]
    fullcar estimate drive.csv --speed-kmh 13 --bump-height 0.02 [--wheels FL FR]
                     [--fit speed bump_height] [--all-crossings] [--noise 0.05 --rate 100]

Both read the file as :func:`fullcar.read_recording` does (the same options), say what the
importer guessed, and print plain tables; user text (file and column names) is printed
through :func:`fullcar.export.terminal_safe`.
"""

from __future__ import annotations

import argparse
from typing import Any

from ..export import csv_writer, terminal_safe
from ..model.road import BUMP_SHAPES, Bump
from ..model.vehicle import CORNERS, Vehicle
from ..recordings.events import search_events
from ..recordings.recording import ReadOptions, Recording, read_with_options
from ..simulation import DEFAULT_SPEED_KMH, Scenario
from .calibrate import add_vehicle_option

EVENT_COLUMNS = ("t_s", "t_rear_s", "speed_kmh", "peak_ms2", "energy", "confidence")


def add_drive_commands(sub: Any) -> None:
    """The ``events`` and ``estimate`` subcommands on the CLI's subparsers."""
    e = sub.add_parser("events", help="find the bump crossings in a recording",
                       description="Read a recording and list its bump crossings "
                       "(fullcar.find_events): time, speed from the axle delay, peak.")
    _import_options(e)
    e.add_argument("-o", "--output", help="CSV file for the crossings")
    e.set_defaults(func=_events)
    s = sub.add_parser("estimate", help="fit tyre pressures (and the drive) to a recording",
                       description="Fit the chosen wheels' pressures and the drive's speed "
                       "(and, with --fit, the bump) so the simulated body_acc_FL matches the "
                       "recording; print the estimates with 95 % intervals, the noise floor, "
                       "and how small a drop such a drive reveals.")
    _import_options(s)
    s.add_argument("--wheels", nargs="+", choices=CORNERS, default=["FL"])
    s.add_argument("--fit", nargs="*", choices=("speed", "bump_height", "bump_length"),
                   default=["speed"], help="drive parameters fitted with the pressures")
    s.add_argument("--all-crossings", action="store_true",
                   help="fit every crossing found together (default: the one found by "
                   "cross-correlation)")
    s.add_argument("--pressures", type=float, nargs=4, metavar=("FL", "FR", "RL", "RR"),
                   default=[2.3] * 4, help="bar: the start and the other wheels' values")
    s.add_argument("--speed-kmh", type=float, default=DEFAULT_SPEED_KMH)
    s.add_argument("--bump-shape", choices=BUMP_SHAPES, default="half-sine")
    s.add_argument("--bump-height", type=float, default=0.05, help="m")
    s.add_argument("--bump-length", type=float, default=0.45, help="m")
    add_vehicle_option(s, "the car, e.g. one fullcar calibrate made")
    s.set_defaults(func=_estimate)


def _import_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("recording", help="CSV/TXT recording")
    p.add_argument("--time-column", default=None)
    p.add_argument("--column", default=None, help="the vertical acceleration column")
    p.add_argument("--unit", default=None, help="m/s², g, mg, mV or V")
    p.add_argument("--fs", type=float, default=None, help="Hz, for a file without a clock")
    p.add_argument("--vertical", choices=("auto", "axis", "gravity"), default="auto")


def _read(args: argparse.Namespace) -> Recording:
    options = ReadOptions.from_mapping({"time_column": args.time_column,
                                        "column": args.column, "unit": args.unit,
                                        "fs": args.fs, "vertical": args.vertical})
    rec = read_with_options(args.recording, options)
    print(terminal_safe(f"{rec.name}: {rec.duration:.2f} s at {rec.fs:.6g} Hz, vertical "
                        f"acceleration from '{rec.acc_column}'"))
    for w in rec.warnings:
        print(terminal_safe(f"  - {w}"))
    return rec


def _events(args: argparse.Namespace) -> int:
    rec = _read(args)
    found = search_events(rec)
    print(f"{len(found.events)} crossing(s); noise level {found.noise_rms:.3g} m/s², "
          f"threshold {found.threshold:.3g} m/s² ({found.band_hz[0]:g}–{found.band_hz[1]:g} Hz)")
    print(f"{'#':>3} {'time (s)':>9} {'rear (s)':>9} {'speed (km/h)':>13} {'peak (m/s²)':>12}"
          f" {'confidence':>11}")
    rows = []
    for k, ev in enumerate(found.events, start=1):
        rear = f"{ev.t_rear:.3f}" if ev.t_rear is not None else "—"
        speed = f"{ev.speed_kmh:.2f}" if ev.speed_kmh is not None else "—"
        print(f"{k:>3} {ev.t:>9.3f} {rear:>9} {speed:>13} {ev.peak:>12.3f} "
              f"{ev.confidence:>11.2f}")
        rows.append([ev.t, ev.t_rear, ev.speed_kmh, ev.peak, ev.energy, ev.confidence])
    if args.output:
        with open(args.output, "w", newline="", encoding="utf-8") as fh:
            writer = csv_writer(fh)
            writer.writerow(EVENT_COLUMNS)
            writer.writerows([["" if v is None else v for v in row] for row in rows])
        print(f"→ {terminal_safe(args.output)}")
    return 0


def _estimate(args: argparse.Namespace) -> int:
    from ..estimation.detectability import detectability
    from ..estimation.estimate import estimate_pressures
    from .calibrate import load_car

    rec = _read(args)
    vehicle, car = load_car(args.vehicle, args.data_dir) if args.vehicle else (Vehicle(), None)
    base = Scenario(vehicle=vehicle, pressures=tuple(args.pressures), speed_kmh=args.speed_kmh,
                    road=Bump(shape=args.bump_shape, height=args.bump_height,
                              length=args.bump_length))
    est = estimate_pressures(rec, base, wheels=args.wheels, fit=tuple(args.fit),
                             events="all" if args.all_crossings else None, car=car)
    print(terminal_safe(f"car: {est.car}"))
    print(f"fitted on {est.events_used} crossing(s); residual RMS {est.residual_rms:.3g} m/s²"
          + (f", {est.misfit:.2f}× the noise floor of {est.noise_rms:.3g} m/s²"
             if est.misfit is not None and est.noise_rms is not None else ""))
    for w, e in est.estimates.items():
        print(f"  {w}: {e.value:.3f} bar (95 %: {e.interval[0]:.3f}–{e.interval[1]:.3f})")
    for k, v in enumerate(est.speeds, start=1):
        print(f"  speed #{k}: {v.value:.2f} km/h (95 %: {v.interval[0]:.2f}–{v.interval[1]:.2f})")
    for name, v in est.drive.items():
        print(f"  {name.replace('_', ' ')}: {1000 * v.value:.1f} mm (95 %: "
              f"{1000 * v.interval[0]:.1f}–{1000 * v.interval[1]:.1f})")
    for w in est.warnings:
        print(terminal_safe(f"  ! {w}"))
    if est.noise_rms:
        d = detectability(est.scenario, wheel=args.wheels[0], noise_rms=est.noise_rms,
                          fs=min(rec.fs, 1000.0), events=est.events_used)
        regs = ", ".join(f"{k} {v:.2f} bar ({'revealed' if d.reveals(k) else 'not'})"
                         for k, v in d.thresholds_bar.items())
        print(f"detectable drop in {d.wheel} at this drive's noise: {d.min_drop_bar:.3f} bar "
              f"(95 % confidence and power); thresholds: {regs}")
    return 0
