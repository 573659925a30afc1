"""Tests that HIDE the truth on randomly drawn rigs (never only the course's own): a rig drawn around
the course's (masses, lengths, inertias x0.7-1.3, friction of both joints x0.3-3), the reference rig's
documented small deviations on top of it (so the profile the diagnosis is given is, like a calibrated
one, a few per cent off), and an effect of each cause drawn from the registry, all seeded by
(cause, seed). The diagnosis sees only the recorded CSV files.

Required: the right cause when the diagnosis is given the drawn rig's profile (or ``none`` where the
drawn effect is invisible to the protocol: checked against the truth's own noise-free simulation), its
parameters within the registry's tolerance where the diagnosis says they are pinned; ``none`` when
nothing is hidden; ``parameters`` when the diagnosis is given the course's profile for a drawn rig;
never an input cause when the profile is wrong and an effect is hidden as well; ``unexplained`` for two
effects at once. The default run has one draw per cause on a shortened
protocol; more draws and the full protocol are marked slow."""
import numpy as np
import pytest

from pendcon_course.causes import get
from pendcon_course.identification import diagnose
from pendcon_course.identification import selection as sel
from pendcon_course.identification.comparison import measured, simulate_record
from pendcon_course.parameters import NOMINAL
from pendcon_course.plant import Plant
from pendcon_course.refrig import SECTION_II_PLAN, Effect, ReferenceRig
from tests.identification_helpers import drawn, record

SHORT = tuple(p for p in SECTION_II_PLAN if p[0] in ("step_long", "step_fast", "sine_50", "sine_300",
                                                     "sine_2470", "chirp"))
"""The shortened protocol of the default run: both steps, three sines, the chirp (200-6000 rad/s)."""


def visible(recs, rig_params, effect, tolerance=sel.DEFAULT_TOLERANCE):
    """Mean over records of the truth's change of the noise-free simulation in floor variances: below
    1 the protocol cannot see the effect (it changes the response by less than noise and tolerance)."""
    nom = Plant.nominal(params=rig_params)
    true = effect.apply(nom)
    out = []
    for r in recs:
        y = measured(r)
        fl = np.array([sel.floor_sigma(y[:, j], sel.noise_sigma(y[:, j]), tolerance) for j in range(2)])
        d = (simulate_record(true, r) - simulate_record(nom, r)) / fl
        out.append(float(np.mean(d ** 2)))
    return float(np.mean(out))


def check_effect(tmp_path, cause, seed, plan=SHORT):
    rig_params, effect = drawn(cause, seed)
    rig = ReferenceRig(seed=1000 + seed, effect=effect, params=rig_params)   # documented deviations on top
    recs = record(tmp_path, rig, plan)
    d = diagnose(recs, params=rig_params)
    if d.cause == "none":
        assert visible(recs, rig_params, effect) < sel.NONE_MISFIT, (effect, d.evidence)
        return d
    named = {d.cause, *d.ties}
    assert cause in named, f"{effect}: diagnosed {d.cause} (ties {d.ties}): {d.evidence}"
    if d.cause != cause:
        return d
    assert set(d.intervals) == set(get(cause).names)
    for name, (lo, hi) in d.intervals.items():
        assert lo <= d.parameters[name] <= hi
    # (that the intervals hold the truth at their stated rate is a coverage study over many draws:
    # tests/test_diagnosis_intervals.py; a single draw may miss with 5 % probability per parameter)
    for name, true in effect.parameters.items():
        tol = get(cause).tolerance.get(name)
        if tol is not None and d.next_experiment is None:     # pinned: the point estimate too
            assert d.parameters[name] == pytest.approx(true, rel=tol), (effect, d.parameters)
    # the extension explains the data: the fit gets better where the effect shows, and, where the
    # records pin the parameters, worse nowhere (an unpinned fit may trade one file against another)
    gain = [d.fit_after[k] - d.fit_before[k] for k in d.fit_before]
    assert max(gain) > 1.0 and sum(gain) > 0, (d.fit_before, d.fit_after)
    if d.next_experiment is None:
        assert min(gain) > -1.0, (d.fit_before, d.fit_after)
    return d


CAUSES = ("resonance", "delay", "actuator_lag", "gain", "friction")


@pytest.mark.parametrize("cause", CAUSES)
def test_hidden_effect_on_a_drawn_rig_is_found(tmp_path, cause):
    check_effect(tmp_path, cause, 1)


FRICTION_NEAR_STICKING = pytest.mark.xfail(strict=True, reason=(
    "known limit, measured 2026-12-16: joint-1 friction drawn 2.7x the drawn rig's (r_c 0.039 N m against "
    "the 2 V step's 0.062 N m) leaves the long step near sticking, where the reference rig's documented "
    "1-2 % deviations show: friction alone leaves 2.5 floor variances (15.8 on step_long, also with twice "
    "the iterations), the 9-term mechanics fit 0.9 with J2, b, a2 moved 8 %, so `parameters` is named "
    "(its fit does find r_phi_c 0.040, r_phi_v 0.0066: the truth)"))


@pytest.mark.slow
@pytest.mark.parametrize("cause,seed", [pytest.param(c, s, marks=FRICTION_NEAR_STICKING)
                                        if (c, s) == ("friction", 3) else (c, s)
                                        for c in CAUSES for s in (2, 3)])
def test_hidden_effect_on_a_drawn_rig_is_found_more_draws(tmp_path, cause, seed):
    check_effect(tmp_path, cause, seed, plan=SECTION_II_PLAN)


@pytest.mark.parametrize("seed", (1,))
def test_nothing_hidden_on_a_drawn_rig_is_none(tmp_path, seed):
    rig_params, _ = drawn("none", seed)
    recs = record(tmp_path, ReferenceRig(seed=1000 + seed, effect=Effect("none"), params=rig_params), SHORT)
    d = diagnose(recs, params=rig_params)
    assert d.cause == "none", d.evidence
    assert d.parameters == {} and d.intervals == {} and d.next_experiment is None
    assert d.fit_after == d.fit_before


@pytest.mark.parametrize("seed", (1, 2))
def test_a_drawn_rig_against_the_course_profile_is_parameters(tmp_path, seed):
    # the mechanics are off (the diagnosis is given the course's rig, the records come from a drawn
    # one): `parameters`, with the changed base parameters and their intervals
    rig_params, effect = drawn("none", seed)
    recs = record(tmp_path, ReferenceRig(seed=1000 + seed, effect=effect, params=rig_params), SHORT)
    d = diagnose(recs, params=NOMINAL)
    assert d.cause == "parameters", d.evidence
    assert d.parameters and set(d.intervals) == set(d.parameters)
    assert "calibrate" in d.evidence
    from pendcon_course.identification.mechanics_fit import base_parameters
    nom = base_parameters(NOMINAL)
    for k, (lo, hi) in d.intervals.items():
        assert not lo <= nom[k] <= hi       # changed: the course's value is outside the interval


@pytest.mark.parametrize("cause", ("delay", "gain"))
def test_a_drawn_rig_with_an_effect_against_the_course_profile_names_no_input_cause(tmp_path, cause):
    # mechanics off and an effect: `parameters` (calibrate first) or, where the quick mechanics fit
    # cannot separate the two, `unexplained`; never the input cause fitted to the wrong mechanics
    rig_params, effect = drawn(cause, 2)
    recs = record(tmp_path, ReferenceRig(seed=1002, effect=effect, params=rig_params), SHORT)
    d = diagnose(recs, params=NOMINAL)
    assert d.cause in ("parameters", "unexplained"), d.evidence


def test_two_effects_at_once_are_unexplained(tmp_path):
    # a resonance and a 20 ms dead time together: each single cause explains one half of the
    # protocol only, and the mechanics explain neither
    rig = ReferenceRig(seed=77, effect=Effect("resonance", {"omega": 2600.0, "damping": 0.04, "k": 190.0}))
    object.__setattr__(rig, "plant", rig.plant.with_(delay=0.02))
    d = diagnose(record(tmp_path, rig, SHORT))
    assert d.cause == "unexplained", d.evidence
    assert d.parameters == {} and d.intervals == {}
