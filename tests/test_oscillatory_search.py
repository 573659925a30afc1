"""The seeded Sect. V search (spring attachment + Sect. V weights): draws, score, command line."""
import numpy as np
import pytest

from pendcon_course import parameters
from pendcon_course.facts.context import COURSE_TUNING
from pendcon_course.facts.registry import Fact
from pendcon_course.facts.search import draw_sect5
from pendcon_course.oscillatory.spring_search import (SPRING_RANGES, bar_inertia, draw_spring, main, refine_bar,
                                                      refine_notch, search, shortfall)
from pendcon_course.robust.weights import DEFAULT_WEIGHTS


def test_draws_are_reproducible_within_their_ranges_and_keep_the_mechanics():
    a = [draw_spring(np.random.default_rng(3), parameters.COURSE) for _ in range(2)]
    assert a[0] == a[1]
    rng = np.random.default_rng(4)
    for _ in range(50):
        p = draw_spring(rng, parameters.COURSE)
        for k in ("c", "m0", "L0", "z_max"):
            lo, hi, _ = SPRING_RANGES[k]
            assert lo * (1 - 1e-3) <= getattr(p, k) <= hi * (1 + 1e-3), k
        lo, hi, _ = SPRING_RANGES["m_bar"]
        assert bar_inertia(lo, p.L0) * 0.999 <= p.J_bar <= bar_inertia(hi, p.L0) * 1.001
        assert (p.m1, p.L, p.c_a, p.r_phi_c) == (parameters.COURSE.m1, parameters.COURSE.L,
                                                 parameters.COURSE.c_a, parameters.COURSE.r_phi_c)


def test_bar_inertia_is_the_thin_rod_formula():
    # the course's bar: 40 g, 0.30 m -> m l^2 / 12 = 3.0e-4 kg m^2 (parameters.J_bar)
    assert bar_inertia(0.040, 0.15) == pytest.approx(parameters.COURSE.J_bar, rel=1e-12)


def test_sect5_weight_draws_are_complete_sets_of_their_own():
    t = draw_sect5(np.random.default_rng(7), COURSE_TUNING, parameters.COURSE)
    assert t.hinf == COURSE_TUNING.hinf and t.mu == COURSE_TUNING.mu          # Sect. IV untouched
    for w in (t.bar, t.notch_weights):
        assert 200 <= w.k1 <= 1000 and 1e3 <= w.k2 <= 3e4 and 2 <= w.w_N <= 50 and 10 <= w.W_d <= 60
        assert w != DEFAULT_WEIGHTS
    ws = np.sqrt(parameters.COURSE.c / parameters.COURSE.m0)
    assert 0.95 * ws <= dict(t.notch)["w_s"] <= 1.05 * ws


def test_shortfall_is_zero_when_all_hold_and_grows_with_the_miss():
    ok = [Fact(f"V.{i}", "", "", True, {}) for i in range(1, 6)]
    assert shortfall(ok) == 0.0
    near = Fact("V.5", "", "", False, {"ratio": 0.55})
    far = Fact("V.5", "", "", False, {"ratio": 1.1})
    assert shortfall([far]) == pytest.approx(np.log(1.1 / 0.5))
    assert 0 < shortfall([near]) < shortfall([far])


def test_the_course_attachment_scores_first_in_a_zero_draw_search():
    r = search(seed=0, springs=0, top=1, tunings=0)
    assert r["best"]["candidate"] == 0
    assert r["best"]["spring"]["c"] == parameters.COURSE.c
    assert r["best"]["facts"]["V.1"]["holds"] and r["best"]["facts"]["V.2"]["holds"]


@pytest.mark.parametrize("arg,msg", [("c=oops", "name=number"), ("k=3", "unknown field")])
def test_bad_spring_argument_is_one_line_and_exit_2(arg, msg, capsys):
    assert main(["--springs", "0", "--spring", arg]) == 2
    err = capsys.readouterr().err
    assert msg in err and err.count("\n") == 1


def test_refine_bar_only_keeps_steps_that_lower_the_shift():
    from pendcon_course.oscillatory.criteria import pendulum_pole_shift
    from pendcon_course.oscillatory.designs import BAR_WEIGHTS, hinf_bar
    from pendcon_course.robust.weights import HinfWeights
    seed4 = BAR_WEIGHTS.with_(k1=927.1, w_N2=100.0, w_Z1=0.3, k2=2273.0, w_N=2.522, W_d=23.66)  # stage 2's
    r = refine_bar(start=seed4, seed=11, steps=4)
    start = pendulum_pole_shift(hinf_bar(seed4).K)
    assert r["shift"] <= start
    again = pendulum_pole_shift(hinf_bar(HinfWeights(**r["weights"])).K)
    assert again == pytest.approx(r["shift"], rel=1e-9)
    assert r["holds"] is False and r["steps"] == 4 and start > 1.0


def test_refine_bar_with_a_friction_bound_rejects_weak_controllers():
    """--max-friction: a step whose controller lets the pendulum fall from the 0.02 rad kick (nan) or
    leaves a larger limit cycle is not kept, whatever its shift."""
    from pendcon_course.oscillatory.criteria import friction_amplitude
    from pendcon_course.oscillatory.designs import BAR_WEIGHTS, hinf_bar
    from pendcon_course.robust.weights import HinfWeights
    r = refine_bar(seed=11, steps=3, max_friction=1e-6)       # no controller has so small a cycle
    assert HinfWeights(**r["weights"]) == BAR_WEIGHTS
    assert friction_amplitude(hinf_bar(BAR_WEIGHTS).K) > 1e-6


def test_refine_notch_keeps_d_N_small_and_the_notch_near_the_spring():
    r = refine_notch(seed=13, steps=3, max_friction=None)
    ws = np.sqrt(parameters.COURSE.c / parameters.COURSE.m0)
    assert r["notch"]["d_N"] <= 0.5 and 0.95 * ws * 0.999 <= r["notch"]["w_s"] <= 1.05 * ws * 1.001
    assert set(r) == {"weights", "notch", "shift", "steps", "holds", "facts"}
