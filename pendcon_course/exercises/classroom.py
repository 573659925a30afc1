"""Class workflow helpers for nbgrader: the personal variant of every submission before autograde.

A student who leaves ``STUDENT_ID = ""`` empty on the hub works on the variant of their hub user name
(:func:`pendcon_course.exercises.variant.student_id` falls back to ``$JUPYTERHUB_USER``). nbgrader's
``autograde`` runs the notebooks in the *instructor's* server, where ``$JUPYTERHUB_USER`` is the
instructor, so an empty id would be graded against the instructor's variant. :func:`fill_student_ids`
writes each submission's nbgrader student id (its folder name, which nbgrader takes from the hub
user name on collection) into an empty ``STUDENT_ID`` line first; an id the student typed is kept.

Command line, in the course directory (the one holding ``nbgrader_config.py``), before autograde::

    python -m pendcon_course.exercises.classroom fill-ids ASSIGNMENT [--course DIR]
    nbgrader autograde ASSIGNMENT
"""
from __future__ import annotations

import argparse
import glob
import os
import re
import sys

import nbformat

__all__ = ["fill_student_ids", "main"]

_LINE = re.compile(r'^(STUDENT_ID\s*=\s*)(["\'])(.*?)\2', re.M)


def fill_student_ids(course: str, assignment: str) -> list[tuple[str, str, str]]:
    """Fill empty ``STUDENT_ID`` lines in ``course/submitted/*/assignment/*.ipynb``.

    Returns ``(path, student id in the notebook, "filled" | "kept" | "no STUDENT_ID")`` per notebook.
    """
    done = []
    pattern = os.path.join(course, "submitted", "*", assignment, "*.ipynb")
    for path in sorted(glob.glob(pattern)):
        student = os.path.basename(os.path.dirname(os.path.dirname(path)))
        nb = nbformat.read(path, as_version=4)
        for cell in nb.cells:
            m = _LINE.search(cell.source) if cell.cell_type == "code" else None
            if m is None:
                continue
            if m.group(3).strip():
                done.append((path, m.group(3).strip(), "kept"))
            else:
                cell.source = cell.source[:m.start()] + f"{m.group(1)}{student!r}" + cell.source[m.end():]
                nbformat.write(nb, path)
                done.append((path, student, "filled"))
            break
        else:
            done.append((path, "", "no STUDENT_ID"))
    return done


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m pendcon_course.exercises.classroom",
                                description="nbgrader helpers: fill-ids writes each submission's student id "
                                            "into an empty STUDENT_ID line (run before nbgrader autograde).")
    p.add_argument("command", choices=("fill-ids",))
    p.add_argument("assignment")
    p.add_argument("--course", default=".", help="the nbgrader course directory (default: here)")
    a = p.parse_args(argv)
    if not os.path.isdir(os.path.join(a.course, "submitted")):
        print(f"error: {a.course}: no 'submitted' folder (is this the nbgrader course directory?)", file=sys.stderr)
        return 2
    rows = fill_student_ids(a.course, a.assignment)
    if not rows:
        print(f"error: no submitted notebooks of '{a.assignment}' under {a.course}/submitted", file=sys.stderr)
        return 2
    for path, sid, what in rows:
        print(f"{os.path.relpath(path, a.course)}: {what} {sid}".rstrip())
    return 0


if __name__ == "__main__":
    sys.exit(main())
