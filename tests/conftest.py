"""Shared fixtures. ``state_feedback_controller`` is an independent, minimal stabilising controller
(full state feedback with filtered differentiators, poles by Ackermann), so the foundation tests need
no design module."""
import control as ct
import numpy as np
import pytest

from pendcon_course.linearize import pole_zero_structure, up_up


def make_state_feedback_controller(lam=0.5, gamma=0.05):
    """u = K y from poles -lam w1 (x2), -lam w2 (x2), -w1 (integrator) and filters T0 = gamma T_D."""
    g = up_up()
    pz = pole_zero_structure()
    T = np.array([[-1, 0, 1, 0], [0, -1, 0, 1], [1, 0, 0, 0], [0, 1, 0, 0]], float)
    Az, Bz = T @ g.A @ np.linalg.inv(T), T @ g.B
    Aa = np.zeros((5, 5))
    Aa[:4, :4] = Az
    Aa[4, 2] = -1.0
    Ba = np.vstack([Bz, [[0.0]]])
    w1, w2 = pz.omega_1, pz.omega_2
    F = -np.atleast_2d(ct.acker(Aa, Ba, [-lam * w1, -lam * w1, -lam * w2, -lam * w2, -w1]))[0]
    k1, td1, k2, td2, k3 = F[0], F[1] / F[0], F[2], F[3] / F[2], F[4]
    s = ct.tf("s")
    kd = k1 * (1 + td1 * s) / (1 + gamma * td1 * s)
    kp = k2 * (1 + td2 * s) / (1 + gamma * td2 * s) - k3 / s
    return ct.ss(ct.tf([[kd.num[0][0], kp.num[0][0]]], [[kd.den[0][0], kp.den[0][0]]]))


@pytest.fixture(scope="session")
def state_feedback_controller():
    return make_state_feedback_controller()
