"""Graders of the exercises of notebook 01: typical wrong answers get the intended hint."""
import numpy as np
import pytest

from pendcon_course.exercises import check_linearization
from pendcon_course.exercises.ex01_pole_zero import check_pole_zero, student_rig
from pendcon_course.linearize import linear_model, pole_zero_structure, up_up
from pendcon_course.parameters import NOMINAL


def _true_linearization(p):
    g = up_up(p)
    return np.asarray(g.A), np.asarray(g.B)


def test_linearization_checker_names_typical_mistakes():
    assert check_linearization(_true_linearization, "alice")
    assert check_linearization(_true_linearization)       # the default id (STUDENT_ID / hub user)
    fb = check_linearization(lambda p: (_true_linearization(p)[0], -_true_linearization(p)[1]))
    assert not fb and "wrong sign" in str(fb)
    fb = check_linearization(lambda p: (linear_model("down-down", p).A, linear_model("down-down", p).B))
    assert not fb and "hanging position" in str(fb)
    A0, B0 = _true_linearization(NOMINAL)
    fb = check_linearization(lambda p: (A0, B0))
    assert not fb and "hard-coded" in str(fb)
    fb = check_linearization(lambda p: (_true_linearization(p)[0], _true_linearization(p)[1] / p.k))
    assert not fb and "multiply by p.k" in str(fb)


def test_linearization_uses_the_students_own_rig():
    """A function right only for the nominal parameters fails; the student's rig depends on the id."""
    from pendcon_course.exercises.ex01_linearization import _perturbed
    from pendcon_course.exercises.variant import rng
    a, b = _perturbed(rng("alice", "ex01_linearization")), _perturbed(rng("bob", "ex01_linearization"))
    assert a != b and a != NOMINAL


def _pz(p):
    z = pole_zero_structure(p)
    return z.omega_1, z.omega_2, z.omega_z1, z.omega_z2


@pytest.mark.parametrize("student", ["alice", "bob", "x9"])
def test_pole_zero_true_answer_passes_and_rigs_differ(student):
    assert check_pole_zero(_pz, student)
    assert student_rig(student) != NOMINAL


def test_pole_zero_closed_form_agrees_with_the_state_space_model():
    """The grader's reference (eigenvalues and transfer-function zeros of up_up) against the closed
    form of the quadratic in s^2 (an independent computation)."""
    p = student_rig("alice")
    J1, J2, b, a1, a2 = p.J1(), p.J2, p.b, p.a1, p.a2
    s2 = np.sort(np.roots([J1 * J2 - b * b, -(a2 * J1 + a1 * J2), a1 * a2]).real)
    want = (*np.sqrt(s2), np.sqrt(a2 / (J2 + b)), np.sqrt(a2 / J2))
    np.testing.assert_allclose(_pz(p), want, rtol=1e-8)


def test_pole_zero_checker_names_typical_mistakes():
    hz = lambda p: tuple(np.array(_pz(p)) / (2 * np.pi))  # noqa: E731
    assert "in Hz" in str(check_pole_zero(hz, "alice"))
    swapped = lambda p: tuple(np.array(_pz(p))[[0, 1, 3, 2]])  # noqa: E731
    assert "swapped" in str(check_pole_zero(swapped, "alice"))

    def uncoupled(p):
        w = np.sort(np.sqrt([p.a1 / p.J1(), p.a2 / p.J2]))
        return w[0], w[1], np.sqrt(p.a2 / p.J2), np.sqrt(p.a2 / p.J2)
    assert "coupling b" in str(check_pole_zero(uncoupled, "alice"))
    mine = _pz(student_rig("alice"))
    fb = check_pole_zero(lambda p: mine, "alice")
    assert not fb and "do not type in numbers" in str(fb)
    fb = check_pole_zero(lambda p: (np.nan,) * 4, "alice")
    assert not fb and "cos(pi) = -1" in str(fb)

    def J1S_only(p):
        J1, J2, b, a1, a2 = p.J1S, p.J2, p.b, p.a1, p.a2
        w = np.sort(np.sqrt(np.roots([J1 * J2 - b * b, -(a2 * J1 + a1 * J2), a1 * a2]).real))
        return w[0], w[1], np.sqrt(a2 / (J2 + b)), np.sqrt(a2 / J2)
    with np.errstate(invalid="ignore"):
        fb = check_pole_zero(J1S_only, "alice")
    assert not fb and ("parallel axes" in str(fb) or "cos(pi) = -1" in str(fb))
