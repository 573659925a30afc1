"""Rewrite the bundled data set and the identified extension: ``python -m pendcon_course.identification.regenerate``.

1. ``data/*.csv``: the open-loop protocol :data:`pendcon_course.refrig.SECTION_II_PLAN` run on the
   reference rig with the paper's IdHFDyn, the documented parameter deviations and encoder jitter,
   seed :data:`BUNDLED_SEED` (bit-for-bit reproducible);
2. ``pendcon_course/identified_extension.json``: the H(s) the diagnosis identifies from those files
   (``{"omega", "damping", "k", "source"}``, see :mod:`pendcon_course.extension`).

Closed-loop logs (``data/closed_loop_*.csv``) belong to another part of the course and are not touched.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

from .. import dataio
from ..extension import EXTENSION_FILE
from ..refrig import ReferenceRig, SECTION_II_PLAN, section_ii_experiments

__all__ = ["BUNDLED_SEED", "DATA_DIR", "bundled_files", "write_data", "write_extension", "main"]

BUNDLED_SEED = 2470
"""Seed of the reference rig's encoder jitter for the bundled data."""

DATA_DIR = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", "data"))
"""The repository's ``data/`` folder."""


def bundled_files(data_dir: str = DATA_DIR) -> list[str]:
    """Paths of the bundled open-loop files, in protocol order."""
    return [os.path.join(data_dir, f"{stem}.csv") for stem, _, _ in SECTION_II_PLAN]


def write_data(data_dir: str = DATA_DIR, seed: int = BUNDLED_SEED) -> list[str]:
    """Run the protocol on the reference rig and write one CSV per experiment; returns the paths."""
    os.makedirs(data_dir, exist_ok=True)
    recs = section_ii_experiments(ReferenceRig(seed=seed))
    paths = []
    for stem, rec in recs.items():
        path = os.path.join(data_dir, f"{stem}.csv")
        dataio.save(path, rec)
        paths.append(path)
    return paths


def write_extension(paths: list[str], out: str = EXTENSION_FILE) -> dict:
    """Diagnose ``paths`` and write the identified resonance to ``out``; returns what was written.

    Raises RuntimeError if the diagnosis is not ``resonance`` (then there is no H(s) to bundle).
    """
    from . import diagnose

    recs = [dataio.load(p) for p in paths]
    d = diagnose(recs)
    if d.cause != "resonance":
        raise RuntimeError(f"the bundled data were diagnosed as {d.cause!r}, not a resonance: "
                           f"{d.evidence}")
    names = ", ".join(os.path.basename(p) for p in paths)
    doc = {"omega": d.parameters["omega"], "damping": d.parameters["damping"], "k": d.parameters["k"],
           "source": f"identified by pendcon_course.identification.diagnose from data/ ({names})"}
    with open(out, "w", encoding="utf-8") as fh:
        json.dump(doc, fh, indent=1)
        fh.write("\n")
    return doc


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pendcon_course.identification.regenerate",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=DATA_DIR, help="folder for the CSV files (default: data/)")
    ap.add_argument("--seed", type=int, default=BUNDLED_SEED)
    ap.add_argument("--extension", default=EXTENSION_FILE, help="where to write the identified H(s)")
    args = ap.parse_args(argv)
    from ..rigs import course_rig_error

    refusal = course_rig_error("python -m pendcon_course.identification.regenerate")
    if refusal:
        print(f"error: {refusal}", file=sys.stderr)
        return 2
    try:
        paths = write_data(args.data, args.seed)
        for p in paths:
            print(f"wrote {os.path.relpath(p)} ({os.path.getsize(p) // 1024} kB)")
        doc = write_extension(paths, args.extension)
    except OSError as exc:
        where = getattr(exc, "filename", None) or args.data
        print(f"error: cannot write {where} ({exc.strerror or exc})", file=sys.stderr)
        return 2
    print(f"wrote {os.path.relpath(args.extension)}: omega = {doc['omega']} rad/s, "
          f"damping = {doc['damping']}, k = {doc['k']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
