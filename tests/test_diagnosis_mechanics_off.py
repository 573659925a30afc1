"""Mechanics that are off, with a large effect hidden on top: the diagnosis must say `parameters`
(calibrate first), or `unexplained` with evidence that says the mechanics look off as well; never an
input cause fitted to the wrong mechanics.

Each draw is a rig drawn around the course's (masses, lengths, inertias x0.7-1.3, friction x0.3-3,
the reference rig's documented deviations on top) diagnosed against the course's profile, with a
*large* effect of one cause hidden, drawn seeded by (cause, seed) from ranges well beyond what the
diagnosis would call small: a dead time of 15-50 ms, a lag of 10-30 ms, a gain of 0.6-0.8 or 1.25-1.6,
a resonance of 400-2000 rad/s with k 50-200, Coulomb friction at D1 x3-6. Everything is synthesized by
the course's reference rig (``pendcon_course/refrig.py``)."""
import numpy as np
import pytest

from pendcon_course.identification import diagnose
from pendcon_course.parameters import NOMINAL
from pendcon_course.refrig import Effect, ReferenceRig, cause_rng, draw_rig
from tests.identification_helpers import record
from tests.test_diagnosis_hidden import SHORT


def large_effect(cause, rng):
    """A large effect of ``cause`` drawn with ``rng`` (ranges in the module docstring)."""
    if cause == "delay":
        return Effect("delay", {"tau": float(rng.uniform(0.015, 0.05))})
    if cause == "actuator_lag":
        return Effect("actuator_lag", {"T": float(rng.uniform(0.01, 0.03))})
    if cause == "gain":
        f = rng.uniform(0.6, 0.8) if rng.random() < 0.5 else rng.uniform(1.25, 1.6)
        return Effect("gain", {"factor": float(f)})
    if cause == "resonance":
        return Effect("resonance", {"omega": float(np.exp(rng.uniform(np.log(400), np.log(2000)))),
                                    "damping": float(rng.uniform(0.02, 0.1)), "k": float(rng.uniform(50, 200))})
    if cause == "friction":
        return Effect("friction", {"r_c": float(NOMINAL.r_phi_c * rng.uniform(3, 6)),
                                   "r_v": float(NOMINAL.r_phi_v * rng.uniform(1, 3))})
    raise ValueError(cause)


def check(tmp_path, cause, seed):
    rng = cause_rng(f"mechanics_off:{cause}", seed)
    rig_params = draw_rig(rng)
    effect = large_effect(cause, rng)
    recs = record(tmp_path, ReferenceRig(seed=3000 + seed, effect=effect, params=rig_params), SHORT)
    d = diagnose(recs, params=NOMINAL)
    assert d.cause in ("parameters", "unexplained"), (effect, d.cause, d.evidence)
    assert "calibrate" in d.evidence, d.evidence
    if d.cause == "unexplained":
        assert "mechanics look off" in d.evidence, d.evidence
    else:
        assert d.parameters and set(d.intervals) == set(d.parameters)
    return d


@pytest.mark.slow          # the mechanics fit and its refit on top of the effect: some 20-30 s
def test_mechanics_off_and_a_large_dead_time(tmp_path):
    check(tmp_path, "delay", 1)


@pytest.mark.slow
@pytest.mark.parametrize("cause,seed", [("resonance", 1), ("actuator_lag", 2), ("gain", 2), ("friction", 3)])
def test_mechanics_off_and_a_large_effect_more_draws(tmp_path, cause, seed):
    check(tmp_path, cause, seed)
