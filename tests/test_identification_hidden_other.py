"""Hidden effects on the course's own rig: twice the usual parameter deviations and no effect are the
mechanics (`parameters`, not a gain), a delay that slow data cannot tell from a lag (both named, with
the experiment that separates them), friction without deviations comes back exactly. (Drawn rigs and
every cause: test_diagnosis_hidden.py.)"""
import pytest

from pendcon_course.identification import diagnose
from pendcon_course.refrig import Effect, ReferenceRig, section_ii_experiments
from tests.identification_helpers import blind


@pytest.mark.slow
def test_mechanics_that_are_off_are_parameters_not_a_gain(tmp_path):
    # the upper link 40 % heavier than its model (the issue: "twice the usual parameter deviations and
    # no effect at all are diagnosed as gain 0.990"): the mechanics, pointing to calibrate
    d = blind(tmp_path, Effect("none"), 7, deviations={"m2": 1.4})
    assert d.cause == "parameters", d.evidence
    assert "calibrate" in d.evidence
    assert {"a2", "b"} & set(d.parameters), d.parameters      # m2 enters a2 = m2 l2 g and b = m2 l2 L


def test_delay_and_lag_alike_in_slow_data_are_both_named():
    # with only the 1 ms records (long step, 50 rad/s sine) a 6 ms dead time and a 6 ms lag look
    # alike: the diagnosis must say so, rank both, each with its parameter near the truth, and name the
    # experiment that separates them (a sine near 1/tau, sampled well below tau)
    recs = section_ii_experiments(ReferenceRig(seed=5, effect=Effect("delay", {"tau": 0.006})))
    d = diagnose([recs["step_long"], recs["sine_50"]])
    named = {d.cause, *d.ties}
    assert named == {"delay", "actuator_lag"}, (d.cause, d.ties, d.evidence)
    assert "equally well" in d.evidence
    ranked = {c["cause"]: c["parameters"] for c in d.candidates[:2]}
    assert set(ranked) == {"delay", "actuator_lag"}
    assert ranked["delay"]["tau"] == pytest.approx(0.006, rel=0.25)
    e = d.next_experiment
    assert e is not None and e["experiment"] == "sine"
    assert 0.3 / 0.006 < e["frequency"] < 3 / 0.006 and e["sample_time"] <= 0.006 / 8


@pytest.mark.slow
def test_friction_is_consistent_on_a_rig_without_deviations(tmp_path):
    # the rig's small parameter deviations bias r_v upward (output error turns the unmodelled inertia
    # mismatch into damping); without them both values come back
    d = blind(tmp_path, Effect("friction", {"r_c": 0.02, "r_v": 0.004}), 3, deviations={})
    assert d.cause == "friction"
    assert d.parameters["r_c"] == pytest.approx(0.02, rel=0.05)
    assert d.parameters["r_v"] == pytest.approx(0.004, rel=0.05)
    for k, v in (("r_c", 0.02), ("r_v", 0.004)):
        assert d.intervals[k][0] <= v <= d.intervals[k][1]
