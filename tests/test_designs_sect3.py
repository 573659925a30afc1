"""The paper's Sect. III facts on the calibrated plant (with the IdHFDyn identified from data/)."""
import numpy as np
import pytest

from pendcon_course.designs.experiments import (aggressive_vs_acceptable, disturbance_runs,
                                                stability_boundary)


@pytest.fixture(scope="module")
def agg():
    return aggressive_vs_acceptable()


def test_lambda_one_is_stable_in_the_nominal_simulation(agg):
    a = agg["aggressive"]["nominal"]
    assert a["stable"] and a["survives"]


def test_lambda_one_is_unstable_with_the_idhfdyn(agg):
    a = agg["aggressive"]["extended"]
    assert not a["stable"] and a["max_real_pole"] > 10
    assert a["at_omega"] == pytest.approx(2600, rel=0.2)      # the mode of the resonance
    assert not a["survives"]                                    # the nonlinear run falls too


def test_lambda_half_is_acceptable(agg):
    for plant in ("nominal", "extended"):
        a = agg["acceptable"][plant]
        assert a["stable"] and a["survives"] and a["peak_phi"] < 0.2


def test_fig_3_1_linear_unstable_but_nonlinear_stays_up():
    b = stability_boundary()
    assert b["pole"].real > 0                                   # linearised loop unstable
    t, phi, _ = b["linear"]
    assert np.max(np.abs(phi[t > 0.4])) > 100 * 0.01            # it diverges from the 0.01 rad tilt
    s = b["summary"]
    assert s["survives"] and s["peak_phi"] < 0.5                # the nonlinear loop stays up
    assert s["fraction_at_limit"] > 0.1                         # u oscillates between its limits


@pytest.fixture(scope="module")
def runs():
    return disturbance_runs()


def test_fig_3_2_pole_placement_falls_h2_rejects_slowly(runs):
    assert runs["pole_placement"]["summary"]["survives"] is False
    h = runs["h2"]["summary"]
    assert h["survives"] and h["settling_time"] is not None and h["settling_time"] > 1.0


def test_h2_is_the_best_of_the_three(runs):
    h, q = runs["h2"]["summary"], runs["lq"]["summary"]
    assert h["peak_phi"] < q["peak_phi"]
    assert h["settling_time"] < q["settling_time"]


@pytest.mark.xfail(strict=True, reason="not on the course motor (6 V = 0.30 N m against gravity "
                   "0.96 N m): the stable LQ survives; it falls on the strong-motor variant, where Fig. 3.1 "
                   "is lost (tests/test_designs_motor_strength.py, docs/designs.md)")
def test_paper_lq_falls_under_the_6V_disturbance(runs):
    assert runs["lq"]["summary"]["survives"] is False
