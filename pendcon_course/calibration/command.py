"""The ``calibrate`` command: ``calibrate FILE [FILE ...] [--rig START] -o FITTED.toml [--json]``.

Reads the records (the course's format: ``import`` a foreign log first), calibrates the mechanics of
the active rig (``--rig START``, else ``$PENDCON_RIG``, else the course's own) and writes a rig profile
every other command accepts: START's parameters with the calibrated ones replaced, each written with
its 95 % interval (or "kept from START: not identifiable") as a comment. Prints a short table, or with
``--json`` exactly one JSON object (CONTRACT: parameters, intervals, fit_before, fit_after,
not_identifiable, evidence; plus base_parameters, noise_floor, poorly_determined, scale and
model_error, the relative model error left on held-out segments, which the profile carries as the
diagnosis's tolerance).

Unusable input (a bad file, too little motion, a fit no profile can hold) is one line and exit 2.
"""
from __future__ import annotations

import json
import sys
from dataclasses import fields

__all__ = ["add_arguments", "run", "fitted_parameters", "profile_notes"]


def add_arguments(p) -> None:
    """The subcommand's arguments (CONTRACT)."""
    p.add_argument("files", nargs="+", metavar="FILE", help="records in the course's format")
    p.add_argument("-o", "--output", metavar="FITTED.toml", required=True, help="the rig profile to write")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    p.add_argument("--name", default=None, help="name of the fitted rig (default: START's name + "
                                                 "' (calibrated)')")


def fitted_parameters(cal, start_params):
    """START's :class:`~pendcon_course.parameters.PlantParameters` with the calibrated values."""
    names = {f.name for f in fields(start_params)}
    change = {k: v for k, v in cal.named.items() if k in names and k != "input"
              and v != getattr(start_params, k)}
    return start_params.with_(**change)


def profile_notes(cal) -> dict:
    """A comment per parameter for the profile: its 95 % interval, or why it was kept."""
    notes = {}
    adjusted = set(cal.representatives.values())
    for name in adjusted:
        if name in cal.intervals:
            lo, hi = cal.intervals[name]
            notes[name] = f"calibrated, 95 % [{lo:.6g}, {hi:.6g}]"
    for name in cal.not_identifiable:
        notes[name] = "kept from START: not identifiable from records"
    if cal.model_error is not None:
        held = max(cal.model_errors.values()) if cal.model_errors else 0.0
        notes["model_error"] = (f"measured by calibrate, the diagnosis's tolerance: the larger of the "
                                f"held-out segments' {held:.3g} and the parameters' spread on a 3 s "
                                f"step, {cal.model_error_uncertainty:.3g}")
    return notes


def run(args) -> int:
    """Handle ``calibrate``; returns the exit status (DataErrors reach the CLI's one-line handler)."""
    from .. import dataio, rigs
    from ..dataio import DataError
    from .base import DESCRIPTION, UNITS, CalibrationError
    from .fitting import calibrate

    records = [dataio.load(f) for f in args.files]
    profile = rigs.active()
    try:
        cal = calibrate(records, profile.parameters)
    except CalibrationError as exc:
        raise DataError(f"{', '.join(args.files)}: {exc}") from None
    params = fitted_parameters(cal, profile.parameters)
    name = args.name or f"{profile.name} (calibrated)"
    rigs.save(args.output, params, name, profile_notes(cal))
    if args.json:
        sys.stdout.write(json.dumps(cal.to_json()) + "\n")
        return 0
    out = [f"{args.output}: rig profile written (START: {profile.name})", "",
           f"{'base parameter':14s} {'START':>12s} {'fitted':>12s}   {'95 % interval':28s} unit, meaning"]
    for n, v in cal.base.items():
        if n in cal.intervals:
            lo, hi = cal.intervals[n]
            out.append(f"{n:14s} {cal.base_start[n]:12.6g} {v:12.6g}   [{lo:.6g}, {hi:.6g}]".ljust(72)
                       + f"{UNITS[n]}, {DESCRIPTION[n]}")
    out.append("")
    for f in cal.fit_after:
        out.append(f"held-out fit {f}: {cal.fit_before[f]:.2f} % -> {cal.fit_after[f]:.3f} % "
                   f"(noise floor ~{cal.noise_floor[f]:.3f} %)")
    if cal.model_error is not None:
        held = max(cal.model_errors.values()) if cal.model_errors else 0.0
        out.append(f"model error written as model_error (the diagnosis's tolerance): "
                   f"{100 * cal.model_error:.3g} % of the response (held-out segments beyond the "
                   f"encoder noise {100 * held:.3g} %, the parameters' spread on a 3 s step "
                   f"{100 * cal.model_error_uncertainty:.3g} %)")
    out += ["", cal.evidence]
    print("\n".join(out))
    return 0
