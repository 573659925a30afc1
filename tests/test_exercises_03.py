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
    """lambda = 0.8, gamma = 0.1 (peak 0.26 rad, settled at 1.9 s) meets the loosest bounds' tightest
    corner: PEAK_RANGE[0] = 0.30 rad, SETTLE_RANGE[0] = 2.5 s."""
    K = pole_placement(0.8, 0.1).K
    assert check_design(K, "alice") and check_design(pole_placement(0.8, 0.1), "bob")


@pytest.mark.parametrize("setting,hint", [
    ((0.5, 0.05), "falls at t ="),                        # the paper's acceptable setting: falls here
    ((1.0, 0.05), "stable on the nominal model only"),    # the paper's first choice
    ((1.0, 0.1), "the stability boundary of Fig. 3.1"),   # linear unstable, the limit keeps it up
])
def test_design_checker_names_typical_mistakes(setting, hint):
    fb = check_design(pole_placement(*setting).K, "alice")
    assert not fb and hint in str(fb), fb


def test_design_checker_sign_slow_and_malformed():
    fb = check_design(-pole_placement(0.8, 0.1).K, "alice")
    assert not fb and "u = K y + d" in str(fb)
    fb = check_design(lq().K, "alice")                     # settles in about 4.6 s
    assert not fb and ("settles at" in str(fb) or "outside the 0.05 rad band" in str(fb))
    fb = check_design(np.ones((1, 3)), "alice")
    assert not fb and "K must be a control.StateSpace" in str(fb)

    def stub():
        raise NotImplementedError
    assert "NotImplementedError" in str(check_design(stub, "alice"))
