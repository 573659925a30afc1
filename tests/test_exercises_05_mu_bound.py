"""Exercise 05b (mu upper bound by D-scaling): solution, student version, typical wrong bounds."""
import numpy as np
import pytest
from scipy.optimize import minimize

from tests.exercise_helpers import assert_solution_passes, assert_student_version_not_yet
from pendcon_course.exercises.ex05_mu_bound import check_mu_upper_bound, fresh_cases, problem
from pendcon_course.robust.mu import mu_lower, mu_upper

NB = "ex05_mu_bound.ipynb"


@pytest.mark.parametrize("sid", ["alice", "bob", ""])
def test_solution_passes(sid):
    assert_solution_passes(NB, sid)


def test_student_version_says_not_yet():
    assert_student_version_not_yet(NB)


def test_problem_is_the_course_closed_loop_at_a_personal_frequency():
    M, blocks, w = problem("alice")
    assert M.shape == (4, 4) and blocks == [(1, 1), (3, 3)] and 0.5 <= w <= 50
    assert problem("bob")[2] != w


def test_fresh_cases_include_badly_scaled_matrices():
    gaps = [np.linalg.svd(M, compute_uv=False)[0] / mu_upper(M, b)[0] for M, b in fresh_cases()]
    assert max(gaps) > 10          # sigma_max far above mu: an unscaled answer cannot pass
    for M, b in fresh_cases():
        assert mu_lower(M, b) <= mu_upper(M, b)[0] * (1 + 1e-6)


def _scaled_norm(M, blocks, logd, inverse=True):
    d = np.exp(np.append(logd, 0.0))
    dz = np.concatenate([np.full(a, di) for (a, _), di in zip(blocks, d)])
    dw = np.concatenate([np.full(b, di) for (_, b), di in zip(blocks, d)])
    right = 1 / dw if inverse else dw
    return np.linalg.svd(dz[:, None] * np.asarray(M) * right[None, :], compute_uv=False)[0]


def _opt(M, blocks, inverse=True):
    return minimize(lambda x: _scaled_norm(M, blocks, x, inverse), np.zeros(len(blocks) - 1),
                    method="Nelder-Mead").fun


def test_unscaled_norm_is_named():
    fb = check_mu_upper_bound(lambda M, b: np.linalg.svd(M, compute_uv=False)[0], "alice")
    assert not fb and "unstructured bound" in str(fb)


def test_spectral_radius_is_named_a_lower_bound():
    fb = check_mu_upper_bound(lambda M, b: np.max(np.abs(np.linalg.eigvals(M))), "alice")
    assert not fb and "lower* bound" in str(fb)


def test_scaling_without_the_inverse_is_below_the_lower_bound():
    fb = check_mu_upper_bound(lambda M, b: _opt(M, b, inverse=False), "alice")
    assert not fb and "similarity" in str(fb)


def test_a_loose_optimisation_is_named():
    fb = check_mu_upper_bound(lambda M, b: 1.2 * mu_upper(M, b)[0], "alice")
    assert not fb and "stops early" in str(fb)
