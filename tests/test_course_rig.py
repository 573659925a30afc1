"""The course's rig is the rig the Sect. III search found (``python -m pendcon_course.facts.search_sect3
--seed 1 --bundled former_course``, draw 3 around the former course rig): the draw reproduced from the
seed, the motor's strength against gravity by hand, every Sect. III claim through the search's own
checker with the course's settings (the search and ``facts`` cannot disagree), and the mechanism of
III.5 on this weak motor: the LQ's differentiators, not its gain, drive the input into the 10 V limit.

The facts table of the course's rig is pinned in ``tests/test_facts.py``."""
import numpy as np
import pytest

from pendcon_course import rigs
from pendcon_course.designs.lq import LQ_DEFAULTS, lq
from pendcon_course.evaluation import disturbance_response, evaluation_plants
from pendcon_course.facts import CLAIMS, check
from pendcon_course.facts.search_sect3 import COURSE_SETTINGS, DRAWN, SECT3, Sect3Context, draw_rig
from pendcon_course.parameters import COURSE, FORMER_COURSE, G


def test_the_seed_reproduces_the_course_rig():
    """Draw 3 of ``search_sect3 --seed 1`` around the former course rig is the course's rig, exactly."""
    rng = np.random.default_rng(1)
    drawn = [draw_rig(rng, FORMER_COURSE) for _ in range(4)][3]
    assert all(getattr(drawn, n) == getattr(COURSE, n) for n in DRAWN)
    assert set(DRAWN) == {"m1", "l1", "J1S", "L", "m2", "l2", "J2S", "r_phi_c", "c_a"}
    assert rigs.course().given == ()                       # the course's profile changes nothing


def test_the_motor_is_weak_against_gravity():
    # the 6 V torque against link 1's gravity amplitude, by hand: 0.12448 * 0.5 * 6 / ((0.53371 * 0.083689
    # + 0.12262 * 0.25212) * 9.81) = 0.37344 / 0.74145 = 0.5037 (the former course rig: 0.31)
    assert COURSE.k * COURSE.d_step / COURSE.a1 == pytest.approx(
        0.12448 * 0.5 * 6 / ((0.53371 * 0.083689 + 0.12262 * 0.25212) * G), rel=1e-12)
    assert COURSE.k * COURSE.d_step / COURSE.a1 == pytest.approx(0.5037, abs=1e-4)
    assert FORMER_COURSE.k * FORMER_COURSE.d_step / FORMER_COURSE.a1 == pytest.approx(0.3137, abs=1e-4)


def test_every_sect3_claim_holds_with_the_course_settings():
    assert (COURSE_SETTINGS.r_base, COURSE_SETTINGS.lq_gamma) == (LQ_DEFAULTS["r"], LQ_DEFAULTS["gamma"])
    ctx = Sect3Context(COURSE).use(COURSE_SETTINGS)
    facts = {c.id: check(c, ctx) for c in CLAIMS if c.id in SECT3}
    assert all(f.holds for f in facts.values()), {k: f.numbers for k, f in facts.items() if not f.holds}
    assert facts["III.6"].numbers["settling_time"] == pytest.approx(7.4, abs=0.3)


def test_the_lq_falls_only_with_the_slower_differentiators():
    """Direct runs (the design functions and the nonlinear 6 V run, not the claims): with gamma = 0.1 and
    0.2 the LQ's input (6 V disturbance included) stays below the 10 V limit and it survives; with 0.3 its
    larger overshoot drives the input into the limit, and then it falls (the mechanism of III.5 on a
    weak motor, docs/designs.md)."""
    ext = evaluation_plants(params=COURSE)["extended"]
    runs = {g: disturbance_response(lq(r=LQ_DEFAULTS["r"], q_e=0.5, params=COURSE, gamma=g).K, ext,
                                    d=COURSE.d_step)
            for g in (0.1, 0.2, 0.3)}
    for g in (0.1, 0.2):
        assert not runs[g].aborted and np.max(np.abs(runs[g].u)) < COURSE.u_max
    fall = runs[0.3]
    at_limit = np.abs(fall.u_sat) >= 0.999 * COURSE.u_max
    assert fall.aborted and at_limit.any() and fall.t[np.argmax(at_limit)] < fall.t[-1] - 0.5
