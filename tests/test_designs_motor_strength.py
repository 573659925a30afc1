"""Fig. 3.2's "LQ falls, H2 survives" on the course motor and the strong-motor variant, and why only the
course motor keeps Fig. 3.1.

Independent checks: torque-equivalent designs must give identical closed-loop poles (the scaling
argument r ~ k^2, checked by eigenvalues, not assumed); the outcomes are nonlinear runs, checked also on
the reference rig's logs (its own deviations and encoder noise) and without the 1 rad abort (a fall
that is real, not an artefact of the threshold).
"""
import numpy as np
import pytest

from pendcon_course.designs import motor_strength as ms
from pendcon_course.designs.experiments import BOUNDARY
from pendcon_course.designs.figures import load_recording
from pendcon_course.evaluation import closed_loop_poles, disturbance_response, evaluation_plants
from pendcon_course.parameters import NOMINAL, STRONG_MOTOR
from pendcon_course.simulate import simulate


@pytest.fixture(scope="module")
def runs():
    return {m: ms.motor_runs(p) for m, p in ms.MOTORS.items()}


def test_variant_differs_from_nominal_in_the_motor_only():
    a, b = NOMINAL.as_dict(), STRONG_MOTOR.as_dict()
    assert {k for k in a if a[k] != b[k]} == {"c_a"}
    assert STRONG_MOTOR.k * NOMINAL.d_step > STRONG_MOTOR.a1 > NOMINAL.k * NOMINAL.d_step


@pytest.mark.parametrize("name", ["pole_placement", "lq", "h2"])
def test_torque_equivalent_designs_have_identical_linear_loops(name):
    nominal, strong = ms.motor_designs(NOMINAL)[name], ms.motor_designs(STRONG_MOTOR)[name]
    for plant in ("nominal", "extended"):
        p1 = np.sort_complex(closed_loop_poles(nominal.K, evaluation_plants(params=NOMINAL)[plant]))
        p2 = np.sort_complex(closed_loop_poles(strong.K, evaluation_plants(params=STRONG_MOTOR)[plant]))
        np.testing.assert_allclose(p2, p1, rtol=1e-6, atol=1e-6)
    # the gains in V/rad scale with 1/k
    assert np.asarray(strong.K.D) == pytest.approx(np.asarray(nominal.K.D) * NOMINAL.k / STRONG_MOTOR.k,
                                                   rel=1e-6, abs=1e-9)


def test_course_motor_pole_placement_and_lq_fall_h2_survives(runs):
    r = runs["course"]
    assert r["pole_placement"]["summary"]["survives"] is False
    assert r["lq"]["stable_extended"] and r["lq"]["summary"]["survives"] is False
    assert r["lq"]["summary"]["peak_u"] > NOMINAL.u_max          # the differentiators' overshoot hits the limit
    assert r["h2"]["summary"]["survives"] and r["h2"]["summary"]["settling_time"] is not None


def test_course_motor_lq_with_gentle_differentiators_survives():
    """The same LQ gain with the former gamma = 0.1 stays inside the limit and survives 6 V on the course
    motor: what makes the course's LQ fall is its gamma = 0.3 (docs/designs.md)."""
    from pendcon_course.designs.experiments import run_summary
    from pendcon_course.designs.lq import lq
    res = disturbance_response(lq(gamma=0.1).K, evaluation_plants()["extended"], d=NOMINAL.d_step)
    s = run_summary(res)
    assert s["survives"] and s["peak_u"] < NOMINAL.u_max


def test_strong_motor_lq_stabilizes_but_falls_under_6V_and_h2_rejects_it_slowly(runs):
    r = runs["strong"]
    assert all(r[n]["stable_extended"] for n in r)                   # LQ stabilizes (linear, IdHFDyn)
    assert r["pole_placement"]["summary"]["survives"] is False
    assert r["lq"]["summary"]["survives"] is False                     # the paper's sentence
    assert r["h2"]["summary"]["survives"]
    h2 = ms.motor_runs(STRONG_MOTOR, t_final=20.0)["h2"]["summary"]     # it is not back within 10 s
    assert h2["survives"] and h2["settling_time"] is not None
    assert h2["settling_time"] > runs["course"]["h2"]["summary"]["settling_time"]   # "rather long time"


def test_strong_motor_lq_keeps_the_pendulum_up_without_disturbance():
    from pendcon_course.designs.experiments import tilted_run
    lq = ms.motor_designs(STRONG_MOTOR)["lq"]
    res = tilted_run(lq.K, evaluation_plants(params=STRONG_MOTOR)["extended"], t_final=5.0)
    # up, though not back at 0.01 rad: its slowest pole (r = 0.04 on this motor) and the D1 Coulomb
    # friction leave it about 0.1 rad off after 5 s
    assert not res.aborted and np.max(np.abs(res.phi - np.pi)) < 0.2


def test_strong_motor_lq_fall_is_real_not_the_abort_threshold():
    lq = ms.motor_designs(STRONG_MOTOR)["lq"]
    res = simulate(evaluation_plants(params=STRONG_MOTOR)["extended"], controller=lq.K, t_final=3.0,
                   disturbance=6.0, equilibrium="up-up")
    assert np.max(np.abs(res.phi - np.pi)) > np.pi                      # it goes over, no return


@pytest.mark.parametrize("r", [1e-2, 1e-1])
@pytest.mark.parametrize("q_e", [0.2, 1.0])
def test_strong_motor_outcome_holds_for_other_large_r(r, q_e):
    runs = ms.motor_runs(STRONG_MOTOR, r=r, q_e=q_e, t_final=6.0)
    assert runs["lq"]["stable_extended"] and runs["lq"]["summary"]["survives"] is False
    assert runs["h2"]["summary"]["survives"]


def test_fig_3_1_exists_on_the_course_motor_and_not_on_the_strong_one():
    course = ms.fig_3_1_scan(NOMINAL, lambdas=(0.6, 0.7, 0.8), gammas=(0.05,))
    assert ms.fig_3_1_possible(course)
    assert any(r["lambda"] == BOUNDARY["lam"] and r["survives"] for r in course)
    strong = ms.fig_3_1_scan(STRONG_MOTOR)
    assert len(strong) >= 20                                            # many unstable settings tried
    assert not ms.fig_3_1_possible(strong)
    # the few that stay up (2 of 28 on 2026-12-16) hardly touch the limit: no Fig. 3.1 oscillation
    assert all(r["share_at_limit"] < 0.02 for r in strong if r["fell_at"] is None)


def test_reference_rig_logs_show_the_same_outcome():
    lq, h2 = load_recording("strong_motor_lq"), load_recording("strong_motor_h2")
    assert "STRONG-MOTOR VARIANT" in lq.meta["description"]
    assert "fell_at" in lq.meta and "fell_at" not in h2.meta
    sim = disturbance_response(ms.motor_designs(STRONG_MOTOR)["lq"].K,
                               evaluation_plants(params=STRONG_MOTOR)["extended"], t_final=8.0)
    assert float(lq.meta["fell_at"]) == pytest.approx(sim.t[-1], abs=0.1)


def test_simulation_agrees_with_the_strong_motor_h2_log():
    rec = load_recording("strong_motor_h2")
    sim = disturbance_response(ms.motor_designs(STRONG_MOTOR)["h2"].K,
                               evaluation_plants(params=STRONG_MOTOR)["extended"], t_final=rec.t[-1] + 1e-3)
    n = min(len(rec), sim.t.size)
    assert np.sqrt(np.mean((rec.phi[:n] - sim.phi[:n]) ** 2)) < 0.03     # rig deviations + encoder noise
    assert np.max(np.abs(rec.phi - np.pi)) == pytest.approx(np.max(np.abs(sim.phi - np.pi)), rel=0.1)


def test_how_fig_3_1_is_lost_on_the_strong_motor():
    """The observation docs/designs.md reports: the boundary setting (lambda = 0.8, gamma = 0.05) from a
    0.01 rad tilt: within 0.25 s the course motor keeps it near 0.06 rad, the strong one lets it tilt
    past 0.3 rad and it falls."""
    from pendcon_course.designs.experiments import tilted_run
    from pendcon_course.designs.pole_placement import pole_placement
    tilt = {}
    for name, p in ms.MOTORS.items():
        res = tilted_run(pole_placement(**BOUNDARY, params=p).K, evaluation_plants(params=p)["extended"],
                         t_final=3.0, sample_time=5e-5)
        early = res.t <= 0.25
        tilt[name] = (float(np.max(np.abs(res.phi[early] - np.pi))), res.aborted)
    assert tilt["course"][0] < 0.1 and not tilt["course"][1]
    assert tilt["strong"][0] > 0.3 and tilt["strong"][1]
