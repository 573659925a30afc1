"""Tests that HIDE an effect, part 2: a gain or friction drawn from the issue's ranges, no effect at
all (`none`), an effect outside the catalogue (`unexplained`), and a delay that slow data cannot tell
from a lag (both named). The diagnosis sees only the recorded files."""
import pytest

from pendcon_course.identification import diagnose
from pendcon_course.refrig import Effect, ReferenceRig, section_ii_experiments
from tests.identification_helpers import blind
from tests.test_identification_hidden import check_found

DRAWS = [(c, s) for c in ("gain", "friction") for s in (1, 2, 3)]


@pytest.mark.slow
@pytest.mark.parametrize("cause,seed", DRAWS)
def test_hidden_effect_is_found(tmp_path, cause, seed):
    check_found(tmp_path, cause, seed)


@pytest.mark.slow
@pytest.mark.parametrize("seed", (1, 2))
def test_no_effect_is_none(tmp_path, seed):
    d = blind(tmp_path, Effect("none"), seed)
    assert d.cause == "none", d.evidence
    assert d.parameters == {}
    assert d.fit_after == d.fit_before


@pytest.mark.slow
def test_effect_outside_the_catalogue_is_unexplained(tmp_path):
    # the upper link 40 % heavier than its model: a mechanical error no input extension or joint-1
    # friction can imitate (a gain absorbs part of it, and is named as the best partial fit)
    d = blind(tmp_path, Effect("none"), 7, deviations={"m2": 1.4})
    assert d.cause == "unexplained", d.evidence
    assert d.parameters == {}


def test_delay_and_lag_alike_in_slow_data_are_both_named():
    # with only the 1 ms records (long step, 50 rad/s sine) a 6 ms dead time and a 6 ms lag look
    # alike: the diagnosis must say so and rank both, each with its parameter near the truth
    recs = section_ii_experiments(ReferenceRig(seed=5, effect=Effect("delay", {"tau": 0.006})))
    d = diagnose([recs["step_long"], recs["sine_50"]])
    named = {d.cause, *d.ties}
    assert named == {"delay", "actuator_lag"}, (d.cause, d.ties, d.evidence)
    assert "equally well" in d.evidence
    ranked = {c["cause"]: c["parameters"] for c in d.candidates[:2]}
    assert set(ranked) == {"delay", "actuator_lag"}
    assert ranked["delay"]["tau"] == pytest.approx(0.006, rel=0.25)


@pytest.mark.slow
def test_friction_is_consistent_on_a_rig_without_deviations(tmp_path):
    # the rig's small parameter deviations bias r_v upward (output error turns the unmodelled inertia
    # mismatch into damping: +60-90 % in the draws above); without them both values come back
    d = blind(tmp_path, Effect("friction", {"r_c": 0.02, "r_v": 0.004}), 3, deviations={})
    assert d.cause == "friction"
    assert d.parameters["r_c"] == pytest.approx(0.02, rel=0.05)
    assert d.parameters["r_v"] == pytest.approx(0.004, rel=0.05)
