"""The command line of ``../shared/CONTRACT.md``: ``python -m pendcon_course simulate|diagnose|report``
(and ``rig-emulator`` for the rig adapter).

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
                            "double pendulum (see ../shared/CONTRACT.md).")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    s = sub.add_parser("simulate", help="drive the model with a data file's t,u columns",
                       description="Drive the model with the t,u columns of IN (zero-order hold at its "
                                   "sample_time) from rest at IN's equilibrium; write OUT in the CONTRACT "
                                   "format (same metadata, columns t,u,phi,delta), noise-free, no "
                                   "quantisation.")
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
                        "response (default 0.02; give the held-out error your calibration left)")
    r = sub.add_parser("report", help="run the whole course headless on the bundled data",
                       description="Identification, every controller at its documented default, every "
                                   "evaluation; writes summary.json, controllers.json, plant.json and the "
                                   "figures (PNG).")
    r.add_argument("--out", default="report", metavar="DIR", help="output folder (default: report/)")
    e = sub.add_parser("rig-emulator", help="serve the simulated rig over the wire protocol (loopback)",
                       description="Run the simulated rig behind the binary wire protocol of "
                                   "docs/rig-protocol.md on 127.0.0.1:PORT (loopback only).")
    e.add_argument("--port", type=_port, required=True, help="TCP port 1-65535 on 127.0.0.1")
    e.add_argument("--realtime", action="store_true", help="pace the simulation to real time")
    e.add_argument("--seed", type=int, default=None, help="seed of the simulated rig's noise and effects")
    return p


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


def main(argv=None) -> int:
    """Entry point; returns the exit status."""
    args = build_parser().parse_args(argv)
    handler = {"simulate": _simulate, "diagnose": _diagnose, "report": _report,
               "rig-emulator": _rig_emulator}[args.command]
    try:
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
