"""``python -m pendcon_course rig-conformance URL [--json]``: the suite on the command line.

Exit status: 0 every check passed (skips allowed), 1 a check failed, 2 the endpoint cannot be
opened. With ``--json`` stdout is exactly one JSON object (:meth:`Report.as_dict`); the safety note
and progress go to stderr.
"""
from __future__ import annotations

import json
import sys

from . import SAFETY_NOTE, LinkError, run

__all__ = ["main"]


def main(url: str, as_json: bool = False, baudrate: int = 921600, only=None) -> int:
    print(SAFETY_NOTE, file=sys.stderr if as_json else sys.stdout, flush=True)

    def progress(r):
        if as_json:
            print(f"{r.status:4} {r.section:5} {r.name}", file=sys.stderr, flush=True)
        else:
            print(f"{r.status.upper():4}  {r.section:5} {r.name:28} {r.seen}", flush=True)
    try:
        report = run(url, only=only, baudrate=baudrate, progress=progress)
    except LinkError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if as_json:
        print(json.dumps(report.as_dict()))
    else:
        print(report.text().splitlines()[-1])
    return 0 if report.passed else 1
