"""Exercises: generated from the solutions, solutions pass their checks, stubs and typical mistakes
get feedback a student can act on."""
import glob
import os

import nbformat
import numpy as np
import pytest

from pendcon_course.exercises import check_linearization, check_nrmse, check_pole_placement
from pendcon_course.exercises.build import ROOT, stale, strip_solution
from pendcon_course.linearize import up_up

SOLUTIONS = sorted(glob.glob(os.path.join(ROOT, "solutions", "*.ipynb")))


def _run(path):
    """Execute a notebook's code cells in one namespace; return the printed feedback objects."""
    ns, shown = {}, []
    ns["print"] = lambda *a, **k: shown.extend(a)
    for cell in nbformat.read(path, as_version=4).cells:
        if cell.cell_type == "code":
            exec(compile(cell.source, path, "exec"), ns)  # noqa: S102 - our own notebooks
    return shown


def test_there_are_exercises_and_they_are_up_to_date():
    assert len(SOLUTIONS) >= 3
    assert stale() == []


@pytest.mark.parametrize("path", SOLUTIONS, ids=os.path.basename)
def test_solutions_pass(path):
    shown = _run(path)
    assert shown and all(fb.passed for fb in shown), shown


@pytest.mark.parametrize("path", SOLUTIONS, ids=os.path.basename)
def test_student_versions_run_and_say_not_yet(path):
    shown = _run(os.path.join(ROOT, "exercises", os.path.basename(path)))
    assert shown and not any(fb.passed for fb in shown)
    assert "NotImplementedError" in str(shown[0])


def test_strip_solution_keeps_indentation_and_rejects_unclosed_blocks():
    src = "def f():\n    # BEGIN SOLUTION\n    return 1\n    # END SOLUTION\nx = 2"
    assert strip_solution(src) == 'def f():\n    raise NotImplementedError("your code here")\nx = 2'
    with pytest.raises(ValueError, match="never closed"):
        strip_solution("# BEGIN SOLUTION\nx = 1")


def _true_linearization(p):
    g = up_up(p)
    return g.A, g.B


def test_linearization_checker_names_typical_mistakes():
    assert check_linearization(_true_linearization)
    fb = check_linearization(lambda p: (_true_linearization(p)[0], -_true_linearization(p)[1]))
    assert not fb and "wrong sign" in str(fb)
    from pendcon_course.linearize import linear_model
    fb = check_linearization(lambda p: (linear_model("down-down", p).A, linear_model("down-down", p).B))
    assert not fb and "hanging position" in str(fb)
    from pendcon_course.parameters import NOMINAL
    A0, B0 = _true_linearization(NOMINAL)
    fb = check_linearization(lambda p: (A0, B0))
    assert not fb and "hard-coded" in str(fb)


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
