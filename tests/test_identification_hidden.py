"""Tests that HIDE an effect (input dynamics): the reference rig is built with a resonance, a delay or
an extra lag drawn at random from the issue's ranges (pendcon_course.refrig.EFFECT_RANGES), the Sect. II
protocol is recorded to CSV files, and the diagnosis sees only those files. It must name the cause and
find the parameters within the issue's tolerances. Fixed seeds, so CI is deterministic; three draws per
cause. (Gain, friction, none and unexplained: test_identification_hidden_other.py.)"""
import numpy as np
import pytest

from pendcon_course.refrig import draw_effect
from tests.identification_helpers import TOL, blind

DRAWS = [(c, s) for c in ("resonance", "delay", "actuator_lag") for s in (1, 2, 3)]


def check_found(tmp_path, cause, seed):
    effect = draw_effect(cause, np.random.default_rng(seed))
    d = blind(tmp_path, effect, seed)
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
    # the extension explains the data: the fit gets better where the effect shows, worse nowhere
    gain = [d.fit_after[k] - d.fit_before[k] for k in d.fit_before]
    assert max(gain) > 1.0 and min(gain) > -1.0, (d.fit_before, d.fit_after)


@pytest.mark.slow
@pytest.mark.parametrize("cause,seed", DRAWS)
def test_hidden_effect_is_found(tmp_path, cause, seed):
    check_found(tmp_path, cause, seed)
