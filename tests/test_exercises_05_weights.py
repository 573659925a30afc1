"""Exercise 05a (weights to a specification): the solution passes for several ids, the student version
says NOT YET without a traceback, typical wrong weights get the intended hint."""
import pytest

from tests.exercise_helpers import assert_solution_passes, assert_student_version_not_yet
from pendcon_course.exercises.ex05_weights import START_WEIGHTS, check_weights_meet_spec, specification

NB = "ex05_weights.ipynb"


@pytest.mark.parametrize("sid", ["alice", "bob"])
def test_solution_passes(sid):
    assert_solution_passes(NB, sid)


def test_student_version_says_not_yet():
    assert_student_version_not_yet(NB)


def test_specification_is_personal_and_within_its_ranges():
    a, b = specification("alice"), specification("bob")
    assert a != b and a == specification(" Alice ")
    for s in (a, b):
        assert 0.075 <= s["peak_phi"] <= 0.10 and 8.0 <= s["peak_u"] <= 8.8 and 0.002 <= s["T_A"] <= 0.004


def test_the_start_weights_miss_the_peak():
    fb = check_weights_meet_spec(lambda spec: START_WEIGHTS, "alice")
    assert not fb and "peak angle is above" in str(fb) and "larger W_d" in str(fb)


def test_the_course_defaults_are_not_an_answer():
    from pendcon_course.robust.weights import DEFAULT_WEIGHTS
    fb = check_weights_meet_spec(lambda spec: DEFAULT_WEIGHTS, "alice")
    assert not fb and "START_WEIGHTS" in str(fb)


def test_a_small_disturbance_weight_misses_the_peak():
    fb = check_weights_meet_spec(lambda spec: START_WEIGHTS.with_(W_d=10.0), "alice")
    assert not fb and "peak angle is above" in str(fb)


def test_a_tiny_performance_level_has_no_controller():
    """k1 = 1e-3: gamma scales as 1 / k1 where the performance channel decides, past the synthesis's 1e6 bound.
    (A W2 corner at 1000 rad/s used to be refused too, by a stability-margin artefact of the synthesis:
    it has a controller, gamma 0.93.)"""
    fb = check_weights_meet_spec(lambda spec: START_WEIGHTS.with_(k1=1e-3), "alice")
    assert not fb and "no H-infinity controller" in str(fb) and "k1" in str(fb)


def test_strong_rejection_alone_loses_the_allpass():
    # W_d = 100 rejects the disturbance (peak 0.076 rad) but the loop takes an all-pass of only 3.5 ms
    sid = next(s for s in (f"s{i}" for i in range(200)) if specification(s)["T_A"] >= 0.0039)
    fb = check_weights_meet_spec(lambda spec: START_WEIGHTS.with_(W_d=100.0), sid)
    assert not fb and "unstable with the all-pass" in str(fb) and "lower level k2" in str(fb)


def test_a_high_effort_weight_can_cost_too_much_voltage():
    # k2 = 4e4 alone meets every peak angle (0.072 rad) and takes an all-pass of 3.1 ms, but commands
    # 8.13 V: too much for a student allowed 8.1 V with a short all-pass
    sid = next(s for s in (f"s{i}" for i in range(400))
               if specification(s)["peak_u"] <= 8.1 and specification(s)["T_A"] <= 0.0029)
    fb = check_weights_meet_spec(lambda spec: START_WEIGHTS.with_(k2=4e4), sid)
    assert not fb and "peak voltage" in str(fb) and "larger W_d" in str(fb)


def test_the_hardest_corner_of_the_specification_is_reachable():
    """peak 0.075 rad, 8.0 V and the 4 ms all-pass, the tightest of every range, are met by low effort
    and strong rejection (the solution's grid holds these weights)."""
    from pendcon_course.exercises.ex05_weights import closed_loop_facts
    from pendcon_course.robust.design import hinf_design
    corner = {"peak_phi": 0.075, "peak_u": 8.0, "T_A": 0.004, "d": 6.0}
    f = closed_loop_facts(hinf_design(START_WEIGHTS.with_(w_N=40.0, k2=3e3, W_d=200.0)).K, corner)
    assert f["stable_extended"] and f["stable_allpass"] and f["survives"]
    assert f["peak_phi"] <= corner["peak_phi"] and f["peak_u"] <= corner["peak_u"]
    for sid in ("alice", "bob", "s6"):
        s = specification(sid)
        assert s["peak_phi"] >= corner["peak_phi"] and s["peak_u"] >= corner["peak_u"] and s["T_A"] <= corner["T_A"]


def test_bad_types_and_values_are_named():
    assert "HinfWeights" in str(check_weights_meet_spec(lambda spec: [1, 2], "alice"))
    assert "names" in str(check_weights_meet_spec(lambda spec: {"kone": 1.0}, "alice"))
    assert "positive" in str(check_weights_meet_spec(lambda spec: START_WEIGHTS.with_(k1=-1.0), "alice"))
    assert "w_N1 < w_Z1 < w_N2" in str(check_weights_meet_spec(lambda spec: START_WEIGHTS.with_(w_Z1=500.0),
                                                               "alice"))
