"""The rig the Sect. III search found (``pendcon_course/rigs/paper_sect3.toml``): its facts table as
``facts --rig`` prints it (the course's settings), and every Sect. III claim holding with the settings
the search found for it (r = 1e-2 in course-motor terms, LQ gamma = 0.3, sigma_w = 3e-8).

Sect. IV and V are not tuned on this rig: their rows are those of the course's Sect. IV-V defaults and
move when those defaults move (re-pin them then; the Sect. II-III rows must not move)."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from pendcon_course import rigs
from pendcon_course.designs.lq import lq
from pendcon_course.designs.motor_strength import torque_equivalent_r
from pendcon_course.evaluation import disturbance_response, evaluation_plants
from pendcon_course.facts import CLAIMS, COURSE_TUNING, check, check_all
from pendcon_course.facts.search_sect3 import DRAWN, SECT3, Sect3Context, Sect3Settings, draw_rig
from pendcon_course.parameters import COURSE, G

PATH = os.path.join(os.path.dirname(rigs.__file__), "paper_sect3.toml")
FOUND = Sect3Settings(r_base=1e-2, lq_gamma=0.3, sigma_w=3e-8)
"""The Sect. III settings the search found for the rig (seed 1, draw 3)."""

SECT2_3 = {"II.1": True, "II.2": False, "II.3": True, "III.1": True, "III.2": True, "III.3": True,
           "III.4": True, "III.5": False, "III.6": True, "III.7": True, "III.8": True}
"""``facts --rig paper_sect3.toml``, Sect. II-III: with the course's settings (LQ gamma 0.1, 0.15) the
LQ survives 6 V (III.5); II.2 fails on every rig (the IdHFDyn's H(s))."""
SECT4_5 = {"IV.1": True, "IV.2": True, "IV.3": True, "IV.4": True, "IV.5": True, "IV.6": True,
           "IV.7": True, "V.1": True, "V.2": True, "V.3": True, "V.4": False, "V.5": True}
"""Sect. IV-V with the course's defaults, which were retuned on the course's rig, not on this one:
they carry over (all of IV, and V as on the course's rig: V.4 fails on criterion 1)."""


@pytest.fixture(scope="module")
def params():
    return rigs.load(PATH).parameters


@pytest.fixture(scope="module")
def table():
    """``python -m pendcon_course facts --rig paper_sect3.toml --json`` (its own process: the package's
    active rig is chosen at import)."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(rigs.__file__)))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, (root, os.environ.get("PYTHONPATH"))))}
    env.pop("PENDCON_RIG", None)
    out = subprocess.run([sys.executable, "-m", "pendcon_course", "facts", "--rig", PATH, "--json"],
                         capture_output=True, text=True, env=env, timeout=600)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_profile_is_the_drawn_rig(params):
    prof = rigs.load(PATH)
    assert set(prof.given) == {"m1", "l1", "J1S", "L", "m2", "l2", "J2S", "r_phi_c", "c_a"}
    assert (params.m1, params.L, params.c_a) == (0.53371, 0.25212, 0.12448)
    # the 6 V torque against link 1's gravity amplitude, by hand: 0.12448 * 0.5 * 6 / ((0.53371 * 0.083689
    # + 0.12262 * 0.25212) * 9.81) = 0.37344 / 0.74145 = 0.5037: a weak motor (the course: 0.31)
    assert params.k * params.d_step / params.a1 == pytest.approx(
        0.12448 * 0.5 * 6 / ((0.53371 * 0.083689 + 0.12262 * 0.25212) * G), rel=1e-12)
    assert params.k * params.d_step / params.a1 == pytest.approx(0.5037, abs=1e-4)


def test_the_seed_reproduces_the_rig(params):
    """The profile is draw 3 of ``search_sect3 --seed 1 --bundled course``: the same four draws again."""
    rng = np.random.default_rng(1)
    drawn = [draw_rig(rng, COURSE) for _ in range(4)][3]
    assert all(getattr(drawn, n) == getattr(params, n) for n in DRAWN)


@pytest.mark.slow
def test_facts_table_through_the_command_line(table):
    got = {f["id"]: f["holds"] for f in table["facts"]}
    assert {k: got[k] for k in SECT2_3} == SECT2_3
    assert {k: got[k] for k in SECT4_5} == SECT4_5
    assert set(got) == set(SECT2_3) | set(SECT4_5) == {c.id for c in CLAIMS}


def test_every_sect3_claim_holds_with_the_found_settings(params):
    ctx = Sect3Context(params).use(FOUND)
    facts = {c.id: check(c, ctx) for c in CLAIMS if c.id in SECT3}
    assert all(f.holds for f in facts.values()), {k: f.numbers for k, f in facts.items() if not f.holds}
    # the same through facts' own check_all, with gamma 0.3 added to the course's list (what `facts --rig`
    # would print if its Tuning tried it)
    ext = check_all(params, COURSE_TUNING.with_(lq_gammas=COURSE_TUNING.lq_gammas + (FOUND.lq_gamma,)), ids=SECT3)
    assert all(f.holds for f in ext)
    assert facts["III.6"].numbers["settling_time"] == pytest.approx(7.7, abs=0.3)


def test_the_lq_falls_only_with_the_slower_differentiators(params):
    """Direct runs (the design functions and the nonlinear 6 V run, not the claims): with gamma = 0.1 and
    0.2 the LQ's input (6 V disturbance included) stays below the 10 V limit and it survives; with 0.3 its
    larger overshoot drives the input into the limit, and then it falls (the mechanism of III.5 on a
    weak motor, docs/designs.md)."""
    ext = evaluation_plants(params=params)["extended"]
    r = torque_equivalent_r(FOUND.r_base, params, reference=COURSE)
    runs = {g: disturbance_response(lq(r=r, q_e=0.5, params=params, gamma=g).K, ext, d=params.d_step)
            for g in (0.1, 0.2, 0.3)}
    for g in (0.1, 0.2):
        assert not runs[g].aborted and np.max(np.abs(runs[g].u)) < params.u_max
    fall = runs[0.3]
    at_limit = np.abs(fall.u_sat) >= 0.999 * params.u_max
    assert fall.aborted and at_limit.any() and fall.t[np.argmax(at_limit)] < fall.t[-1] - 0.5


@pytest.mark.slow
def test_with_the_slower_lq_differentiators_all_but_two_hold(params):
    """facts with gamma 0.3 added to the LQ's list (the found setting) on this rig: 21 of 23, only II.2
    (the IdHFDyn's H(s), any rig) and V.4 (the notch design's pole shift, as on the course's rig) fail,
    with the Sect. IV-V defaults tuned on the course's rig."""
    from pendcon_course.facts import check_all
    from pendcon_course.facts.context import COURSE_TUNING
    got = check_all(params, COURSE_TUNING.with_(lq_gammas=COURSE_TUNING.lq_gammas + (FOUND.lq_gamma,)))
    assert sorted(f.id for f in got if not f.holds) == ["II.2", "V.4"]
