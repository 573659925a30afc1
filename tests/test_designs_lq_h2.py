"""LQ and H2 (Sect. III): Riccati solutions against second methods, limits, the separation principle."""
import control as ct
import numpy as np
import pytest
from scipy.linalg import schur

from pendcon_course.designs import h2, kalman_gain, lq, lq_gain, sensor_noise_density
from pendcon_course.designs._common import augmented_plant
from pendcon_course.designs.h2 import noise_input_matrix
from pendcon_course.evaluation import closed_loop_poles, evaluation_plants, ti_rolloff
from pendcon_course.designs import pole_placement
from pendcon_course.linearize import pole_zero_structure, up_up
from pendcon_course.parameters import NOMINAL


def _care_by_hamiltonian(A, B, Q, R):
    """P of A'P + PA - P B R^-1 B' P + Q = 0 from the stable invariant subspace (ordered Schur)."""
    n = A.shape[0]
    H = np.block([[A, -B @ np.linalg.solve(R, B.T)], [-Q, -A.T]])
    T, Z, sdim = schur(H, sort="lhp")
    assert sdim == n
    U1, U2 = Z[:n, :n], Z[n:, :n]
    return np.real(U2 @ np.linalg.inv(U1))


def test_lq_gain_equals_hamiltonian_solution():
    r, qe = 1e-3, 0.5
    F, _ = lq_gain(r, qe)
    A, B, _ = augmented_plant()
    C = np.array([[NOMINAL.L, 0, NOMINAL.l2, 0, qe]])
    P = _care_by_hamiltonian(A, B, C.T @ C, np.array([[r]]))
    assert np.allclose(F, -(B.T @ P / r).ravel(), rtol=1e-6)


def test_lq_large_r_gives_mirrored_poles():
    # paper: for a large r the closed-loop poles are the stable and the mirrored unstable plant poles
    pz = pole_zero_structure()
    _, poles = lq_gain(r=1e4, q_e=0.5)
    fast = np.sort(np.abs(poles))[1:]
    assert np.allclose(fast, [pz.omega_1, pz.omega_1, pz.omega_2, pz.omega_2], rtol=1e-3)
    assert np.min(np.abs(poles)) < 1e-2          # the integrator's pole creeps to 0
    assert np.all(poles.real < 0)


def test_lq_satisfies_kalmans_return_difference_inequality():
    # optimality check independent of the solver: |1 + F (jwI - A)^-1 B| >= 1 for every omega
    F, _ = lq_gain()
    A, B, _ = augmented_plant()
    for w in np.logspace(-2, 4, 300):
        L = -(F[None, :] @ np.linalg.solve(1j * w * np.eye(5) - A, B))[0, 0]
        assert abs(1 + L) >= 1 - 1e-9


def test_lq_needs_a_nonzero_q_e():
    with pytest.raises(ValueError, match="q_e"):
        lq(q_e=0.0)
    with pytest.raises(ValueError, match="r must"):
        lq(r=-1.0)


def test_kalman_gain_equals_dual_lqr_by_a_second_solver():
    # scipy's CARE (ours) against slycot's sb02md (python-control's lqr on the dual problem)
    s = 3e-8
    L, poles, _ = kalman_gain(s)
    g = up_up()
    bw = noise_input_matrix()
    v = sensor_noise_density()
    Kd, _, _ = ct.lqr(np.asarray(g.A).T, np.asarray(g.C).T, s * bw @ bw.T, v * np.eye(2))
    assert np.allclose(L, np.asarray(Kd).T, rtol=1e-5)
    assert np.all(poles.real < 0)


def test_sensor_noise_density_is_quantisation_variance_times_sample_time():
    res = 2 * np.pi / 8192
    assert sensor_noise_density(NOMINAL, 1e-3) == pytest.approx(res ** 2 / 12 * 1e-3, rel=1e-9)
    assert sensor_noise_density(NOMINAL, 2e-3) == pytest.approx(2 * sensor_noise_density(NOMINAL, 1e-3))


def test_noise_enters_as_torques_through_the_inverse_mass_matrix():
    bw = noise_input_matrix()
    g = up_up()
    # a torque about phi enters exactly like the motor torque k u (same generalised coordinate)
    assert np.allclose(bw[:, 1] * NOMINAL.k, np.asarray(g.B).ravel(), rtol=1e-12)


def test_h2_closed_loop_has_lq_and_filter_poles_separation_principle():
    d = h2()
    ev = np.sort_complex(closed_loop_poles(d.K, up_up()))
    want = np.sort_complex(np.concatenate([d.info["lq_poles"], d.info["filter_poles"]]))
    assert ev.size == want.size == 9
    for p in want:
        assert np.min(np.abs(ev - p)) < 1e-6 * max(1.0, abs(p))


def test_h2_rolls_off_faster_than_pole_placement():
    # paper Sect. IV: T_i rolls off with 60 dB/decade for H2 and 40 for pole placement
    G = up_up()
    assert ti_rolloff(h2().K, G) == pytest.approx(-60.0, abs=2.0)
    assert ti_rolloff(pole_placement().K, G) == pytest.approx(-40.0, abs=2.0)


def test_sigma_w_trade_off():
    # large sigma_w: LQ-like, nice Nyquist, unstable with the IdHFDyn; small: insensitive, worse Nyquist
    from pendcon_course.designs.experiments import sigma_w_tradeoff
    rows = sigma_w_tradeoff([1e-9, 3e-8, 1e-4], disturbance=False)
    assert rows[0]["stable_extended"] and rows[1]["stable_extended"]
    assert not rows[2]["stable_extended"] and rows[2]["resonance_pole_real"] > 0
    dist = [r["nyquist_distance"] for r in rows]
    assert dist[0] < dist[1] < dist[2]
    assert rows[0]["filter_speed"] < rows[1]["filter_speed"] < rows[2]["filter_speed"]


def test_h2_is_designed_for_the_bar_too():
    d = h2(config="bar")
    assert d.settings["config"] == "bar"
    assert np.max(closed_loop_poles(d.K, evaluation_plants("bar")["nominal"]).real) < 0


def test_h2_bad_input():
    with pytest.raises(ValueError, match="sigma_w"):
        h2(sigma_w=0.0)
    with pytest.raises(ValueError, match="sample_time"):
        h2(sample_time=-1e-3)
