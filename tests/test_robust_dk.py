"""D-K iteration: the distillation column of Skogestad and Postlethwaite, stability, errors."""
import importlib.util
import os

import numpy as np
import pytest

from pendcon_course.robust import HinfError, musyn
from pendcon_course.robust.lft import closed_loop_matrices
from pendcon_course.robust.mu import mu_sweep

HERE = os.path.dirname(__file__)


def _bench():
    spec = importlib.util.spec_from_file_location(
        "bench_musyn", os.path.join(HERE, "..", "benchmarks", "bench_musyn.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def distillation():
    b = _bench()
    P = b.distillation_plant()
    seen = []
    K, info = musyn(P, 2, 2, b.BLOCKS, b.OMEGA, callback=seen.append)
    return b, P, K, info, seen


def test_distillation_mu_and_stability(distillation):
    b, P, K, info, seen = distillation
    A, B, C, D = closed_loop_matrices(P, K, 2, 2)
    assert np.all(np.linalg.eigvals(A).real < 0)
    assert info["stable"] and all(h["stable"] for h in info["history"])
    # first iteration: the H-infinity design with D = I; S&P Table 8.1 list gamma about 1.18-1.19
    assert 1.15 < info["history"][0]["gamma"] < 1.22
    # D-K brings the RP peak close to 1 (S&P: about 1.02 after their iterations; dkpy reports 1.036
    # for a loop that is unstable)
    assert info["mu_peak"] < 1.037
    # info["mu_peak"] is the mu bound of the returned closed loop on omega, re-evaluated here
    again = mu_sweep((A, B, C, D), b.BLOCKS, b.OMEGA).peak
    assert info["mu_peak"] == pytest.approx(again, rel=1e-6)
    assert seen == info["history"]
    assert K.nstates == info["order"] <= info["order_full"]


def test_stop_rule_and_history(distillation):
    _, _, _, info, _ = distillation
    peaks = [h["mu_peak"] for h in info["history"]]
    assert len(peaks) == info["iterations"] <= 10
    assert min(peaks) <= peaks[0]
    assert info["stop"]


def test_single_block_is_one_hinf_step():
    import control as ct
    P = ct.ss([[1.0]], [[0.0, 1.0]], [[0.0], [1.0]], [[0.0, 1.0], [1.0, 0.0]])
    K, info = musyn(P, 1, 1, [(1, 1)], np.logspace(-2, 2, 41))
    assert info["iterations"] == 1
    assert info["mu_peak"] == pytest.approx(2.0, rel=2e-2)      # min ||K S|| = 2 p / b


def test_bad_structure_and_grid_are_clear_errors():
    b = _bench()
    P = b.distillation_plant()
    with pytest.raises(ValueError, match="n_inputs sum to 3"):
        musyn(P, 2, 2, [(1, 1), (2, 2)], b.OMEGA)
    with pytest.raises(ValueError, match="omega must be an increasing"):
        musyn(P, 2, 2, b.BLOCKS, [1.0, 0.5, 2.0, 3.0])


def test_infeasible_problem_raises():
    import control as ct
    # z = u only, no measurement of the unstable mode: not detectable
    P = ct.ss([[1.0]], [[1.0, 1.0]], [[0.0], [0.0]], [[0.0, 1.0], [1.0, 0.0]])
    with pytest.raises(HinfError):
        musyn(P, 1, 1, [(1, 1)], np.logspace(-2, 2, 41))


def test_full_block_and_nonsquare_structures():
    import control as ct
    b = _bench()
    P = b.distillation_plant()
    # a full 2x2 input uncertainty instead of two scalars: mu can only be larger (fewer D-scales)
    K, info = musyn(P, 2, 2, [(2, 2), (2, 2)], b.OMEGA, max_iter=4)
    A = closed_loop_matrices(P, K, 2, 2)[0]
    assert np.all(np.linalg.eigvals(A).real < 0) and info["stable"]
    assert 1.0 < info["mu_peak"] <= info["history"][0]["mu_peak"] * (1 + 1e-9)
    # a non-square block: both uncertainty outputs feed one perturbation input (Delta is 1 x 2)
    Pn = ct.ss(P.A, np.delete(P.B, 1, axis=1), P.C, np.delete(P.D, 1, axis=1))
    K2, info2 = musyn(Pn, 2, 2, [(2, 1), (2, 2)], b.OMEGA, max_iter=3)
    assert info2["stable"] and np.isfinite(info2["mu_peak"])


def test_dscale_fit_recovers_a_minimum_phase_magnitude():
    import control as ct
    from pendcon_course.robust.dfit import fit_dscale
    w = np.logspace(-2, 3, 80)
    true = ct.tf([2.0, 2.0 * 0.5], [1.0, 20.0]) * ct.tf([1.0, 3.0], [1.0, 0.1])
    d = np.abs(ct.frequency_response(true, w).complex.ravel())
    dh, n, err, thetas = fit_dscale(w, d, max_order=3)
    assert n == 2 and err < 1e-3
    assert np.all(ct.poles(dh).real < 0) and np.all(ct.zeros(dh).real < 0)
    np.testing.assert_allclose(np.abs(ct.frequency_response(dh, w).complex.ravel()), d, rtol=1e-2)
    # a warm start from the previous fit reproduces it
    dh2, n2, err2, _ = fit_dscale(w, d, max_order=3, warm=thetas)
    assert n2 == n and err2 <= err + 1e-9
    with pytest.raises(ValueError, match="positive finite"):
        fit_dscale(w, -d)
