"""mu bounds: exact cases, upper = lower for <= 3 full blocks, worst perturbations destabilise."""
import numpy as np
import pytest

from pendcon_course.robust import mu_lower, mu_upper, worst_perturbation
from pendcon_course.robust.mu import check_blocks, mu_sweep


def _rand(rng, m, n):
    return rng.normal(size=(m, n)) + 1j * rng.normal(size=(m, n))


def _blockdiag_scale(d, blocks, side):
    return np.concatenate([np.full(b[side], di) for di, b in zip(d, blocks)])


@pytest.mark.parametrize("blocks", [[(1, 1), (1, 1), (1, 1)], [(1, 1), (2, 2), (1, 3)],
                                    [(2, 1), (1, 2)]])
def test_rank_one_matrix_has_closed_form_mu(blocks):
    # M = a b^H: mu = sum_i |a_i| |b_i| (Packard and Doyle 1993, rank-one case)
    rng = np.random.default_rng(4)
    nz, nw = sum(b[0] for b in blocks), sum(b[1] for b in blocks)
    a, b = _rand(rng, nz, 1)[:, 0], _rand(rng, nw, 1)[:, 0]
    M = np.outer(a, b.conj())
    exact, r, c = 0.0, 0, 0
    for ni, no in blocks:
        exact += np.linalg.norm(a[r:r + ni]) * np.linalg.norm(b[c:c + no])
        r, c = r + ni, c + no
    assert mu_lower(M, blocks) == pytest.approx(exact, rel=1e-6)
    assert mu_upper(M, blocks)[0] == pytest.approx(exact, rel=1e-3)


def test_one_scalar_and_one_full_block_bounds_agree():
    rng = np.random.default_rng(0)
    for k in range(60):
        n = int(rng.integers(1, 4))
        M = _rand(rng, 1 + n, 1 + n)
        up, _, _ = mu_upper(M, [(1, 1), (n, n)])
        lo = mu_lower(M, [(1, 1), (n, n)])
        assert lo <= up * (1 + 1e-6)
        assert lo == pytest.approx(up, rel=1e-4), k


def test_bounds_agree_on_the_pendulum_loop():
    from pendcon_course.robust.design import hinf_design
    from pendcon_course.robust.genplant import MU_BLOCKS, generalized_plant
    from pendcon_course.robust.lft import lower_lft
    from pendcon_course.robust.uncertainty import w_delta
    d = hinf_design()
    N = lower_lft(generalized_plant(w_delta=w_delta()), d.K, 2, 1)
    sw = mu_sweep(N, MU_BLOCKS, np.logspace(-1, 4, 26), lower=True, restarts=6)
    assert np.all(sw.lower <= sw.upper * (1 + 1e-6))
    np.testing.assert_allclose(sw.lower, sw.upper, rtol=1e-3)


def test_worst_perturbation_destabilises_at_size_one_over_mu():
    rng = np.random.default_rng(2)
    blocks = [(1, 1), (2, 2)]
    M = _rand(rng, 3, 3)
    lo, Delta = worst_perturbation(M, blocks)
    assert np.linalg.norm(Delta, 2) == pytest.approx(1 / lo, rel=1e-9)
    assert abs(np.linalg.det(np.eye(3) - M @ Delta)) < 1e-9
    assert Delta[0, 1:].any() == False and Delta[1:, 0].any() == False   # block diagonal


def test_dscales_certify_the_upper_bound():
    rng = np.random.default_rng(3)
    blocks = [(1, 1), (1, 2), (2, 2)]
    M = _rand(rng, 4, 5)
    up, d, _ = mu_upper(M, blocks)
    dz, dw = _blockdiag_scale(d, blocks, 0), _blockdiag_scale(d, blocks, 1)
    assert np.linalg.svd(dz[:, None] * M / dw[None, :], compute_uv=False)[0] == pytest.approx(up, rel=1e-3)
    assert d[-1] == 1.0
    # and no perturbation found is larger than the bound
    assert mu_lower(M, blocks, restarts=20) <= up * (1 + 1e-6)


def test_single_full_block_is_the_largest_singular_value():
    M = np.array([[1.0, 2.0], [0.0, 1.0]])
    assert mu_upper(M, [(2, 2)])[0] == pytest.approx(np.linalg.svd(M, compute_uv=False)[0])


def test_bad_structures_are_clear_errors():
    with pytest.raises(ValueError, match="sum to 3"):
        check_blocks([(1, 1), (2, 2)], 4, 3)
    with pytest.raises(ValueError, match=">= 1"):
        check_blocks([(0, 1)])
    with pytest.raises(ValueError, match="pairs"):
        check_blocks([1, 2])


def _allpass_interpolant(delta0, w0):
    """A stable real-rational delta(s), |delta(j w)| = |delta0| for all w, delta(j w0) = delta0."""
    import control as ct
    r, th = abs(delta0), np.angle(delta0)
    if abs(np.sin(th)) < 1e-12:
        return ct.ss([], [], [], [[r * np.sign(np.cos(th))]])
    if th < 0:                      # phase of (a - s)/(a + s) at j w0 is -2 atan(w0 / a)
        a, sgn = w0 / np.tan(-th / 2), 1.0
    else:
        a, sgn = w0 / np.tan((np.pi - th) / 2), -1.0
    return ct.ss(ct.tf([-sgn * r, sgn * r * a], [1.0, a]))


def test_rs_peak_is_where_a_real_perturbation_destabilises_the_pendulum():
    """mu of the W_Delta channel says the H-infinity loop loses stability for a perturbation of size
    1/mu_peak: build that perturbation as a stable transfer function, close it around the loop and
    find the closed-loop pole on the imaginary axis; a slightly smaller one leaves the loop stable."""
    import control as ct
    from scipy.optimize import minimize_scalar
    from pendcon_course.robust.design import hinf_design
    from pendcon_course.robust.genplant import generalized_plant
    from pendcon_course.robust.lft import FreqResp, lower_lft
    from pendcon_course.robust.uncertainty import w_delta
    K = hinf_design().K
    N = lower_lft(generalized_plant(w_delta=w_delta()), K, 2, 1)
    N11 = ct.ss(N.A, N.B[:, :1], N.C[:1], N.D[:1, :1])
    F = FreqResp(N11.A, N11.B, N11.C, N11.D)
    w = np.logspace(-1, 4, 2000)
    k = int(np.argmax(np.abs(F(w)[:, 0, 0])))
    r = minimize_scalar(lambda lw: -abs(F([np.exp(lw)])[0, 0, 0]),
                        bounds=(np.log(w[k - 1]), np.log(w[k + 1])), method="bounded",
                        options={"xatol": 1e-12})
    w0 = float(np.exp(r.x))
    n0 = F([w0])[0, 0, 0]
    mu_rs = mu_sweep(N11, [(1, 1)], [w0]).peak
    assert mu_rs == pytest.approx(abs(n0), rel=1e-9)
    delta = _allpass_interpolant(1.0 / n0, w0)           # det(1 - N11 delta) = 0 at j w0
    poles = ct.feedback(N11, delta, sign=+1).poles()
    assert np.min(np.abs(poles - 1j * w0)) < 1e-4 * w0
    assert np.all(ct.feedback(N11, 0.97 * delta, sign=+1).poles().real < 0)


@pytest.mark.parametrize("blocks", [[(1, 1), (3, 3)], [(2, 2), (2, 2)], [(1, 2), (2, 1)]])
def test_golden_section_bound_is_ab13mds_and_above_the_lower_bound(blocks):
    """Two blocks: the one-parameter D-scaling minimised by golden section (mu_two) gives the bound
    AB13MD gives, on random matrices with off-diagonal blocks scaled over eight decades; both lie above
    the power-iteration lower bound (a true lower bound), and the returned D certifies the value."""
    from pendcon_course.robust.mu_two import mu_upper_two_blocks
    rng = np.random.default_rng(4)
    nz, nw = sum(a for a, _ in blocks), sum(b for _, b in blocks)
    F = rng.normal(size=(40, nz, nw)) + 1j * rng.normal(size=(40, nz, nw))
    F[:, :blocks[0][0], blocks[0][1]:] *= 10.0 ** rng.uniform(-4, 4, size=(40, 1, 1))
    up, d = mu_upper_two_blocks(F, blocks)
    ref = np.array([mu_upper(M, blocks)[0] for M in F])
    np.testing.assert_allclose(up, ref, rtol=1e-6)
    n1i, n1o = blocks[0]
    for k in range(F.shape[0]):
        assert mu_lower(F[k], blocks) <= up[k] * (1 + 1e-6)
        dz = np.r_[np.full(n1i, d[k, 0]), np.ones(nz - n1i)]
        dw = np.r_[np.full(n1o, d[k, 0]), np.ones(nw - n1o)]
        assert np.linalg.svd(dz[:, None] * F[k] / dw[None, :], compute_uv=False)[0] == pytest.approx(up[k], rel=1e-9)


def test_golden_sweep_matches_ab13md_on_the_pendulum_loop():
    from pendcon_course.robust.design import mu_design, robustness
    om = np.logspace(-2, 5, 60)
    K = mu_design().K
    a, b = robustness(K, omega=om), robustness(K, omega=om, method="golden")
    for key in ("RS", "NP", "RP"):
        np.testing.assert_allclose(b[key]["mu"], a[key]["mu"], rtol=1e-5)
    with pytest.raises(ValueError, match="method"):
        robustness(K, omega=om, method="fast")
