"""Exercise 06a (W_Delta covers the all-pass; the D-K history explained): solution, student version,
the free-text cell hides its rubric, typical wrong covers."""
import os

import control as ct
import nbformat
import pytest

from pendcon_course.exercises.build import ROOT
from tests.exercise_helpers import assert_solution_passes, assert_student_version_not_yet
from pendcon_course.exercises.ex06_dk_history import allpass_time_constant, check_w_delta_cover
from pendcon_course.robust.uncertainty import w_delta

NB = "ex06_dk_history.ipynb"


@pytest.mark.parametrize("sid", ["alice", "bob", "carol"])
def test_solution_passes(sid):
    assert_solution_passes(NB, sid)


def test_student_version_says_not_yet_and_hides_the_rubric():
    assert_student_version_not_yet(NB)
    nb = nbformat.read(os.path.join(ROOT, "exercises", NB), as_version=4)
    text = [c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade") and c.cell_type == "markdown"]
    assert len(text) == 1 and "Rubric" not in text[0].source and "YOUR ANSWER HERE" in text[0].source
    assert text[0].metadata["nbgrader"]["points"] == 2


def test_time_constant_is_personal():
    assert 0.0015 <= allpass_time_constant("alice") <= 0.006
    assert allpass_time_constant("alice") != allpass_time_constant("bob")


def test_the_papers_constants_do_not_cover():
    # as printed: W_inf = 1, omega* = 300 rad/s, k = 0.001
    fb = check_w_delta_cover(lambda T: ct.tf([1.0, 0.3], [1.0, 300.0]), "alice")
    assert not fb and "tends to 2" in str(fb)


def test_milliseconds_are_named():
    fb = check_w_delta_cover(lambda T: w_delta(T / 1e3), "alice")
    assert not fb and "milliseconds" in str(fb)


def test_a_hard_coded_corner_is_named():
    T0 = allpass_time_constant("alice")
    fb = check_w_delta_cover(lambda T: w_delta(T0), "alice")
    assert not fb and "hard-coded" in str(fb)


def test_a_needlessly_large_cover_is_named():
    fb = check_w_delta_cover(lambda T: 10 * w_delta(T), "alice")
    assert not fb and "conservative" in str(fb)


def test_an_unstable_weight_is_refused():
    fb = check_w_delta_cover(lambda T: ct.tf([2.1, 1.0], [1.0, -1.0 / T]), "alice")
    assert not fb and "stable" in str(fb)
