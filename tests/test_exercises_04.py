"""Graders of the exercises of notebook 04: the LQ gain by its optimality condition, and an H2
controller to a drawn specification; typical wrong answers get the intended hint."""
import control as ct
import numpy as np
import pytest

from pendcon_course.designs.h2 import h2
from pendcon_course.designs.lq import lq, lq_gain
from pendcon_course.exercises.ex04_h2_to_spec import check_h2_design, spec
from pendcon_course.exercises.ex04_lq_weights import (augmented, check_lq_feedback, optimality_residual,
                                                      student_rig)


def _course(p, r, q_e):
    return lq_gain(r, q_e, params=p)[0]


def test_the_optimality_condition_holds_for_the_course_lq_and_fails_elsewhere():
    """The grader's test is independent of the course's lq_gain (python-control's Riccati solver):
    that gain meets r F + B^T P = 0, a perturbed stabilising gain does not."""
    p = student_rig("alice")
    F = _course(p, 1e-3, 0.5)
    assert optimality_residual(F, p, 1e-3, 0.5) < 1e-8
    assert optimality_residual(F * 1.01, p, 1e-3, 0.5) > 1e-3
    A, B = augmented(p)
    assert np.max(np.linalg.eigvals(A + B @ (1.01 * F)[None, :]).real) < 0


@pytest.mark.parametrize("student", ["alice", "bob"])
def test_lq_checker_passes_the_right_gain(student):
    assert check_lq_feedback(_course, student)


def test_lq_checker_names_typical_mistakes():
    assert "sign" in str(check_lq_feedback(lambda p, r, q: -_course(p, r, q), "alice"))
    assert "sqrt(r)" in str(check_lq_feedback(lambda p, r, q: _course(p, np.sqrt(r), q), "alice"))
    assert "r^2" in str(check_lq_feedback(lambda p, r, q: _course(p, r * r, q), "alice"))

    def swapped(p, r, q_e):
        A, B = augmented(p)
        C = np.array([[p.l2, 0.0, p.L, 0.0, q_e]])
        K, _, _ = ct.lqr(A, B, C.T @ C, np.array([[r]]))
        return -np.asarray(K).ravel()
    assert "swapped" in str(check_lq_feedback(swapped, "alice"))
    fixed = _course(student_rig("alice"), 1e-3, 0.5)
    fb = check_lq_feedback(lambda p, r, q: fixed, "alice")
    assert not fb and ("compute F from" in str(fb) or "not optimal" in str(fb))
    assert "5 finite gains" in str(check_lq_feedback(lambda p, r, q: np.ones(4), "alice"))


def test_h2_spec_is_personal():
    assert spec("alice") != spec("bob") and spec("alice")["rolloff_max"] == -50.0


def test_h2_checker_passes_a_good_design_and_names_typical_mistakes():
    assert check_h2_design(h2(sigma_w=2e-7, r=1e-3), "alice")  # peak 0.053 rad, settled at 1.11 s
    fb = check_h2_design(lq().K, "alice")                      # differentiators: -40 dB/decade
    assert not fb and "rolls off with -40" in str(fb)
    fb = check_h2_design(h2().K, "alice")                      # the course default: peak 0.220 rad
    assert not fb and "peak |phi - pi|" in str(fb) and "intermediate sigma_w" in str(fb)
    fb = check_h2_design(h2(sigma_w=1e-9).K, "alice")          # too slow a filter: falls
    assert not fb and "falls at t =" in str(fb) and "larger sigma_w" in str(fb)
    fb = check_h2_design(h2(sigma_w=1e-4).K, "alice")          # too fast a filter: the IdHFDyn
    assert not fb and "stable on the nominal model only" in str(fb) and "smaller sigma_w" in str(fb)
    assert "lambda" not in str(fb)                             # H2 hints, not pole placement's


def test_the_solution_grid_meets_the_tightest_spec():
    """The tightest corner of the ranges (peak 0.10 rad, settled within 1.5 s) is reachable:
    h2(sigma_w=2e-7, r=1e-3) meets it (it is in the solution's grid)."""
    from pendcon_course.exercises import ex04_h2_to_spec as ex
    from pendcon_course.exercises.checks import Feedback
    from pendcon_course.exercises.ex03_design_to_spec import judge
    tight = {"d": 6.0, "peak_max": ex.PEAK_RANGE[0], "settle_max": ex.SETTLE_RANGE[0]}
    assert judge(Feedback("tight"), h2(sigma_w=2e-7, r=1e-3).K, tight, hints=ex.H2_HINTS)
