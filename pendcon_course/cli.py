"""The course's command line: ``python -m pendcon_course simulate|diagnose|facts|report|rig|import|...``
(and ``rig-emulator``, ``rig-conformance`` for the rig adapter)
(reference: ``docs/reference.md``).

Every command takes ``--rig FILE`` (a rig profile, :mod:`pendcon_course.rigs`); without it the
environment variable ``PENDCON_RIG`` names the file; without both the course's own rig is used. The
profile is validated before anything else runs and then exported as ``PENDCON_RIG``, so that
:data:`pendcon_course.parameters.NOMINAL`, resolved when the package's modules are first imported, is
the rig's parameter set in every command.

Exit status: 0 on success (any diagnosis is a success), 2 for unusable input (one line on stderr:
``error: FILE[:LINE]: what is wrong``), 1 for an unexpected internal failure (also one line).
"""
from __future__ import annotations

import argparse
import json
import os
import sys

from .dataio import DataError

__all__ = ["main", "build_parser"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse prints the usage first)
        self.print_usage(sys.stderr)
        self.exit(2, f"error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m pendcon_course",
                description="PendCon course: simulate, diagnose and report on the uncertain inverted "
                            "double pendulum, on the course's rig or your own (docs/reference.md).")
    p.add_argument("--rig", metavar="FILE", default=None, help=_RIG_HELP)
    rig_opt = _Parser(add_help=False)
    rig_opt.add_argument("--rig", metavar="FILE", default=argparse.SUPPRESS, help=_RIG_HELP)
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    _add = sub.add_parser

    def add_parser(name, **kw):
        return _add(name, parents=[rig_opt], **kw)

    sub.add_parser = add_parser
    s = sub.add_parser("simulate", help="drive the model with a data file's t,u (and u2) columns",
                       description="Drive the model with the t,u (and u2) columns of IN (zero-order hold at "
                                   "its sample_time) from rest at IN's equilibrium, or from its measured start "
                                   "('# start: measured': angles from the first sample, rates from a quadratic "
                                   "fit over the first 20 ms); write OUT in the course's data format (same "
                                   "metadata, columns t,u,phi,delta as the encoders read them, offsets "
                                   "included), noise-free, no quantisation.")
    s.add_argument("input", metavar="IN.csv")
    s.add_argument("-o", "--output", metavar="OUT.csv", required=True)
    s.add_argument("--model", choices=("nominal", "extended"), default="nominal",
                   help="nominal: Euler-Lagrange model with friction and actuator (PWM lag, limits); "
                        "extended: plus the identified high-frequency dynamics (default: nominal)")
    s.add_argument("--no-limits", action="store_true",
                   help="remove the voltage/current saturation (an ideal amplifier), nothing else")
    d = sub.add_parser("diagnose", help="name what the nominal simulation gets wrong, fit the fix",
                       description="Compare the nominal simulation with every measured file, name what "
                                   "the simulation gets wrong, fit the model extension for that cause "
                                   "and report the gain.")
    d.add_argument("files", nargs="+", metavar="FILE")
    d.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    d.add_argument("--tolerance", type=_tolerance, default=None, metavar="FRACTION",
                   help="relative model error the rig's model is allowed, e.g. 0.05 for 5 %% of the "
                        "response (default: the rig profile's model_error, which calibrate writes; "
                        "0.02 on the course's rig)")
    r = sub.add_parser("report", help="run the whole course headless on the bundled data",
                       description="Identification, every controller at its documented default, every "
                                   "evaluation; writes summary.json, controllers.json, plant.json and the "
                                   "figures (PNG).")
    r.add_argument("--out", default="report", metavar="DIR", help="output folder (default: report/)")
    f = sub.add_parser("facts", help="check every claim of the paper on a rig, one by one",
                       description="Check every claim of the paper on the rig (default: the active rig), one "
                                   "by one: the claim, whether it holds, and the numbers that decide it. "
                                   "Designs at the course's documented defaults; about 15-25 s.")
    f.add_argument("--json", action="store_true",
                   help='print exactly one JSON object: {"rig": name, "facts": [{"id", "claim", "holds", '
                        '"numbers", "definition"}, ...]}')
    e = sub.add_parser("rig-emulator", help="serve the simulated rig over the wire protocol (loopback)",
                       description="Run the simulated rig behind the binary wire protocol of "
                                   "docs/rig-protocol.md on 127.0.0.1:PORT (loopback only). It is a "
                                   "device that stays powered: its latches survive reconnections.")
    e.add_argument("--port", type=_port, required=True, help="TCP port 1-65535 on 127.0.0.1")
    e.add_argument("--realtime", action="store_true", help="pace the simulation to real time")
    e.add_argument("--seed", type=int, default=None, help="seed of the simulated rig's noise and effects")
    g = sub.add_parser("rig", help="rig profiles: show the active one or a file",
                       description="Rig profiles (TOML, one per physical rig): 'rig show [FILE]' prints every "
                                   "parameter with unit, value and source.")
    gsub = g.add_subparsers(dest="rig_command", metavar="ACTION", parser_class=_Parser)
    gsub.required = True
    gs = gsub.add_parser("show", help="print every parameter of a profile (default: the active rig)")
    gs.add_argument("file", nargs="?", metavar="FILE", help="a rig profile (default: --rig, $PENDCON_RIG, "
                                                             "or the course's own rig)")
    from .logimport import add_arguments as _import_arguments

    _import_arguments(sub.add_parser(
        "import", help="turn a foreign log (CSV with a header row) into the course's data format",
        description="Map columns of a foreign CSV log (any names, non-uniform time) onto the course's "
                    "columns with optional sign, scale and offset (--map phi=pos1+3.14159, "
                    "--map u=-tau1*2.5, --map 't=time_ms/1000'); angles are interpolated and inputs "
                    "zero-order held onto a uniform grid; the jitter found goes into the metadata."))
    from .calibration.command import add_arguments as _calibrate_arguments

    _calibrate_arguments(sub.add_parser(
        "calibrate", help="fit the rig's mechanics to records and write a rig profile",
        description="Fit the mechanics of the rig (--rig START, else $PENDCON_RIG, else the course's) to "
                    "records (open or closed loop, any start): the inertia, gravity and coupling terms, "
                    "rotor inertias, friction of both joints, the torque constant and the encoder "
                    "offsets; judged on held-out segments; writes a rig profile (docs/your-rig.md)."))
    c = sub.add_parser("rig-conformance", help="check a rig device against the wire protocol",
                       description="Run every check of docs/rig-protocol.md against the device at URL "
                                   "(socket://127.0.0.1:PORT for the emulator or a TCP bridge, or a "
                                   "serial port) and report each with its section. It moves the "
                                   "pendulum (small voltages, short experiments): it must be free "
                                   "to move. Exit 0 all passed, 1 a check failed, 2 no connection.")
    c.add_argument("url", metavar="URL", help="socket://HOST:PORT or a serial port (/dev/ttyACM0, COM3)")
    c.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    c.add_argument("--baudrate", type=int, default=921600, help="serial baud rate (default 921600)")
    c.add_argument("--check", action="append", metavar="NAME", help="run only this check (repeatable)")
    return p


_RIG_HELP = ("rig profile (TOML) to use instead of $PENDCON_RIG or the course's own rig")


def _simulate(args) -> int:
    from . import dataio

    rec = dataio.load(args.input)  # validate before the heavy imports: bad input fails fast
    from . import parameters
    from .extension import identified_resonance
    from .plant import Plant
    from .simulate import simulate_record

    params = parameters.NOMINAL  # the active rig's parameters (looked up now, not at import)
    if args.model == "extended":
        plant = Plant.extended(params=params, resonance=identified_resonance()[0])
    else:
        plant = Plant.nominal(params=params)
    if args.no_limits:
        plant = plant.with_(u_max=None)
    res = simulate_record(plant, rec)
    out = dataio.Record(dict(rec.meta), {"t": rec.t, "u": rec.u, "phi": res.phi_meas,
                                         "delta": res.delta_meas}, args.output)
    try:
        dataio.save(args.output, out)
    except OSError as exc:
        raise DataError(f"{args.output}: cannot write ({exc.strerror or exc})") from None
    return 0


def _diagnose(args) -> int:
    from . import dataio

    records = [dataio.load(f) for f in args.files]
    from .identification import diagnose

    result = diagnose(records, tolerance=args.tolerance)
    if args.json:
        sys.stdout.write(json.dumps(result.to_json()) + "\n")
    else:
        sys.stdout.write(result.text() + "\n")
    return 0


def _report(args) -> int:
    from .report import run_report

    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise DataError(f"{args.out}: exists and is not a directory (report --out wants a directory)")
    try:
        os.makedirs(args.out, exist_ok=True)
    except OSError as exc:
        raise DataError(f"{args.out}: cannot create the report directory ({exc.strerror or exc})") from None
    paths = run_report(args.out)
    for pth in paths:
        print(os.path.relpath(pth))
    return 0


def _facts(args) -> int:
    import time

    from . import facts, rigs

    profile = rigs.active()  # --rig FILE (exported as $PENDCON_RIG by main), or the course's own rig
    name, params = profile.name, profile.parameters

    t0 = time.perf_counter()
    table = facts.check_all(params)
    secs = time.perf_counter() - t0
    if args.json:
        sys.stdout.write(json.dumps(facts.facts_json(table, name, seconds=secs), allow_nan=False) + "\n")
    else:
        sys.stdout.write(facts.facts_text(table, name) + f"\n({secs:.1f} s)\n")
    return 0


def _tolerance(text: str) -> float:
    """argparse type: a relative model error in [0, 1)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (0.0 <= v < 1.0):
        raise argparse.ArgumentTypeError(f"tolerance must be in [0, 1) (a fraction of the response), got {v}")
    return v


def _port(text: str) -> int:
    """argparse type: a TCP port number 1-65535."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}") from None
    if not 1 <= n <= 65535:
        raise argparse.ArgumentTypeError(f"port must be 1-65535, got {n}")
    return n


def _rig_emulator(args) -> int:
    from .rig.emulator import serve

    try:
        serve(port=args.port, realtime=args.realtime, seed=args.seed)
    except OSError as exc:
        print(f"error: cannot serve on 127.0.0.1:{args.port} ({exc.strerror or exc})", file=sys.stderr)
        return 2
    return 0


def _rig_show(args) -> int:
    from . import rigs

    profile = rigs.load(args.file) if args.file else rigs.active()
    print(rigs.show(profile))
    return 0


def _import(args) -> int:
    from .logimport import run

    return run(args)


def _calibrate(args) -> int:
    from .calibration.command import run

    return run(args)


def _rig(args) -> int:
    return {"show": _rig_show}[args.rig_command](args)


def _select_rig(rig_file, argv) -> int | None:
    """Validate the profile and export it as PENDCON_RIG; returns an exit status to stop with, or None.

    ``parameters.NOMINAL`` is resolved once, when the package's modules are first imported, from
    ``$PENDCON_RIG``: so the variable is set *before* they are imported. When they were imported already
    (``main`` called inside a running program) and with another rig, the command runs in a fresh
    interpreter so that every default really is the requested rig's; the caller's environment is kept.
    """
    if rig_file is None:
        return None  # $PENDCON_RIG (or nothing): parameters.py resolves it itself
    wanted = os.path.abspath(rig_file)
    if "pendcon_course.parameters" not in sys.modules:
        os.environ["PENDCON_RIG"] = wanted
        from . import rigs  # imports parameters with the variable set (a bad file: RigError, exit 2)

        rigs.load(wanted)
        return None
    from . import parameters, rigs

    if parameters.NOMINAL == rigs.load(wanted).parameters:
        return None
    import subprocess

    return subprocess.run([sys.executable, "-m", "pendcon_course", *argv],
                          env={**os.environ, "PENDCON_RIG": wanted}).returncode


def _rig_conformance(args) -> int:
    from .rig.conformance.command import main as conformance

    return conformance(args.url, args.json, args.baudrate, args.check)


def main(argv=None) -> int:
    """Entry point; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    handler = {"simulate": _simulate, "diagnose": _diagnose, "report": _report, "facts": _facts,
               "rig-emulator": _rig_emulator, "rig-conformance": _rig_conformance, "rig": _rig,
               "import": _import, "calibrate": _calibrate}[args.command]
    try:
        status = _select_rig(getattr(args, "rig", None), argv)
        if status is not None:
            return status
        return handler(args)
    except DataError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - the CLI never shows a traceback
        print(f"error: internal failure in {args.command}: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
