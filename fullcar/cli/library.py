"""``fullcar library``: the recordings library and its named cars from the shell."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import InputError
from ..export import terminal_safe
from .output import check_output, shell_user


def _library(args: argparse.Namespace) -> int:
    import json

    from ..recordings.store import TRASH_DAYS, RecordingStore
    if args.action.startswith("car"):
        return _library_cars(args)
    store = RecordingStore(args.data_dir)
    if store.notice:
        print(f"fullcar library: {terminal_safe(store.notice)}", file=sys.stderr)
    if args.action == "check":
        result = store.check()
        print(f"{store.path}: {result}")
        return 0 if result == "ok" else 1
    if args.action == "recover":
        recovered, lost = store.recover(args.file)
        from ..recordings.cars import CarStore

        cars, cars_lost = CarStore(args.data_dir).recover(args.file, who=shell_user())
        print(terminal_safe(f"{args.file}: {recovered} recording(s) recovered into "
                            f"{store.path}, {lost} unreadable; {cars} car(s) recovered, "
                            f"{cars_lost} unreadable or named in this library already"))
        return 0
    if args.action == "list":
        for e in store.list(text=args.filter, case=args.case):
            print(terminal_safe(
                f"#{e.id}\t{e.name}\t{e.summary.get('duration_s', 0):.2f} s at "
                f"{e.summary.get('fs', 0):g} Hz\t{json.dumps(e.metadata, ensure_ascii=False)}"))
    elif args.action == "add":
        meta = dict(kv.split("=", 1) for kv in args.meta or [])
        for path in args.files:
            p = Path(path)
            try:
                data = p.read_bytes()
            except OSError as exc:
                raise InputError(f"{p}: cannot read ({exc.strerror})") from None
            entry, added = store.add(p.name, data, metadata=meta)
            print(terminal_safe(f"#{entry.id} {entry.name}: "
                                f"{'added' if added else 'already in the library'}"))
    elif args.action == "export":
        data = store.original(args.id)
        check_output(args.output, args.force).write_bytes(data)
        print(f"#{args.id}: {len(data):,} bytes, exactly as uploaded → {args.output}")
    elif args.action == "delete":
        store.delete(args.id, who=shell_user())
        print(f"#{args.id} moved to the trash (kept {TRASH_DAYS:g} days; `fullcar library "
              f"restore {args.id}` brings it back)")
    elif args.action == "restore":
        entry = store.restore(args.id, who=shell_user())
        print(terminal_safe(f"#{entry.id} {entry.name}: restored"))
    elif args.action == "trash":
        for e, at, who in store.trash():
            print(terminal_safe(f"#{e.id}\t{e.name}\tdeleted {at} by {who}"))
        from ..recordings.cars import CarStore
        for car, at, who in CarStore(args.data_dir).trash():
            print(terminal_safe(f"car\t{car.name}\tdeleted {at} by {who} (`fullcar library "
                                "car-restore NAME` brings it back)"))
    print(f"(library: {store.path})", file=sys.stderr)
    return 0


def _library_cars(args: argparse.Namespace) -> int:
    """`fullcar library cars | car-add | car-export | car-delete | car-restore`."""
    from ..recordings.cars import MAX_CAR_JSON_BYTES, CarStore, file_origin
    from ..recordings.store import TRASH_DAYS
    store = CarStore(args.data_dir)
    if store.notice:
        print(f"fullcar library: {terminal_safe(store.notice)}", file=sys.stderr)
    if args.action == "cars":
        for car in store.list():
            print(terminal_safe(f"{car.name}\t{car.words}\tadded {car.added_at} by "
                                f"{car.added_by}"))
    elif args.action == "car-add":
        p = Path(args.file)
        try:
            with p.open("rb") as fh:   # no more than a car may hold (CarStore.add says so)
                data = fh.read(MAX_CAR_JSON_BYTES + 1)
        except OSError as exc:
            raise InputError(f"{p}: cannot read ({exc.strerror})") from None
        car = store.add(args.name, data, origin=file_origin(p.name, data), who=shell_user(),
                        replace=args.replace)
        print(terminal_safe(f"{car.words}: added (#{car.id})"))
    elif args.action == "car-export":
        text = store.vehicle_file(args.name)
        check_output(args.output, args.force).write_text(text, encoding="utf-8")
        print(terminal_safe(f"'{store.car(args.name).name}' → {args.output} (vehicle JSON)"))
    elif args.action == "car-delete":
        store.delete(args.name, who=shell_user())
        print(terminal_safe(f"car '{args.name}' moved to the trash (kept {TRASH_DAYS:g} days; "
                            f"`fullcar library car-restore` brings it back)"))
    elif args.action == "car-restore":
        car = store.restore(args.name, who=shell_user())
        print(terminal_safe(f"car '{car.name}': restored"))
    print(f"(library: {store.path})", file=sys.stderr)
    return 0


def add_library_parser(sub: argparse._SubParsersAction) -> None:
    """`fullcar library list | add | export | delete | restore | trash | check | recover`,
    and its named cars: `cars | car-add | car-export | car-delete | car-restore`."""
    lib = sub.add_parser("library", help="the recordings library (list, add, export, delete, "
                         "restore, trash, check, recover) and its named cars (cars, car-add, "
                         "car-export, car-delete, car-restore)",
                         description="The shared recordings library the dashboard uses, in "
                         "$FULLCAR_DATA_DIR (default ~/.local/share/fullcar), with the cars "
                         "kept by name (fullcar calibrate --save-as, the Calibrate card).")
    lib.add_argument("--data-dir", default=None, help="the library's folder")
    lsub = lib.add_subparsers(dest="action", required=True)
    ls = lsub.add_parser("list", help="list the recordings")
    ls.add_argument("--filter", default=None, help="text in the name or metadata")
    ls.add_argument("--case", default=None, help="Table 3 case A–D")
    la = lsub.add_parser("add", help="store recordings (original bytes kept)")
    la.add_argument("files", nargs="+")
    la.add_argument("--meta", action="append", metavar="FIELD=VALUE",
                    help="test metadata: date, vehicle, pressure_FL…RR, speed_kmh, bump, case, "
                    "notes (repeatable)")
    le = lsub.add_parser("export", help="write a recording's original bytes")
    le.add_argument("id", type=int)
    le.add_argument("-o", "--output", required=True)
    le.add_argument("--force", action="store_true", help="overwrite an existing file")
    ld = lsub.add_parser("delete", help="move a recording to the trash (restorable)")
    ld.add_argument("id", type=int)
    lt = lsub.add_parser("restore", help="take a recording out of the trash")
    lt.add_argument("id", type=int)
    lsub.add_parser("trash", help="list the trash (who deleted what, when)")
    lsub.add_parser("check", help="SQLite's integrity check of the library (exit 1 if damaged)")
    lr = lsub.add_parser("recover", help="copy the readable rows of a damaged library file "
                         "(one set aside as recordings.sqlite.damaged-…) into the library")
    lr.add_argument("file")
    lsub.add_parser("cars", help="list the library's named cars (where each came from, who "
                    "added it when)")
    lca = lsub.add_parser("car-add", help="keep a vehicle JSON file in the library as a named "
                          "car (fullcar calibrate --save-as keeps a calibrated one)")
    lca.add_argument("name")
    lca.add_argument("file", help="vehicle JSON")
    lca.add_argument("--replace", action="store_true",
                     help="replace a car of that name (the old one goes to the trash)")
    lce = lsub.add_parser("car-export", help="write a library car as vehicle JSON (fullcar "
                          "estimate --vehicle FILE names it as the library does)")
    lce.add_argument("name")
    lce.add_argument("-o", "--output", required=True)
    lce.add_argument("--force", action="store_true", help="overwrite an existing file")
    lcd = lsub.add_parser("car-delete", help="move a named car to the trash (restorable)")
    lcd.add_argument("name")
    lcr = lsub.add_parser("car-restore", help="take a named car out of the trash (its newest "
                          "deletion)")
    lcr.add_argument("name")
    lib.set_defaults(func=_library)
