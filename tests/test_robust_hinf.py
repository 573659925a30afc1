"""H-infinity synthesis: textbook optimum, independent norm checks, clear errors, the course design."""
import control as ct
import numpy as np
import pytest

from pendcon_course.robust import HinfError, hinf_synthesis, hinfsyn
from pendcon_course.robust.lft import closed_loop_matrices
from pendcon_course.robust.norms import hinf_norm_sweep


def ks_plant(p, b):
    """z = u, y = G u + w with G = b/(s - p): the closed loop w -> z is K S."""
    return ct.ss([[p]], [[0.0, b]], [[0.0], [1.0]], [[0.0, 1.0], [1.0, 0.0]],
                 inputs=["w", "u"], outputs=["z", "y"])


@pytest.mark.parametrize("p,b", [(1.0, 1.0), (3.0, 2.0), (0.5, 4.0)])
def test_min_ks_of_unstable_first_order_is_textbook_value(p, b):
    # Glover (1986), additive robust stabilisation: min ||K S||_inf = 1 / sigma_H(b/(s+p)) = 2 p / b
    r = hinf_synthesis(ks_plant(p, b), 1, 1, gtol=1e-4, suboptimal=0.01)
    assert r.gamma_opt == pytest.approx(2 * p / b, rel=2e-3)
    assert r.gamma == pytest.approx(1.01 * r.gamma_opt, rel=1e-9)
    assert r.norm <= r.gamma * (1 + 1e-9)


def test_returned_gamma_bounds_sweep_and_slicot_norm():
    from pendcon_course.robust.genplant import generalized_plant
    P = generalized_plant()
    K, gamma = hinfsyn(P, 2, 1)
    A, B, C, D = closed_loop_matrices(P, K, 2, 1)
    assert np.all(np.linalg.eigvals(A).real < 0)
    sweep, _ = hinf_norm_sweep(A, B, C, D)
    exact = ct.norm(ct.ss(A, B, C, D), "inf")          # SLICOT AB13DD, a different algorithm
    assert sweep <= gamma * (1 + 1e-6)
    assert sweep == pytest.approx(exact, rel=1e-3)
    assert K.input_labels == ["y_delta", "y_phi"] and K.output_labels == ["u"]


def test_sweep_finds_a_sharp_resonance():
    w0, z = 2600.0, 0.002
    G = ct.ss(ct.tf([w0 ** 2], [1, 2 * z * w0, w0 ** 2]))
    val, wpk = hinf_norm_sweep(G.A, G.B, G.C, G.D)
    assert val == pytest.approx(1 / (2 * z * np.sqrt(1 - z ** 2)), rel=1e-6)
    assert wpk == pytest.approx(w0 * np.sqrt(1 - 2 * z ** 2), rel=1e-4)


def test_agrees_with_python_control_on_a_small_problem():
    # python-control's hinfsyn (SB10AD bisecting down from 1e100) on a small, well-scaled problem
    P = ct.ss([[-1.0, 1.0], [0.0, 2.0]], [[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]],
              [[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]], [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    _, _, g_pc, _ = ct.hinfsyn(P, 1, 1)
    r = hinf_synthesis(P, 1, 1, gtol=1e-4)
    assert r.gamma_opt == pytest.approx(g_pc, rel=5e-3)


def test_rank_deficient_d12_is_a_clear_error():
    # z does not contain u (python-control 0.10.2 blames D21 here, which is fine)
    P = ct.ss([[1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [1.0, 0.0]])
    with pytest.raises(HinfError, match="D12 is rank deficient"):
        hinfsyn(P, 1, 1)


def test_unstabilizable_and_undetectable_are_clear_errors():
    P = ct.ss([[1.0, 0.0], [0.0, -1.0]], [[1.0, 0.0], [0.0, 1.0]], [[1.0, 1.0], [1.0, 1.0]],
              [[0.0, 1.0], [1.0, 0.0]])
    with pytest.raises(HinfError, match="not stabilizable"):
        hinfsyn(P, 1, 1)
    P = ct.ss([[1.0, 0.0], [0.0, -1.0]], [[1.0, 1.0], [1.0, 1.0]], [[1.0, 1.0], [0.0, 1.0]],
              [[0.0, 1.0], [1.0, 0.0]])
    with pytest.raises(HinfError, match="not detectable"):
        hinfsyn(P, 1, 1)


def test_infeasible_gamma_and_bad_partition_are_clear_errors():
    with pytest.raises(HinfError, match="no stabilizing controller achieves"):
        hinf_synthesis(ks_plant(1.0, 1.0), 1, 1, gamma_max=1.5)     # the optimum is 2
    with pytest.raises(ValueError, match="no performance channel"):
        hinfsyn(ks_plant(1.0, 1.0), 2, 1)
    with pytest.raises(ValueError, match="continuous-time"):
        hinfsyn(ct.ss(0.5, [[0.0, 1.0]], [[0.0], [1.0]], [[0.0, 1.0], [1.0, 0.0]], dt=0.1), 1, 1)


def test_imaginary_axis_zero_is_a_clear_error():
    # an integrator in the weight puts a pole on s = 0 that z sees but B1 does not excite
    P = ct.ss([[0.0]], [[0.0, 1.0]], [[1.0], [0.0]], [[0.0, 1.0], [1.0, 0.0]])
    with pytest.raises(HinfError, match="imaginary axis|detectable|stabilizable"):
        hinfsyn(P, 1, 1)


@pytest.mark.parametrize("k1", [4.0, 6.0, 8.0])
def test_performance_heavy_weights_are_solved_and_gamma_scales_with_one_over_k1(k1):
    """W1 = w1(s) / k1 scales the performance output exactly; where that channel decides the norm the
    optimal gamma scales as 1 / k1 (gamma k1 invariant, 337 for the course rig's default weights). A
    regression: with the stability margin 1e-9 |A| = 1e-5 1/s (W2's pole at 1e4 rad/s) every controller
    whose W1 quasi-integrator pole sat at -0.99995e-5 1/s was refused, and k1 = 4 and 6 had no solution."""
    from pendcon_course.robust.design import generalized_plant
    from pendcon_course.robust.weights import DEFAULT_WEIGHTS
    r = hinf_synthesis(generalized_plant(DEFAULT_WEIGHTS.with_(k1=k1)), 2, 1)
    ref = hinf_synthesis(generalized_plant(DEFAULT_WEIGHTS.with_(k1=8.0)), 2, 1)
    assert r.norm * k1 == pytest.approx(ref.norm * 8.0, rel=0.03)
    assert r.norm <= r.gamma * (1 + 1e-6)
