"""Exercise 06b (largest all-pass a controller takes): solution, student version, wrong answers."""
import numpy as np
import pytest

from tests.exercise_helpers import assert_solution_passes, assert_student_version_not_yet
from pendcon_course.exercises.ex06_allpass_margin import _stable, check_largest_allpass, reference_margin

NB = "ex06_allpass_margin.ipynb"


@pytest.mark.parametrize("sid", ["alice", "bob"])
def test_solution_passes(sid):
    assert_solution_passes(NB, sid)


def test_student_version_says_not_yet():
    assert_student_version_not_yet(NB)


def test_reference_margin_brackets_the_loss_of_stability():
    from pendcon_course.robust.design import hinf_design
    K = hinf_design().K
    T = reference_margin(K)
    assert 1e-3 < T < 1e-2                       # the H-infinity controller loses it near 4 ms
    assert _stable(K, 0.999 * T) and not _stable(K, 1.001 * T)
    assert _stable(K, T / 2)                     # the path below is stable too


def _answer(K):
    return reference_margin(K)


def test_milliseconds_are_named():
    fb = check_largest_allpass(lambda K: 1e3 * _answer(K), "alice")
    assert not fb and "milliseconds" in str(fb)


def test_past_the_first_loss_is_named():
    fb = check_largest_allpass(lambda K: 1.2 * _answer(K), "alice")
    assert not fb and "already unstable" in str(fb)


def test_stopping_early_is_named():
    fb = check_largest_allpass(lambda K: 0.8 * _answer(K), "alice")
    assert not fb and "stop too early" in str(fb)


def test_negative_and_non_numbers_are_named():
    assert "positive" in str(check_largest_allpass(lambda K: -0.004, "alice"))
    assert "one number" in str(check_largest_allpass(lambda K: "4 ms", "alice"))
    assert "finite" in str(check_largest_allpass(lambda K: np.nan, "alice"))
