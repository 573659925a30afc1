"""Balanced truncation factorised once: agrees with control.balred, keeps the unstable part."""
import control as ct
import numpy as np
import pytest

from pendcon_course.robust.reduce import BalancedTruncation

W = np.logspace(-2, 3, 60)


def _resp(G):
    return ct.frequency_response(G, W).complex


def test_stable_system_matches_python_control():
    rng = np.random.default_rng(7)
    Q, _ = np.linalg.qr(rng.normal(size=(9, 9)))
    A = Q @ np.diag(-np.logspace(-1, 2, 9)) @ Q.T          # well-separated stable poles
    G = ct.ss(A, rng.normal(size=(9, 2)), rng.normal(size=(1, 9)), rng.normal(size=(1, 2)))
    bt = BalancedTruncation(G)
    np.testing.assert_allclose(bt.hsv[:5], ct.hsvd(G)[:5], rtol=1e-8)
    for r in (2, 5, 9):
        np.testing.assert_allclose(_resp(bt(r)), _resp(ct.balred(G, r)), atol=1e-8)


def test_unstable_part_kept_and_error_bounded_by_hankel_tail():
    rng = np.random.default_rng(1)
    A = np.diag([-1.0, -2.0, -3.0, 1.5, -50.0, 0.4])
    K = ct.ss(A, rng.normal(size=(6, 2)), rng.normal(size=(1, 6)), np.zeros((1, 2)))
    bt = BalancedTruncation(K)
    assert bt.n_unstable == 2
    for r in (2, 3, 4):
        Kr = bt(r)
        assert np.sum(Kr.poles().real > 0) == 2
        err = np.max(np.abs(_resp(Kr) - _resp(K)))
        assert err <= 2 * np.sum(bt.hsv[r - 2:]) * (1 + 1e-9)      # the balanced-truncation bound
    with pytest.raises(ValueError, match="order must be between 2"):
        bt(1)
