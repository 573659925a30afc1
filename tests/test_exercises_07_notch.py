"""Exercise 07a (notch weight for a variant spring): solution, student version, wrong notches."""
import numpy as np
import pytest

from tests.exercise_helpers import assert_solution_passes, assert_student_version_not_yet
from pendcon_course.exercises.ex07_notch import check_notch_design, spring_parameters
from pendcon_course.oscillatory import spring_frequency
from pendcon_course.parameters import NOMINAL

NB = "ex07_notch.ipynb"


@pytest.mark.parametrize("sid", ["alice", "bob", "carol", "s8"])   # s8: a soft spring, 10.1 rad/s
def test_solution_passes(sid):
    assert_solution_passes(NB, sid)


def test_student_version_says_not_yet():
    assert_student_version_not_yet(NB)


def test_spring_is_personal_and_away_from_the_course_spring():
    ws = [spring_frequency(spring_parameters(s)) for s in ("alice", "bob", "carol", "dave")]
    assert all(10.0 <= w <= 15.0 for w in ws) and len(set(ws)) == 4


def test_hertz_are_named():
    fb = check_notch_design(lambda p: (spring_frequency(p) / (2 * np.pi), 0.3, 400.0), "alice")
    assert not fb and "Hz" in str(fb)


def test_the_course_spring_is_named():
    fb = check_notch_design(lambda p: (spring_frequency(NOMINAL), 0.3, 400.0), "alice")
    assert not fb and "course's spring" in str(fb)


def test_a_weak_notch_misses_criterion_3():
    fb = check_notch_design(lambda p: (spring_frequency(p), 0.3, 30.0), "alice")
    assert not fb and "criterion 3 is partially" in str(fb) and "raise the notch's weight" in str(fb)


def test_an_impossible_damping_is_named():
    fb = check_notch_design(lambda p: (spring_frequency(p), 1.3, 400.0), "alice")
    assert not fb and "d_N must be below 1" in str(fb)


def test_a_centred_notch_on_a_soft_spring_is_told_it_hits_the_end_stop():
    """s8's spring (10.1 rad/s): the notch exactly on sqrt(c/m0) leaves the mode almost undamped and the
    released spring swings past z_max; the hint points above the mode, where the solution finds it."""
    assert spring_frequency(spring_parameters("s8")) < 10.4
    fb = check_notch_design(lambda p: (spring_frequency(p), 0.3, 400.0), "s8")
    assert not fb and "swings past its end stop" in str(fb) and "above the mode" in str(fb)
    assert check_notch_design(lambda p: (1.1 * spring_frequency(p), 0.3, 400.0), "s8")


def test_a_notch_below_the_spring_undamps_it():
    fb = check_notch_design(lambda p: (0.9 * spring_frequency(p), 0.3, 400.0), "s8")
    assert not fb and "not damped" in str(fb) and "at or below it undamps it" in str(fb)
