"""Writing the reference rig's closed-loop logs into ``data/`` (shared by Sect. III and Sect. V).

The logs are *synthesized* by :class:`pendcon_course.refrig.ReferenceRig`, not measured on a real rig.
:func:`compact` keeps the files small and honest: u is rounded to 0.1 mV (far below the PWM's
resolution), and the rig's current column is left out: with the IdHFDyn modelled at the plant input,
k_i u_eff carries the resonance the quantised measurements excite (tens of A at 2600 rad/s), which is
not a physical motor current.
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np

from .dataio import Record, save

__all__ = ["DATA_DIR", "SAMPLE_TIME", "compact", "write_logs", "logs_main"]

DATA_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
SAMPLE_TIME = 1e-3
"""Sample time [s] of the closed-loop logs."""


def compact(rec: Record) -> Record:
    """Round u to 0.1 mV and drop the current column (see the module docstring); returns ``rec``."""
    rec.columns["u"] = np.round(rec.columns["u"], 4)
    rec.columns.pop("i", None)
    return rec


def write_logs(record, names, pattern: str, out_dir: str = DATA_DIR) -> list[str]:
    """Save ``record(name)`` as ``out_dir/pattern.format(name=name)`` for each name; the paths."""
    os.makedirs(out_dir, exist_ok=True)
    paths = []
    for name in names:
        path = os.path.join(out_dir, pattern.format(name=name))
        save(path, record(name))
        paths.append(path)
    return paths


def logs_main(prog: str, description: str, recordings, generate, argv=None) -> int:
    """The command line of a recordings module: ``[--out DIR] [NAME ...]``."""
    ap = argparse.ArgumentParser(prog=prog, description=description)
    ap.add_argument("--out", default=DATA_DIR, help="output folder (default: the bundled data/)")
    ap.add_argument("names", nargs="*", help=f"recordings to make (default all: {', '.join(recordings)})")
    args = ap.parse_args(argv)
    unknown = [n for n in args.names if n not in recordings]
    if unknown:
        ap.error(f"unknown recording {unknown[0]!r}: use one of {', '.join(recordings)}")
    from .rigs import course_rig_error

    refusal = course_rig_error(prog)
    if refusal:
        print(f"error: {refusal}", file=sys.stderr)
        return 2
    try:
        paths = generate(args.out, args.names or None)
    except OSError as exc:
        print(f"error: cannot write into {args.out} ({exc.strerror or exc})", file=sys.stderr)
        return 2
    for p in paths:
        print(p)
    return 0
