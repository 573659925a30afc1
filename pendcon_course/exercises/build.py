"""Generate the student notebooks from the solution notebooks (the one source of truth).

The markers are nbgrader's, so the same ``solutions/*.ipynb`` also serve as nbgrader source
notebooks (``nbgrader generate_assignment`` makes the same student version):

* In a code cell, everything between a line ``### BEGIN SOLUTION`` and a line ``### END SOLUTION``
  (``# BEGIN SOLUTION`` / ``# END SOLUTION`` are accepted too) is replaced by
  ``# YOUR CODE HERE`` and ``raise NotImplementedError()`` (nbgrader's stub) at the same indentation.
* Lines between ``### BEGIN HIDDEN TESTS`` and ``### END HIDDEN TESTS`` are dropped (graders' extra
  checks that only the instructor's copy runs).
* A cell whose nbgrader metadata says ``"solution": true`` but that holds no solution markers is
  replaced as a whole, as nbgrader does: a code cell by the stub, a markdown cell (a free-text
  answer: its solution text is the rubric the instructor sees) by ``YOUR ANSWER HERE``. A markdown
  cell may also mark only a region with ``BEGIN SOLUTION`` / ``END SOLUTION`` lines.
* A code cell whose first line is ``# SOLUTION ONLY`` is dropped from the student version.

Cell metadata (nbgrader's ``grade_id``, ``points``, ``locked`` ...) and cell ids are kept; outputs
and execution counts are cleared.
"""
from __future__ import annotations

import argparse
import copy
import glob
import os
import re
import sys

import nbformat

__all__ = ["strip_solution", "strip_markdown", "student_notebook", "build", "stale", "run_notebook",
           "main"]

ONLY = "# SOLUTION ONLY"
STUB = "# YOUR CODE HERE\nraise NotImplementedError()"  # nbgrader's code stub, so both tools write the same
TEXT_STUB = "YOUR ANSWER HERE"
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))

# a marker line: optional indentation, one to three '#' (code) or none (markdown), the words
_MARK = re.compile(r"^\s*(#{1,3}\s*)?(BEGIN|END) (SOLUTION|HIDDEN TESTS)\s*$")


def _marker(line: str, code: bool):
    """('BEGIN' | 'END', 'SOLUTION' | 'HIDDEN TESTS') if ``line`` is a marker line, else None."""
    m = _MARK.match(line)
    if m is None or (code and m.group(1) is None):
        return None
    return m.group(2), m.group(3)


def _strip(source: str, where: str, code: bool, stub: str) -> tuple[str, bool]:
    """Source with solution regions replaced by ``stub`` and hidden tests dropped; and whether a
    solution region was found."""
    out, inside, found = [], None, False
    for n, line in enumerate(source.splitlines(), start=1):
        mark = _marker(line, code)
        if mark is not None and mark[0] == "BEGIN":
            if inside is not None:
                raise ValueError(f"{where}:{n}: 'BEGIN {mark[1]}' inside another {inside} block")
            inside = mark[1]
            if inside == "SOLUTION":
                found = True
                indent = line[: len(line) - len(line.lstrip())]
                out.extend(f"{indent}{s}" for s in stub.splitlines())
        elif mark is not None:
            if inside != mark[1]:
                raise ValueError(f"{where}:{n}: 'END {mark[1]}' without 'BEGIN {mark[1]}'")
            inside = None
        elif inside is None:
            out.append(line)
    if inside is not None:
        raise ValueError(f"{where}: 'BEGIN {inside}' is never closed by 'END {inside}'")
    return "\n".join(out), found


def strip_solution(source: str, where: str = "cell") -> str:
    """The student version of one code cell's source (solution regions replaced by the stub)."""
    return _strip(source, where, code=True, stub=STUB)[0]


def strip_markdown(source: str, where: str = "cell") -> str:
    """The student version of a free-text answer cell: the marked region, or else the whole text
    (the rubric), replaced by ``YOUR ANSWER HERE``."""
    text, found = _strip(source, where, code=False, stub=TEXT_STUB)
    return text if found else TEXT_STUB


def _is_solution(cell) -> bool:
    return bool(cell.get("metadata", {}).get("nbgrader", {}).get("solution", False))


def student_notebook(nb, name: str = "notebook"):
    """A copy of a solution notebook with every solution removed and outputs cleared; cell metadata
    (nbgrader's included) is kept. ``name`` (the file) prefixes marker errors."""
    new = nbformat.v4.new_notebook(metadata=copy.deepcopy(nb.metadata))
    for i, cell in enumerate(nb.cells):
        where = f"{name}: cell {i + 1}"
        meta = copy.deepcopy(cell.get("metadata", {}))
        if cell.cell_type == "code":
            if cell.source.lstrip().startswith(ONLY):
                continue
            source, found = _strip(cell.source, where, code=True, stub=STUB)
            if _is_solution(cell) and not found:
                source = STUB
            new.cells.append(nbformat.v4.new_code_cell(source, metadata=meta))
        elif cell.cell_type == "markdown" and _is_solution(cell):
            new.cells.append(nbformat.v4.new_markdown_cell(strip_markdown(cell.source, where),
                                                           metadata=meta))
        else:
            new.cells.append(copy.deepcopy(cell))
            continue
        if "id" in cell:  # the solution's cell id, so a rebuild writes the same file
            new.cells[-1]["id"] = cell["id"]
    return new


def _pairs(root=ROOT):
    for src in sorted(glob.glob(os.path.join(root, "solutions", "*.ipynb"))):
        yield src, os.path.join(root, "exercises", os.path.basename(src))


def build(root: str = ROOT) -> list[str]:
    """Write every exercise notebook; returns their paths."""
    written = []
    for src, dst in _pairs(root):
        name = os.path.relpath(src, root)
        nbformat.write(student_notebook(nbformat.read(src, as_version=4), name), dst)
        written.append(dst)
    return written


def _content(nb):
    """What must agree between a built and a committed exercise (cell ids are random)."""
    return [(c.cell_type, c.source, c.get("metadata", {}).get("nbgrader")) for c in nb.cells]


def stale(root: str = ROOT) -> list[str]:
    """Exercise notebooks that differ from what :func:`build` would write (or are missing)."""
    bad = []
    for src, dst in _pairs(root):
        name = os.path.relpath(src, root)
        want = _content(student_notebook(nbformat.read(src, as_version=4), name))
        if not os.path.exists(dst) or _content(nbformat.read(dst, as_version=4)) != want:
            bad.append(dst)
    return bad


def run_notebook(path: str, student_id: str | None = None) -> list:
    """Execute a notebook's code cells in one namespace, as a student would (without Jupyter), and
    return every :class:`~.checks.Feedback` a grade cell required (``.require()``) or a cell's last
    expression returns; a :class:`~.checks.NotYet` is caught (execution then goes on, as nbgrader's
    autograde does). Any other exception propagates. ``student_id`` replaces the first
    ``STUDENT_ID = ...`` line (the personal variant). For tests of the graders."""
    from .checks import Feedback

    ns, shown = {"__name__": "__main__"}, []
    required = Feedback.require

    def record(fb):
        shown.append(fb)
        return required(fb)
    Feedback.require = record
    try:
        _exec_cells(path, student_id, ns, shown)
    finally:
        Feedback.require = required
    return shown


def _exec_cells(path, student_id, ns, shown):
    import ast

    from .checks import Feedback, NotYet
    for cell in nbformat.read(path, as_version=4).cells:
        if cell.cell_type != "code":
            continue
        source = cell.source
        if student_id is not None and "STUDENT_ID" in source:
            source = re.sub(r'^STUDENT_ID\s*=.*$', f"STUDENT_ID = {student_id!r}", source, count=1,
                            flags=re.M)
        tree = ast.parse(source, path)
        last = tree.body.pop() if tree.body and isinstance(tree.body[-1], ast.Expr) else None
        try:
            exec(compile(tree, path, "exec"), ns)  # noqa: S102 - the course's own notebooks
            value = eval(compile(ast.Expression(last.value), path, "eval"), ns) if last else None
        except NotYet:
            value = None          # recorded by require()
        if isinstance(value, Feedback) and all(value is not f for f in shown):
            shown.append(value)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m pendcon_course.exercises",
                                description="Generate exercises/ from solutions/ (build) or verify (check).")
    p.add_argument("command", choices=("build", "check"))
    a = p.parse_args(argv)
    try:
        if a.command == "build":
            for path in build():
                print(os.path.relpath(path))
            return 0
        bad = stale()
    except ValueError as exc:  # a marker error names the cell and line
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for path in bad:
        print(f"error: {os.path.relpath(path)} is out of date: run 'make exercises'", file=sys.stderr)
    return 1 if bad else 0
