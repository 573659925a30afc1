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

The detective's hidden effect (exercise ``ex02_detective``) is hidden only under a class secret
(``$PENDCON_CLASS_SECRET``, :mod:`.variant`). With the secret set, :func:`detective_cases` records each
student's case for them (their rig is not simulated on their machine, which does not know the secret)::

    PENDCON_CLASS_SECRET=... python -m pendcon_course.exercises.classroom detective-cases \
        --out DIR ID ... [--roster FILE]

It writes ``DIR/<id>/NN_kind.csv`` (course data files, synthesized by the course's reference rig);
hand ``DIR`` out as ``detective_cases/`` beside the exercise notebook.
"""
from __future__ import annotations

import argparse
import glob
import os
import re
import sys

import nbformat

__all__ = ["fill_student_ids", "detective_cases", "main"]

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


def detective_cases(students, out: str) -> list:
    """Record the detective's case of every student id into ``out/<id>/`` (needs the class secret)."""
    from .ex02_detective import write_cases
    return write_cases(students, out)


def _read_roster(path):
    try:
        with open(path, encoding="utf-8") as fh:
            return [line.strip() for line in fh if line.strip() and not line.lstrip().startswith("#")]
    except OSError as exc:
        raise ValueError(f"{path}: cannot read the roster: {exc.strerror}") from None


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m pendcon_course.exercises.classroom",
                                description="Class helpers: fill-ids writes each submission's student id into "
                                            "an empty STUDENT_ID line (run before nbgrader autograde); "
                                            "detective-cases records each student's detective case "
                                            "(needs PENDCON_CLASS_SECRET).")
    sub = p.add_subparsers(dest="command", required=True)
    f = sub.add_parser("fill-ids", help="fill empty STUDENT_ID lines of submitted notebooks")
    f.add_argument("assignment")
    f.add_argument("--course", default=".", help="the nbgrader course directory (default: here)")
    d = sub.add_parser("detective-cases", help="record every student's detective case (class secret set)")
    d.add_argument("ids", nargs="*", metavar="ID", help="student ids (hub user names)")
    d.add_argument("--roster", help="a file of student ids, one per line")
    d.add_argument("--out", default="detective_cases", help="folder to write (default: detective_cases)")
    a = p.parse_args(argv)
    if a.command == "detective-cases":
        try:
            ids = list(a.ids) + (_read_roster(a.roster) if a.roster else [])
            if not ids:
                print("error: no student ids (give them as arguments or with --roster FILE)", file=sys.stderr)
                return 2
            for path in detective_cases(ids, a.out):
                print(f"{path}: recorded")
        except ValueError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        return 0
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
