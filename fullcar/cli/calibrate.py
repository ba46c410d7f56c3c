"""``fullcar calibrate``: the car fitted to drives at known pressures, saved as vehicle JSON.

    fullcar calibrate a.csv b.csv --pressures 2.3 2.3 2.3 2.3 --mass 1250 -o mycar.json
            [--pressures FL FR RL RR per recording] [--fit auto | kf kr cf …]
            [--speed-kmh 15 --bump-height 0.03 …] [--vehicle base.json] [--all-crossings]
    fullcar estimate later.csv --vehicle mycar.json
    fullcar calibrate a.csv b.csv … --save-as "lab Polo" [--replace]
    fullcar estimate later.csv --vehicle "lab Polo"

The JSON is a vehicle file (:meth:`fullcar.Vehicle.load` reads it) with one more key,
``calibration``: what it was calibrated on, each fitted parameter with its 95 % interval, and
what the drives left undetermined; ``fullcar estimate --vehicle`` names the car from it.
``--save-as`` keeps the car in the library instead (or as well) (:class:`fullcar.CarStore`:
the recordings' names and SHA-256, the crossings, who and when); every ``--vehicle`` takes a
library car's name as well as a file (:func:`load_car`: an existing file wins).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..export import terminal_safe
from ..model.road import BUMP_SHAPES, Bump
from ..model.vehicle import Vehicle
from ..recordings.cars import CarStore, _check_name, calibrated_origin
from ..recordings.recording import ReadOptions, read_with_options
from ..simulation import DEFAULT_SPEED_KMH, Scenario


def add_calibrate_command(sub: Any) -> None:
    """The ``calibrate`` subcommand on the CLI's subparsers."""
    c = sub.add_parser("calibrate", help="fit the car to drives made at known pressures",
                       description="Fit the car's springs, dampers, tyres, inertias and "
                       "unsprung masses to recordings made at gauged pressures "
                       "(fullcar.calibrate); print each parameter with its 95 % interval "
                       "and what the drives cannot determine; save the car as vehicle JSON.")
    c.add_argument("recordings", nargs="+", help="CSV/TXT recordings")
    c.add_argument("--pressures", type=float, nargs=4, action="append",
                   metavar=("FL", "FR", "RL", "RR"),
                   help="bar, the gauged pressures: once for every recording, or once per "
                   "recording in their order (default 2.3 each)")
    c.add_argument("--mass", type=float, help="the sprung mass from a weighbridge, kg "
                   "(default the base car's: the overall scale is not observable)")
    c.add_argument("--fit", nargs="+", default=["auto"],
                   help="'auto' or parameter names (kf kr cf cr cf_rebound cr_rebound ktf ktr "
                   "Ip Ir mf mr)")
    c.add_argument("--all-crossings", action="store_true",
                   help="every crossing found in each recording (default: the one found by "
                   "cross-correlation)")
    c.add_argument("--speed-kmh", type=float, default=DEFAULT_SPEED_KMH,
                   help="a first guess; each crossing's speed is fitted")
    c.add_argument("--bump-shape", choices=BUMP_SHAPES, default="half-sine")
    c.add_argument("--bump-height", type=float, default=0.05, help="m")
    c.add_argument("--bump-length", type=float, default=0.45, help="m")
    add_vehicle_option(c, "the base car")
    c.add_argument("--column", default=None, help="the vertical acceleration column")
    c.add_argument("--unit", default=None, help="m/s², g, mg, mV or V")
    c.add_argument("--fs", type=float, default=None, help="Hz, for files without a clock")
    c.add_argument("-o", "--output", help="vehicle JSON for the calibrated car")
    c.add_argument("--save-as", metavar="NAME",
                   help="keep the calibrated car in the library ($FULLCAR_DATA_DIR) under this "
                   "name, with the recordings' names and SHA-256 and the crossings; then "
                   "fullcar estimate --vehicle NAME (a taken name is refused before fitting)")
    c.add_argument("--replace", action="store_true",
                   help="with --save-as: replace a library car of that name (the old one goes "
                   "to the trash)")
    c.set_defaults(func=_calibrate)


VEHICLE_HELP = ("a vehicle JSON file, or the name of a car in the library (fullcar library "
                "cars); where both exist, the file wins")


def add_vehicle_option(parser: argparse.ArgumentParser, what: str = "the car") -> None:
    """``--vehicle`` (a file or a library car's name: ``VEHICLE_HELP``) and ``--data-dir``
    (the library it names cars from) on a subcommand."""
    parser.add_argument("--vehicle", help=f"{what}: {VEHICLE_HELP} (default Table 1)")
    parser.add_argument("--data-dir", default=None,
                        help="the library's folder, for --vehicle NAME and --save-as "
                        "(default $FULLCAR_DATA_DIR, else the user's data folder)")


def load_car(spec: str, data_dir: str | None = None) -> tuple[Vehicle, str | None]:
    """The car a ``--vehicle`` names and, where known, the words naming it for estimates.

    ``spec`` is a vehicle JSON file (its ``calibration`` note, as ``fullcar calibrate -o`` or
    ``fullcar library car-export`` write it, names the car) or the name of a car in the
    library in ``data_dir`` (default ``$FULLCAR_DATA_DIR``). An existing file wins where both
    match (said on stderr); neither is an InputError naming ``spec``."""
    path = Path(spec)
    if path.is_file():
        try:
            also = CarStore(data_dir).find(spec)
        except (OSError, ValueError):
            also = None
        if also is not None:
            print(terminal_safe(f"note: --vehicle {spec}: the file was used, not the library's "
                                "car of that name"), file=sys.stderr)
        return _load_file(spec)
    found = CarStore(data_dir).find(spec)
    if found is None:
        names = ", ".join(f"'{c.name}'" for c in CarStore(data_dir).list()[:10]) or "none yet"
        raise InputError(f"{spec}: no such vehicle file, and no car of that name in the "
                         f"library (its cars: {names})")
    return found.vehicle, found.words


def _load_file(path: str) -> tuple[Vehicle, str | None]:
    """A vehicle JSON and, where ``fullcar calibrate`` wrote it, the words naming the car."""
    vehicle = Vehicle.load(path)
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return vehicle, None
    note = data.get("calibration") if isinstance(data, dict) else None
    return vehicle, (str(note["name"]) if isinstance(note, dict) and "name" in note else None)


def _calibrate(args: argparse.Namespace) -> int:
    from ..estimation.calibration import calibrate

    options = ReadOptions.from_mapping({"column": args.column, "unit": args.unit,
                                        "fs": args.fs})
    store = None
    if args.save_as is not None:   # a taken name is refused now, not after the fit
        store, name = CarStore(args.data_dir), _check_name(args.save_as)
        taken = store.find(name)
        if taken is not None and not args.replace:
            raise InputError(f"--save-as: a car named '{taken.name}' is in the library "
                             f"already (added {taken.added_at} by {taken.added_by}); choose "
                             "another name, or give --replace (the old one goes to the trash)")
    elif args.replace:
        raise InputError("--replace goes with --save-as NAME")
    recs = [read_with_options(p, options) for p in args.recordings]
    pressures = args.pressures or [[2.3] * 4]
    if len(pressures) not in (1, len(recs)):
        raise InputError(f"--pressures: given {len(pressures)} times for {len(recs)} "
                         "recordings; give it once, or once per recording")
    car = load_car(args.vehicle, args.data_dir)[0] if args.vehicle else Vehicle()
    if args.mass is not None:
        car = car.replace(ms=args.mass)
    base = Scenario(vehicle=car, pressures=tuple(pressures[0]), speed_kmh=args.speed_kmh,
                    road=Bump(shape=args.bump_shape, height=args.bump_height,
                              length=args.bump_length))
    scenarios = [base.with_(pressures=tuple(p)) for p in
                 (pressures if len(pressures) > 1 else pressures * len(recs))]
    fit = "auto" if args.fit == ["auto"] else args.fit
    cal = calibrate(recs, base, fit, scenarios=scenarios,
                    events="all" if args.all_crossings else None)
    print(terminal_safe(f"{cal.name}"))
    for row in cal.table():
        print(f"  {row['name']:>10}: {row['value']:.6g} (95 %: {row['low']:.6g}–"
              f"{row['high']:.6g}; base {row['base']:.6g}, {row['change_pct']:+.1f} %)")
    for k, v in enumerate(cal.speeds, start=1):
        print(f"  speed #{k}: {v.value:.2f} km/h")
    if cal.misfit is not None:
        print(terminal_safe("  " + cal.misfit.words("The calibrated model")))
    for w in [*cal.undetermined, *cal.warnings]:
        print(terminal_safe(f"  ! {w}"))
    if args.output:
        data: dict[str, Any] = cal.vehicle.to_dict()
        data["calibration"] = {"name": cal.name, "recordings": cal.recordings,
                               "crossings": cal.crossings, "parameters": cal.table(),
                               "undetermined": cal.undetermined}
        Path(args.output).write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        print(f"→ {terminal_safe(args.output)}")
    if store is not None:
        from .output import shell_user

        shas = [_sha256(p) for p in args.recordings]
        kept = store.add(args.save_as, cal.vehicle, origin=calibrated_origin(cal, shas),
                         who=shell_user(), replace=args.replace)
        print(terminal_safe(f"→ {kept.words} (#{kept.id}; fullcar estimate --vehicle "
                            f"'{kept.name}'; library: {store.path})"))
    return 0


def _sha256(path: str) -> str | None:
    """The SHA-256 of a recording file's bytes (what the recordings library keys it by)."""
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                digest.update(block)
    except OSError:
        return None
    return digest.hexdigest()
