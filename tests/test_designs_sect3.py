"""The paper's Sect. III facts on the calibrated plant (with the IdHFDyn identified from data/)."""
import numpy as np
import pytest

from pendcon_course.parameters import NOMINAL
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
    # the paper's "the real closed-loop system is unstable": the reference rig's log (its deviations and
    # encoder noise) falls. The noise-free tilted simulation may ride it out at the input limits (Fig. 3.1's
    # mechanism; on the course rig it does at lambda = 1), so it is not the check.
    from pendcon_course.designs.figures import load_recording
    assert "fell_at" in load_recording("pole_placement_aggressive").meta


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
    h = runs["h2"]["summary"]
    assert h["survives"]
    for other in ("pole_placement", "lq"):
        q = runs[other]["summary"]
        assert q["survives"] is False or h["peak_phi"] < q["peak_phi"]


def test_paper_lq_falls_under_the_6V_disturbance(runs):
    """The paper: "The LQ controller stabilizes the inverted pendulum but is not able to reject this large
    disturbance, the pendulum falls down." (On the former course rig it survived: docs/designs.md.)"""
    from pendcon_course.evaluation import evaluation_plants, is_stable
    lq = runs["lq"]
    assert is_stable(lq["design"].K, evaluation_plants()["extended"])
    assert lq["summary"]["survives"] is False
    assert np.max(np.abs(lq["result"].u_sat)) >= 0.999 * NOMINAL.u_max   # it fell with u at its limit
