"""Graders of the exercises of notebook 03: pole placement (Ackermann) and a controller to a drawn
specification; typical wrong answers get the intended hint."""
import numpy as np
import pytest

from pendcon_course.designs import pole_placement
from pendcon_course.designs.lq import lq
from pendcon_course.exercises import check_pole_placement
from pendcon_course.exercises.ex03_design_to_spec import PEAK_RANGE, SETTLE_RANGE, check_design, spec


def test_pole_placement_checker_sign_and_repeated_poles():
    import control as ct
    assert check_pole_placement(lambda A, B, p: ct.acker(A, B, p))
    assert "sign convention" in str(check_pole_placement(lambda A, B, p: -ct.acker(A, B, p)))
    from scipy.signal import place_poles
    fb = check_pole_placement(lambda A, B, p: place_poles(A, B, p).gain_matrix)
    assert not fb and "Ackermann" in str(fb)
    fb = check_pole_placement(lambda A, B, p: np.zeros((1, 2)))
    assert not fb and "K must be 1 x" in str(fb)


def test_spec_is_personal_and_in_range():
    a, b = spec("alice"), spec("bob")
    assert a != b and a == spec("ALICE")
    for s in (a, b):
        assert PEAK_RANGE[0] <= s["peak_max"] <= PEAK_RANGE[1]
        assert SETTLE_RANGE[0] <= s["settle_max"] <= SETTLE_RANGE[1] and s["d"] == 6.0


def test_a_good_design_passes_for_every_spec():
    """lambda = 1.0, gamma = 0.09 (on the course rig: peak 0.219 rad, settled at 1.67 s) meets the
    tightest corner of the ranges, PEAK_RANGE[0] = 0.30 rad and SETTLE_RANGE[0] = 2.5 s, for any id."""
    from pendcon_course.exercises.checks import Feedback
    from pendcon_course.exercises.ex03_design_to_spec import judge
    K = pole_placement(1.0, 0.09).K
    assert check_design(K, "alice") and check_design(pole_placement(1.0, 0.09), "bob")
    tight = {"d": 6.0, "peak_max": PEAK_RANGE[0], "settle_max": SETTLE_RANGE[0]}
    assert judge(Feedback("tightest corner"), K, tight)


@pytest.mark.parametrize("setting,hint", [
    ((0.5, 0.05), "falls at t ="),                        # the paper's acceptable setting: falls here
    ((1.0, 0.05), "stable on the nominal model only"),    # the paper's first choice
    ((1.0, 0.05), "the stability boundary of Fig. 3.1"),  # ... linear unstable, the limit keeps it up
    ((1.0, 0.08), "slower differentiators (larger gamma)"),   # just below the IdHFDyn's edge (0.09)
    ((0.8, 0.1), "the spec allows 0.35 rad"),             # too little bandwidth: peak 0.405 rad
    ((0.9, 0.12), "oscillates about up-up"),              # survives, but the friction limit cycle
])
def test_design_checker_names_typical_mistakes(setting, hint):
    fb = check_design(pole_placement(*setting).K, "alice")
    assert not fb and hint in str(fb), fb


def test_hunting_is_told_apart_from_slow_convergence():
    """A run that changes sign in its last second is the friction limit cycle; it goes away when the
    Coulomb terms of both joints are zero (the same controller then settles)."""
    from dataclasses import replace

    from pendcon_course import evaluation as ev
    from pendcon_course.exercises.ex03_design_to_spec import _settle_problem
    ext = ev.evaluation_plants()["extended"]
    K = pole_placement(0.9, 0.12).K
    run = ev.disturbance_response(K, ext, d=6.0, t_final=5.8)
    kind, size = _settle_problem(run.t, run.phi - np.pi)
    assert kind == "hunting" and size > ev.SETTLE_BAND
    no_coulomb = ext.with_(params=replace(ext.params, r_phi_c=0.0, r_psi_c=0.0))
    run = ev.disturbance_response(K, no_coulomb, d=6.0, t_final=5.8)
    assert ev.settling_time(run.t, run.phi - np.pi) is not None
    t = np.linspace(0.0, 5.0, 5001)
    kind, size = _settle_problem(t, 0.08 * np.exp(-t / 10.0))             # one-sided, converging
    assert kind == "slow" and size == pytest.approx(0.08 * np.exp(-0.4))
    ringing = 0.2 * np.exp(-t) * np.sin(2 * np.pi * 3 * t)               # decays by e per second
    assert _settle_problem(t, ringing)[0] == "slow"
    assert _settle_problem(t, 0.06 * np.sin(2 * np.pi * 3 * t))[0] == "hunting"


def test_design_checker_sign_slow_and_malformed():
    from pendcon_course.designs.h2 import h2
    fb = check_design(-pole_placement(1.0, 0.09).K, "alice")
    assert not fb and "u = K y + d" in str(fb)
    fb = check_design(lq().K, "alice")                     # the paper's LQ: falls under 6 V (III.5)
    assert not fb and "falls at t =" in str(fb)
    fb = check_design(h2().K, "alice")                     # the course's H2 settles only after 7.4 s
    assert not fb and "still converging" in str(fb) and "larger lambda" in str(fb)
    fb = check_design(np.ones((1, 3)), "alice")
    assert not fb and "K must be a control.StateSpace" in str(fb)

    def stub():
        raise NotImplementedError
    assert "NotImplementedError" in str(check_design(stub, "alice"))
