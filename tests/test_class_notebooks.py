"""The exercises of notebooks 05-09 keep the class conventions: at least two per notebook, a grader
module each, STUDENT_ID in the first code cell, nbgrader metadata as nbgrader writes it, grade cells
that end in ``.require()``, and student versions that keep the metadata and hide every solution."""
import glob
import importlib
import os
from collections import Counter

import nbformat
import pytest

from pendcon_course.exercises.build import ROOT

SOLUTIONS = sorted(p for p in glob.glob(os.path.join(ROOT, "solutions", "ex0[5-9]_*.ipynb")))
KEYS = {"solution", "grade", "locked", "grade_id", "schema_version"}


def test_at_least_two_exercises_per_notebook_05_to_09():
    count = Counter(os.path.basename(p)[2:4] for p in SOLUTIONS)
    assert all(count[nn] >= 2 for nn in ("05", "06", "07", "08", "09")), count


@pytest.mark.parametrize("path", SOLUTIONS, ids=os.path.basename)
def test_conventions(path):
    name = os.path.basename(path)[:-6]
    module = importlib.import_module(f"pendcon_course.exercises.{name}")
    assert any(k.startswith("check_") for k in module.__all__)
    nb = nbformat.read(path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code[0].source.startswith('STUDENT_ID = ""')
    graded = [c for c in nb.cells if "nbgrader" in c.metadata]
    ids = [c.metadata.nbgrader["grade_id"] for c in graded]
    assert len(ids) == len(set(ids)) and all(i.startswith(name[:4]) for i in ids)
    for c in graded:
        m = c.metadata.nbgrader
        assert KEYS <= set(m) and m["schema_version"] == 3
        if m["grade"]:
            assert m["points"] > 0
        if c.cell_type == "code" and m["solution"]:
            assert "### BEGIN SOLUTION" in c.source and "### END SOLUTION" in c.source and not m["locked"]
        if c.cell_type == "code" and m["grade"]:
            assert m["locked"] and not m["solution"] and c.source.rstrip().endswith(".require()")
        if c.cell_type == "markdown":
            assert m["solution"] and m["grade"] and "Rubric" in c.source
    assert any(c.metadata.nbgrader["grade"] and c.cell_type == "code" for c in graded)
    student = nbformat.read(os.path.join(ROOT, "exercises", os.path.basename(path)), as_version=4)
    kept = [c for c in nb.cells if not (c.cell_type == "code" and c.source.lstrip().startswith("# SOLUTION ONLY"))]
    assert [c.metadata.get("nbgrader") for c in student.cells] == [c.metadata.get("nbgrader") for c in kept]
    text = "\n".join(c.source for c in student.cells)
    assert "SOLUTION" not in text and "Rubric" not in text
