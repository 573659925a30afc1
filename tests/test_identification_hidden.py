"""Tests that HIDE an effect: the reference rig is built with an effect drawn at random from the
issue's ranges (pendcon_course.refrig.EFFECT_RANGES) or with none, the Sect. II protocol is recorded
to CSV files, and the diagnosis sees only those files. It must name the cause and find the parameters
within the issue's tolerances (resonance omega 3 %, d 30 %, k 25 %; gain 3 %; delay or lag 25 %).
Fixed seeds, so CI is deterministic; several draws per cause."""
import numpy as np
import pytest

from pendcon_course import dataio
from pendcon_course.identification import diagnose
from pendcon_course.refrig import Effect, ReferenceRig, draw_effect, section_ii_experiments

TOL = {("resonance", "omega"): 0.03, ("resonance", "damping"): 0.30, ("resonance", "k"): 0.25,
       ("gain", "factor"): 0.03, ("delay", "tau"): 0.25, ("actuator_lag", "T"): 0.25}

DRAWS = [(c, s) for c in ("resonance", "delay", "actuator_lag", "gain", "friction") for s in (1, 2, 3)]


def _blind(tmp_path, effect, seed, deviations=None):
    """Record the protocol on a rig with ``effect`` to files; load them back (all the diagnosis gets)."""
    recs = section_ii_experiments(ReferenceRig(seed=1000 + seed, effect=effect, deviations=deviations))
    paths = []
    for stem, rec in recs.items():
        p = tmp_path / f"{stem}.csv"
        dataio.save(p, rec)
        paths.append(p)
    return diagnose([dataio.load(p) for p in paths])


@pytest.mark.slow
@pytest.mark.parametrize("cause,seed", DRAWS)
def test_hidden_effect_is_found(tmp_path, cause, seed):
    effect = draw_effect(cause, np.random.default_rng(seed))
    d = _blind(tmp_path, effect, seed)
    if cause == "gain" and abs(effect.parameters["factor"] - 1.0) <= TOL[("gain", "factor")]:
        # a draw within the tolerance of no effect at all: `none` (factor 1) is also a right answer
        if d.cause == "none":
            assert 1.0 == pytest.approx(effect.parameters["factor"], rel=TOL[("gain", "factor")])
            return
    assert d.cause == cause, f"{effect}: diagnosed {d.cause}: {d.evidence}"
    for name, true in effect.parameters.items():
        tol = TOL.get((cause, name))
        if tol is not None:
            assert d.parameters[name] == pytest.approx(true, rel=tol), (effect, d.parameters)
    # the extension explains the data: the fit gets better on every file that shows the effect
    gain = [d.fit_after[k] - d.fit_before[k] for k in d.fit_before]
    assert max(gain) > 1.0 and min(gain) > -1.0, (d.fit_before, d.fit_after)


@pytest.mark.slow
@pytest.mark.parametrize("seed", (1, 2))
def test_no_effect_is_none(tmp_path, seed):
    d = _blind(tmp_path, Effect("none"), seed)
    assert d.cause == "none", d.evidence
    assert d.parameters == {}
    assert d.fit_after == d.fit_before


@pytest.mark.slow
def test_effect_outside_the_catalogue_is_unexplained(tmp_path):
    # the upper link 40 % heavier than its model: a mechanical error no input extension or joint-1
    # friction can imitate
    d = _blind(tmp_path, Effect("none"), 7, deviations={"m2": 1.4})
    assert d.cause == "unexplained", d.evidence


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
