"""The ``fullcar`` command: serve the dashboard, simulate from the shell, reproduce the seed."""

from __future__ import annotations

import argparse
import os
import secrets
import subprocess
import sys
from pathlib import Path

from .. import __version__
from ..analysis.metrics import DEFAULT_LOW_BAND_HZ, energy_table
from ..analysis.sweep import sweep_config
from ..errors import InputError
from ..export import csv_safe, csv_writer
from ..model.equations import SIGNALS
from ..model.road import BUMP_SHAPES, Bump
from ..model.vehicle import Vehicle
from ..simulation import DEFAULT_SPEED_KMH, Scenario, simulate
from ..solver.contact import CONTACT_MODELS
from .calibrate import add_calibrate_command, add_vehicle_option, load_car
from .drive import add_drive_commands
from .library import add_library_parser
from .output import check_output
from .server_options import WEBSOCKET_MAX_MESSAGE_BYTES

APP_DIR = Path(__file__).resolve().parents[2] / "app"


def _check_upload_limit(app: Path) -> None:
    """The dashboard's own check of ``$FULLCAR_UPLOAD_LIMIT_MB`` (``app/session/config.py``:
    the limit is the app's), run before the server starts so a bad value stops it with its
    message."""
    import importlib.util

    config = app / "session" / "config.py"
    spec = importlib.util.spec_from_file_location("fullcar_app_config", config)
    if spec is None or spec.loader is None:
        return
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.upload_limit_bytes()


def _serve(args: argparse.Namespace) -> int:
    app = Path(args.app_dir or os.environ.get("FULLCAR_APP_DIR", APP_DIR))
    if not (app / "main.py").is_file():
        print(f"fullcar serve: the dashboard is not at {app}; run from a source checkout "
              "(pip install -e .) or give --app-dir", file=sys.stderr)
        return 2
    cmd = [sys.executable, "-m", "panel", "serve", str(app), "--address", args.address,
           "--port", str(args.port), "--num-procs", str(args.num_procs), "--liveness",
           # A browser message (one upload chunk, a vehicle file) is at most this big; a
           # bigger one closes that connection instead of filling the server's memory.
           "--websocket-max-message-size", str(WEBSOCKET_MAX_MESSAGE_BYTES)]
    setup = app / "server_setup.py"
    if setup.is_file():   # headers, login throttle, closed routes (app/server/hardening.py)
        cmd += ["--setup", str(setup)]
    else:
        print(f"fullcar serve: {setup} is missing; serving without FullCar's hardening",
              file=sys.stderr)
    env_origins = [o.strip() for o in os.environ.get("FULLCAR_ALLOW_WEBSOCKET_ORIGIN",
                                                      "").split(",") if o.strip()]
    origins = args.allow_websocket_origin or env_origins or [f"localhost:{args.port}",
                                                              f"127.0.0.1:{args.port}"]
    for origin in origins:
        cmd += ["--allow-websocket-origin", origin]
    for flag, given in (("--basic-auth", args.basic_auth_on_argv),
                        ("--cookie-secret", args.cookie_secret_on_argv)):
        if given is not None:
            env_name = "FULLCAR_BASIC_AUTH" if flag == "--basic-auth" else "FULLCAR_COOKIE_SECRET"
            raise InputError(f"{flag}: a secret on the command line is readable by every user "
                             f"of the machine (ps); set {env_name} or use {flag}-file")
    _check_upload_limit(app)   # a bad FULLCAR_UPLOAD_LIMIT_MB stops the start, with its message
    env = dict(os.environ)
    password = _secret(args.basic_auth_file, "FULLCAR_BASIC_AUTH", "password")
    if not password and os.environ.get(GENERATE_LOGIN_ENV) == "1" \
            and not _is_local(args.address) and not args.allow_no_login \
            and os.environ.get(ALLOW_NO_LOGIN_ENV) != "1":
        # The Docker image's default (it binds 0.0.0.0): a login made for this run and said
        # once in the log, as Jupyter's token — the server starts, closed, and the lab sets
        # its own with FULLCAR_BASIC_AUTH.
        password = secrets.token_urlsafe(12)
        print(f"fullcar serve: no login set; this run's password is {password} (any user "
              "name). Set FULLCAR_BASIC_AUTH and FULLCAR_COOKIE_SECRET to choose your own.",
              file=sys.stderr, flush=True)
    if password:
        cookie = _secret(args.cookie_secret_file, "FULLCAR_COOKIE_SECRET", "cookie secret")
        if not cookie:
            # Panel's basic auth needs a cookie secret; a fresh one per start logs users out
            # on restart, which is safe. Set FULLCAR_COOKIE_SECRET to keep logins.
            cookie = secrets.token_urlsafe(32)
            print("fullcar serve: no cookie secret set; generated one for this run",
                  file=sys.stderr)
        elif len(cookie.encode()) < MIN_COOKIE_SECRET_BYTES:
            raise InputError(f"the cookie secret must be at least {MIN_COOKIE_SECRET_BYTES} "
                             f"bytes, got {len(cookie.encode())}; e.g. python -c 'import "
                             "secrets; print(secrets.token_urlsafe(32))'")
        # Secrets reach Panel through its environment, never its command line: any user of
        # the machine can read a process's arguments (ps), not its environment.
        env.update(PANEL_BASIC_AUTH=password, PANEL_COOKIE_SECRET=cookie)
    for key in ("FULLCAR_BASIC_AUTH", "FULLCAR_COOKIE_SECRET"):
        env.pop(key, None)
    _check_exposure(args.address, bool(password), args.allow_no_login)
    if args.trusted_proxy:
        # Forwarding headers believed from these addresses only (app/server/limits.py).
        env["FULLCAR_TRUSTED_PROXY"] = ",".join(args.trusted_proxy)
    docs = _built_docs(app)
    if docs is not None:
        # The documentation, built (docs/_build/html, or FULLCAR_DOCS_DIR: the image builds
        # it), at /docs on this server: a lab's server is offline.
        cmd += ["--static-dirs", f"docs={docs}"]
        env[DOCS_URL_ENV] = "/docs/index.html"
    if args.show:
        cmd.append("--show")
    print("fullcar serve:", " ".join(cmd), "(login required)" if password else "", flush=True)
    if os.name == "posix":
        # Become the server, so signals (docker stop, Ctrl-C, a test's terminate) reach it
        # and no orphaned child is left behind.
        os.execve(sys.executable, cmd, env)
    return subprocess.call(cmd, env=env)


MIN_COOKIE_SECRET_BYTES = 32
DOCS_URL_ENV = "FULLCAR_DOCS_URL"
"""Where the dashboard links its documentation; set by ``fullcar serve`` when it serves it."""


def _built_docs(app: Path) -> Path | None:
    """The built HTML documentation to serve at /docs: FULLCAR_DOCS_DIR, else the checkout's
    docs/_build/html beside the app; None where neither holds an index.html."""
    given = os.environ.get("FULLCAR_DOCS_DIR")
    for folder in ([Path(given)] if given else []) + [app.parent / "docs" / "_build" / "html"]:
        if (folder / "index.html").is_file():
            return folder.resolve()
    return None
ALLOW_NO_LOGIN_ENV = "FULLCAR_ALLOW_NO_LOGIN"
GENERATE_LOGIN_ENV = "FULLCAR_GENERATE_LOGIN"
"""Set to 1 (the Docker image does): on a public address with no login set, make one for the
run and print it, instead of refusing to start."""


def _is_local(address: str) -> bool:
    """Whether ``address`` (what the server binds to) is reachable from this machine only."""
    import ipaddress

    if address == "localhost":
        return True
    try:
        return ipaddress.ip_address(address).is_loopback
    except ValueError:   # a host name: it may resolve to any interface
        return False


def _check_exposure(address: str, login: bool, allowed: bool) -> None:
    """Refuse to serve on a non-local address without a login, unless told so explicitly
    (``--allow-no-login`` or ``FULLCAR_ALLOW_NO_LOGIN=1``): the dashboard would be open to
    every machine that reaches the address (the Docker image binds 0.0.0.0)."""
    if login or _is_local(address) or allowed or os.environ.get(ALLOW_NO_LOGIN_ENV) == "1":
        return
    raise InputError(f"--address {address} serves every machine that reaches it, and no "
                     "login is set: set FULLCAR_BASIC_AUTH (or --basic-auth-file) and "
                     f"FULLCAR_COOKIE_SECRET, or say --allow-no-login ({ALLOW_NO_LOGIN_ENV}=1) "
                     "to serve without one")


def _secret(path: str | None, env_name: str, what: str) -> str:
    """A secret from a file (its first line) or the environment; never from argv."""
    if path:
        try:
            return Path(path).read_text(encoding="utf-8").splitlines()[0].strip()
        except (OSError, IndexError) as exc:
            raise InputError(f"{path}: cannot read the {what} "
                             f"({getattr(exc, 'strerror', None) or 'empty file'})") from None
    return os.environ.get(env_name, "")


def _simulate(args: argparse.Namespace) -> int:
    vehicle = load_car(args.vehicle, args.data_dir)[0] if args.vehicle else Vehicle()
    bump = Bump(shape=args.bump_shape, height=args.bump_height, length=args.bump_length,
                width=args.bump_width, offset=args.bump_offset)
    base = Scenario(vehicle=vehicle, speed_kmh=args.speed_kmh, road=bump, name="baseline",
                    contact=args.contact)
    case = base.with_(pressures=tuple(args.pressures), name="case")
    r = simulate([base, case], fs=args.fs, duration=args.duration,
                 outputs=sorted(set(args.signal) | {args.energy_signal}))
    rows = energy_table(r[args.energy_signal], r.fs, ["baseline (all standard)",
                        "/".join(f"{p:g}" for p in args.pressures) + " bar"],
                        low_band_hz=args.low_band_hz)
    print(f"{args.energy_signal} over a {bump.shape} bump {bump.height:g} m × {bump.length:g} m "
          f"at {args.speed_kmh:g} km/h, fs {r.fs:g} Hz, {r.t[-1]:.2f} s, {args.contact} tyre "
          "contact")
    low = f"energy<{args.low_band_hz:g}Hz"
    print(f"{'case':<28} {'energy':>12} {'Δ %':>8} {low:>13}"
          f" {'Δ low %':>8} {'rms':>8} {'peak':>8}")
    for row in rows:
        print(f"{row['case']:<28} {row['energy']:>12.5g} {row['delta_pct']:>+8.2f} "
              f"{row['energy_low']:>13.5g} {row['delta_low_pct']:>+8.2f} {row['rms']:>8.4g} "
              f"{row['peak']:>8.4g}")
    for w in r.warnings():
        print("warning:", w)
    if args.output:
        with open(check_output(args.output, args.force), "w", newline="",
                  encoding="utf-8") as fh:
            w = csv_writer(fh)
            header = ["t (s)"]
            for name in args.signal:
                header += [f"{name} baseline", f"{name} case"]
            w.writerow([csv_safe(h) for h in header])
            for k in range(r.t.size):   # numbers as numbers: only the header is quoted
                values = [round(float(r.t[k]), 6)]
                for name in args.signal:
                    values += [float(f"{r[name][0, k]:.9g}"), float(f"{r[name][1, k]:.9g}")]
                w.writerow(values)
        print(f"signals written to {args.output}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    import json

    from ..analysis.sweep import sweep, text_progress
    try:
        config = json.loads(Path(args.config).read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"{args.config}: cannot read ({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{args.config}: line {exc.lineno}, column {exc.colno}: {exc.msg}") \
            from None
    output = check_output(args.output, args.force)
    base, grid, options = sweep_config(config, source=args.config)
    client = None
    if args.scheduler:
        from dask.distributed import Client
        client = Client(args.scheduler)
    table = sweep(base, grid, client=client, progress=None if args.quiet else text_progress(),
                  **options)
    table.to_csv(output, index=False)
    print(f"{len(table):,} scenarios → {args.output} (delta_pct against the base; "
          f"{int(table['lift_off'].sum()):,} with a wheel leaving the ground)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="fullcar", description="FullCar: how tyre pressure "
                                 "changes a car's ride (7-DOF full-car model).")
    ap.add_argument("--version", action="version", version=f"fullcar {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)

    s = sub.add_parser("serve", help="start the dashboard (panel serve app/)",
                       description="Start the dashboard. Binds to localhost unless told "
                       "otherwise.")
    s.add_argument("--address", default=os.environ.get("FULLCAR_ADDRESS", "127.0.0.1"))
    s.add_argument("--port", type=int, default=int(os.environ.get("FULLCAR_PORT", "5006")))
    s.add_argument("--num-procs", type=int, default=int(os.environ.get("FULLCAR_NUM_PROCS", "1")))
    s.add_argument("--allow-websocket-origin", action="append",
                   help="host[:port] allowed to open the websocket (repeatable)")
    for refused in ("--basic-auth", "--cookie-secret"):   # secrets on argv are readable by all
        s.add_argument(refused, default=None, help=argparse.SUPPRESS,
                       dest=refused.strip("-").replace("-", "_") + "_on_argv")
    s.add_argument("--basic-auth-file", default=None,
                   help="a file holding the login password (or set FULLCAR_BASIC_AUTH); never "
                   "on the command line, where every user of the machine can read it")
    s.add_argument("--cookie-secret-file", default=None,
                   help="a file holding the secret that signs the login cookie, ≥ 32 bytes "
                   "(or set FULLCAR_COOKIE_SECRET; generated per start when missing)")
    s.add_argument("--trusted-proxy", action="append", metavar="ADDRESS",
                   help="the address of a reverse proxy whose X-Forwarded-For and "
                   "X-Forwarded-Proto are believed (repeatable): the login limiter then sees "
                   "each client's address, and cookies get Secure behind TLS")
    s.add_argument("--allow-no-login", action="store_true",
                   help="serve a non-local --address without a login (refused otherwise; or "
                   "FULLCAR_ALLOW_NO_LOGIN=1)")
    s.add_argument("--app-dir", default=None, help="the dashboard folder (default: app/)")
    s.add_argument("--show", action="store_true", help="open a browser")
    s.set_defaults(func=_serve)

    m = sub.add_parser("simulate", help="print the energy table for given pressures; write "
                       "signals to CSV", description="Simulate a bump crossing at the given "
                       "pressures and at all-standard pressures; print the energy table.")
    m.add_argument("--pressures", type=float, nargs=4, metavar=("FL", "FR", "RL", "RR"),
                   default=[1.5, 2.3, 2.3, 2.3], help="tyre pressures in bar")
    m.add_argument("--speed-kmh", type=float, default=DEFAULT_SPEED_KMH)
    m.add_argument("--bump-shape", choices=BUMP_SHAPES, default="half-sine")
    m.add_argument("--bump-height", type=float, default=0.05, help="m")
    m.add_argument("--bump-length", type=float, default=0.45, help="m")
    m.add_argument("--bump-width", type=float, default=5.8, help="m")
    m.add_argument("--bump-offset", type=float, default=0.0, help="m, left positive")
    add_vehicle_option(m)
    m.add_argument("--contact", choices=CONTACT_MODELS, default="unilateral",
                   help="tyre contact: unilateral (a tyre only pushes; the wheel may leave the "
                   "road; default) or linear (the seed's tyre, which may pull)")
    m.add_argument("--fs", type=float, default=1000.0, help="Hz")
    m.add_argument("--duration", type=float, default=None, help="s (default: until decayed)")
    m.add_argument("--signal", action="append", choices=SIGNALS, default=None,
                   help="signal(s) to write (repeatable; default body_acc_FL)")
    m.add_argument("--energy-signal", choices=SIGNALS, default="body_acc_FL")
    m.add_argument("--low-band-hz", type=float, default=DEFAULT_LOW_BAND_HZ)
    m.add_argument("-o", "--output", help="CSV file for the signals")
    m.add_argument("--force", action="store_true", help="overwrite an existing -o file")
    m.set_defaults(func=_simulate)

    w = sub.add_parser("sweep", help="simulate a grid of scenarios; write the metrics to CSV",
                       description="Run a sweep described by a JSON config: {\"base\": "
                       "{\"pressures\": [...], \"speed_kmh\": 15, \"bump\": {...}}, "
                       "\"grid\": {\"pressure_FL\": {\"start\": 1.2, \"stop\": 3.0, "
                       "\"num\": 10}, ...}, \"samples\": null, \"signal\": \"body_acc_FL\"}")
    w.add_argument("config", help="JSON sweep config")
    w.add_argument("-o", "--output", required=True, help="CSV file for the results")
    w.add_argument("--force", action="store_true", help="overwrite an existing -o file")
    w.add_argument("--scheduler", help="Dask scheduler address (runs on the cluster)")
    w.add_argument("--quiet", action="store_true", help="no progress bar")
    w.set_defaults(func=_sweep)

    add_library_parser(sub)
    add_drive_commands(sub)
    add_calibrate_command(sub)

    sub.add_parser("reproduce", help="Table 3 cases A–D beside the seed's reported values "
                   "(fullcar reproduce --help)")
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["reproduce"]:  # its own parser, so its --help and options pass through
        from ..seed.reproduce import main as reproduce_main
        return reproduce_main(argv[1:])
    args = build_parser().parse_args(argv)
    if getattr(args, "signal", "unset") is None:
        args.signal = ["body_acc_FL"]
    try:
        return int(args.func(args) or 0)
    except (ValueError, KeyError) as exc:  # bad input: one clear line, no traceback
        print(f"fullcar {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
