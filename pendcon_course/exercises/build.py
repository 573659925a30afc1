"""Generate the student notebooks from the solution notebooks (the one source of truth).

In a solution cell, everything between a line ``# BEGIN SOLUTION`` and a line ``# END SOLUTION`` is
replaced by ``raise NotImplementedError("...")`` at the same indentation; outputs are cleared. A cell
whose first line is ``# SOLUTION ONLY`` is dropped from the student version.
"""
from __future__ import annotations

import argparse
import glob
import os
import sys

import nbformat

__all__ = ["strip_solution", "student_notebook", "build", "main"]

BEGIN, END, ONLY = "# BEGIN SOLUTION", "# END SOLUTION", "# SOLUTION ONLY"
STUB = 'raise NotImplementedError("your code here")'
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def strip_solution(source: str, where: str = "cell") -> str:
    """The student version of one code cell's source."""
    out, inside, indent = [], False, ""
    for n, line in enumerate(source.splitlines(), start=1):
        s = line.strip()
        if s == BEGIN:
            if inside:
                raise ValueError(f"{where}:{n}: '{BEGIN}' inside another solution block")
            inside, indent = True, line[: len(line) - len(line.lstrip())]
            out.append(f"{indent}{STUB}")
        elif s == END:
            if not inside:
                raise ValueError(f"{where}:{n}: '{END}' without '{BEGIN}'")
            inside = False
        elif not inside:
            out.append(line)
    if inside:
        raise ValueError(f"{where}: '{BEGIN}' is never closed by '{END}'")
    return "\n".join(out)


def student_notebook(nb):
    """A copy of a solution notebook with every solution removed and outputs cleared."""
    new = nbformat.v4.new_notebook(metadata=nb.metadata)
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code":
            if cell.source.lstrip().startswith(ONLY):
                continue
            new.cells.append(nbformat.v4.new_code_cell(strip_solution(cell.source, f"cell {i}")))
        else:
            new.cells.append(cell.copy())
    return new


def _pairs(root=ROOT):
    for src in sorted(glob.glob(os.path.join(root, "solutions", "*.ipynb"))):
        yield src, os.path.join(root, "exercises", os.path.basename(src))


def build(root: str = ROOT) -> list[str]:
    """Write every exercise notebook; returns their paths."""
    written = []
    for src, dst in _pairs(root):
        nbformat.write(student_notebook(nbformat.read(src, as_version=4)), dst)
        written.append(dst)
    return written


def _content(nb):
    """What must agree between a built and a committed exercise (cell ids are random)."""
    return [(c.cell_type, c.source) for c in nb.cells]


def stale(root: str = ROOT) -> list[str]:
    """Exercise notebooks that differ from what :func:`build` would write (or are missing)."""
    bad = []
    for src, dst in _pairs(root):
        want = _content(student_notebook(nbformat.read(src, as_version=4)))
        if not os.path.exists(dst) or _content(nbformat.read(dst, as_version=4)) != want:
            bad.append(dst)
    return bad


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m pendcon_course.exercises",
                                description="Generate exercises/ from solutions/ (build) or verify (check).")
    p.add_argument("command", choices=("build", "check"))
    a = p.parse_args(argv)
    if a.command == "build":
        for path in build():
            print(os.path.relpath(path))
        return 0
    bad = stale()
    for path in bad:
        print(f"error: {os.path.relpath(path)} is out of date: run 'make exercises'", file=sys.stderr)
    return 1 if bad else 0
