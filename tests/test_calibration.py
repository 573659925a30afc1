"""The facts the parameter set was calibrated for (docs/calibration.md), checked on the linear loop
with an independent minimal pole-placement controller (tests/conftest.py)."""
import control as ct
import numpy as np
import pytest

from pendcon_course.parameters import NOMINAL, describe
from pendcon_course.plant import Plant
from tests.conftest import make_state_feedback_controller


def _max_real_pole(plant, K):
    G = plant.linear("up-up")
    cl = ct.feedback(ct.ss(G.A, G.B, G.C, G.D), K, sign=+1)
    return float(np.max(cl.poles().real))


@pytest.mark.parametrize("lam, nominal_stable, extended_stable", [(1.0, True, False),
                                                                  (0.5, True, True)])
def test_pole_placement_facts_of_sect_3(lam, nominal_stable, extended_stable):
    K = make_state_feedback_controller(lam, 0.05)
    assert (_max_real_pole(Plant.nominal(), K) < 0) == nominal_stable
    assert (_max_real_pole(Plant.extended(), K) < 0) == extended_stable


def test_the_6V_disturbance_is_strong():
    """6 V leaves 4 V of the 10 V limit; and 6 V of torque is a sizeable fraction of the gravity
    torque the lower link can hold (k u_max vs (m1 l1 + m2 L) g)."""
    assert NOMINAL.u_max - NOMINAL.d_step == pytest.approx(4.0)
    assert 0.2 < NOMINAL.k * NOMINAL.d_step / NOMINAL.a1 < 1.0


def test_every_parameter_has_unit_and_source():
    rows = describe().splitlines()
    assert len(rows) == len(NOMINAL.as_dict())
    for row in rows:
        assert len(row.split()) >= 4, row
