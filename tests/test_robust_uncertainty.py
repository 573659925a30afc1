"""The all-pass G_el and its cover W_Delta (Sect. IV)."""
import control as ct
import numpy as np
import pytest

from pendcon_course.robust.uncertainty import allpass, cover_margin, w_delta


@pytest.mark.parametrize("T_A", [0.001, 0.004, 0.02])
def test_w_delta_covers_the_allpass_with_margin(T_A):
    assert cover_margin(T_A) >= 1.05 - 1e-9
    W = w_delta(T_A)
    assert np.all(ct.poles(W).real < 0) and np.all(ct.zeros(W).real < 0)   # stable, minimum phase


def test_allpass_is_allpass_and_g_el_minus_one_tends_to_two():
    w = np.logspace(-2, 6, 200)
    g = ct.frequency_response(allpass(0.004), w).complex.ravel()
    np.testing.assert_allclose(np.abs(g), 1.0, rtol=1e-12)
    assert abs(g[-1] - 1) == pytest.approx(2.0, rel=1e-3)


def test_the_papers_printed_constants_do_not_cover():
    # W_inf = 1, w* = 300, k = 0.001 as printed: |W| -> 1 while |G_el - 1| -> 2
    paper = ct.tf([1.0, 0.3], [1.0, 300.0])
    assert cover_margin(0.004, paper) < 0.6


def test_bad_time_constant_is_a_clear_error():
    with pytest.raises(ValueError, match="T_A must be a positive"):
        w_delta(-1.0)
