"""Exercises: generated from the solutions, solutions pass their checks, stubs and typical mistakes
get feedback a student can act on."""
import glob
import os

import nbformat
import numpy as np
import pytest

from pendcon_course.exercises import check_nrmse, check_pole_placement
from pendcon_course.exercises.build import (ROOT, run_notebook, stale, strip_markdown, strip_solution,
                                            student_notebook)
from pendcon_course.exercises.checks import Feedback, NotYet

SOLUTIONS = sorted(glob.glob(os.path.join(ROOT, "solutions", "*.ipynb")))
MINE = [p for p in SOLUTIONS if os.path.basename(p)[:4] in ("ex01", "ex02", "ex03", "ex04")]
SLOW = ("ex02_detective.ipynb",)   # simulates its experiments (the delay-or-lag grader takes a second)
_run = run_notebook


def solution_ns(name: str, student_id: str = "test") -> dict:
    """The namespace of a solution notebook's code cells except grade and SOLUTION ONLY cells (the
    student's functions, to build typical wrong answers from)."""
    ns = {"__name__": "__main__"}
    for cell in nbformat.read(os.path.join(ROOT, "solutions", name), as_version=4).cells:
        if cell.cell_type != "code" or cell.metadata.get("nbgrader", {}).get("grade"):
            continue
        if cell.source.lstrip().startswith("# SOLUTION ONLY"):
            continue
        src = cell.source.replace('STUDENT_ID = ""', f"STUDENT_ID = {student_id!r}", 1)
        exec(compile(src, name, "exec"), ns)  # noqa: S102 - the course's own notebooks
    return ns


def _slow_marked(paths):
    return [pytest.param(p, marks=pytest.mark.slow) if os.path.basename(p) in SLOW else p for p in paths]


def test_there_are_exercises_and_they_are_up_to_date():
    assert len(SOLUTIONS) >= 3
    assert stale() == []


def test_every_course_notebook_01_04_has_two_exercises():
    names = [os.path.basename(p) for p in MINE]
    for nn in ("01", "02", "03", "04"):
        assert len([n for n in names if n.startswith(f"ex{nn}_")]) >= 2, names


@pytest.mark.parametrize("path", _slow_marked(MINE), ids=os.path.basename)
@pytest.mark.parametrize("student", ["alice", "bob", "x9", ""])   # "": the default id, as nbgrader runs it
def test_solutions_pass(path, student, monkeypatch):
    monkeypatch.delenv("JUPYTERHUB_USER", raising=False)
    shown = _run(path, student)
    assert shown and all(fb.passed for fb in shown), shown


@pytest.mark.parametrize("path", MINE, ids=os.path.basename)
def test_student_versions_run_and_say_not_yet(path):
    shown = _run(os.path.join(ROOT, "exercises", os.path.basename(path)))   # no exception escapes
    assert shown and not any(fb.passed for fb in shown)
    assert all("NotImplementedError" in str(fb) for fb in shown), shown


@pytest.mark.parametrize("path", MINE, ids=os.path.basename)
def test_nbgrader_metadata_and_a_free_text_answer(path):
    nb = nbformat.read(path, as_version=4)
    meta = [c.metadata["nbgrader"] for c in nb.cells if "nbgrader" in c.metadata]
    ids = [m["grade_id"] for m in meta]
    assert len(ids) == len(set(ids)), ids
    grades = [m for m in meta if m["grade"]]
    assert grades and all(m["points"] > 0 for m in grades)
    assert all(m["schema_version"] == 3 for m in meta)
    for c in nb.cells:
        if c.cell_type == "code" and "BEGIN SOLUTION" in c.source:
            assert c.metadata["nbgrader"]["solution"], c.source[:60]
    text = [c for c in nb.cells
            if c.cell_type == "markdown" and c.metadata.get("nbgrader", {}).get("solution")]
    assert text and all("Rubric" in c.source for c in text)
    if any("STUDENT_ID" in c.source for c in nb.cells):
        first = next(c for c in nb.cells if c.cell_type == "code")
        assert first.source.startswith('STUDENT_ID = ""')


@pytest.mark.parametrize("mark", ["#", "###"])
def test_strip_solution_keeps_indentation_and_rejects_unclosed_blocks(mark):
    src = f"def f():\n    {mark} BEGIN SOLUTION\n    return 1\n    {mark} END SOLUTION\nx = 2"
    assert strip_solution(src) == "def f():\n    # YOUR CODE HERE\n    raise NotImplementedError()\nx = 2"
    with pytest.raises(ValueError, match="never closed"):
        strip_solution(f"{mark} BEGIN SOLUTION\nx = 1")
    with pytest.raises(ValueError, match="without"):
        strip_solution(f"x = 1\n{mark} END SOLUTION")
    # a comment that only mentions the words is no marker
    assert strip_solution("x = 1  # BEGIN SOLUTION here") == "x = 1  # BEGIN SOLUTION here"


def test_hidden_tests_are_dropped():
    src = "assert f(1) == 1\n### BEGIN HIDDEN TESTS\nassert f(2) == 4\n### END HIDDEN TESTS\nprint('ok')"
    assert strip_solution(src) == "assert f(1) == 1\nprint('ok')"


def _nb():
    from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook
    sol = {"nbgrader": {"solution": True, "grade": False, "locked": False, "grade_id": "f",
                        "schema_version": 3}}
    grade = {"nbgrader": {"grade": True, "solution": False, "locked": True, "points": 2,
                          "grade_id": "t", "schema_version": 3}}
    text = {"nbgrader": {"solution": True, "grade": True, "locked": False, "points": 1,
                         "grade_id": "q", "schema_version": 3}}
    return new_notebook(cells=[
        new_markdown_cell("# Title"),
        new_code_cell("def f(x):\n    ### BEGIN SOLUTION\n    return x\n    ### END SOLUTION",
                      metadata=sol, outputs=[], execution_count=3),
        new_code_cell("whole = 1", metadata=dict(sol, nbgrader=dict(sol["nbgrader"], grade_id="w"))),
        new_code_cell("assert f(1) == 1", metadata=grade),
        new_markdown_cell("Rubric: 1 point for naming the delay.", metadata=text),
        new_markdown_cell("Say why.\nBEGIN SOLUTION\nBecause.\nEND SOLUTION", metadata=text),
        new_code_cell("# SOLUTION ONLY\nsecret = 1"),
    ])


def test_student_notebook_keeps_nbgrader_metadata_and_replaces_answers():
    nb = _nb()
    st = student_notebook(nb)
    assert len(st.cells) == 6                                     # the SOLUTION ONLY cell is dropped
    assert [c.metadata for c in st.cells] == [c.metadata for c in nb.cells[:6]]
    assert [c.get("id") for c in st.cells] == [c.get("id") for c in nb.cells[:6]]
    assert st.cells[1].source == "def f(x):\n    # YOUR CODE HERE\n    raise NotImplementedError()"
    assert st.cells[1].execution_count is None and st.cells[1].outputs == []
    assert st.cells[2].source == "# YOUR CODE HERE\nraise NotImplementedError()"  # nbgrader: whole cell
    assert st.cells[3].source == "assert f(1) == 1"
    assert st.cells[4].source == "YOUR ANSWER HERE"                # the rubric is not shown
    assert st.cells[5].source == "Say why.\nYOUR ANSWER HERE"
    assert strip_markdown("a\nb") == "YOUR ANSWER HERE"
    nbformat.validate(st)


def test_build_and_check_name_the_notebook_on_a_bad_marker(tmp_path, capsys):
    from pendcon_course.exercises import build as b
    (tmp_path / "solutions").mkdir()
    (tmp_path / "exercises").mkdir()
    nb = _nb()
    nbformat.write(nb, tmp_path / "solutions" / "ex99_x.ipynb")
    assert b.stale(str(tmp_path)) == [str(tmp_path / "exercises" / "ex99_x.ipynb")]
    b.build(str(tmp_path))
    assert b.stale(str(tmp_path)) == []
    first = (tmp_path / "exercises" / "ex99_x.ipynb").read_text()
    b.build(str(tmp_path))                                        # a rebuild writes the same bytes
    assert (tmp_path / "exercises" / "ex99_x.ipynb").read_text() == first
    nb.cells[1].source = "### BEGIN SOLUTION\nx = 1"
    nbformat.write(nb, tmp_path / "solutions" / "ex99_x.ipynb")
    with pytest.raises(ValueError, match=r"solutions/ex99_x.ipynb: cell 2: 'BEGIN SOLUTION' is never closed"):
        b.build(str(tmp_path))


def test_require_raises_not_yet_rendered_without_traceback(capsys):
    fb = Feedback("x").fail("a hint")
    with pytest.raises(NotYet) as info:
        fb.require()
    assert info.value._render_traceback_() == ["x: NOT YET", "  - a hint"]
    ok = Feedback("y").note("fine")
    assert ok.require() is None          # printed, not displayed: nbgrader reads a value as credit
    assert capsys.readouterr().out == "y: PASSED\n  - fine\n"


def test_nrmse_checker_names_typical_mistakes():
    ok = lambda y, yh: 100 * (1 - np.linalg.norm(y - yh) / np.linalg.norm(y - np.mean(y)))  # noqa: E731
    assert check_nrmse(ok)
    assert "percent" in str(check_nrmse(lambda y, yh: ok(y, yh) / 100))
    assert "not |y|" in str(check_nrmse(lambda y, yh: 100 * (1 - np.linalg.norm(y - yh) / np.linalg.norm(y))))
    r2 = lambda y, yh: 100 * (1 - np.sum((y - yh) ** 2) / np.sum((y - np.mean(y)) ** 2))  # noqa: E731
    assert "R^2" in str(check_nrmse(r2))


def test_pole_placement_checker_sign_and_repeated_poles():
    import control as ct
    assert check_pole_placement(lambda A, B, p: ct.acker(A, B, p))
    assert "sign convention" in str(check_pole_placement(lambda A, B, p: -ct.acker(A, B, p)))
    from scipy.signal import place_poles
    fb = check_pole_placement(lambda A, B, p: place_poles(A, B, p).gain_matrix)
    assert not fb and "Ackermann" in str(fb)
