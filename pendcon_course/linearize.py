"""Linearisation of the Euler-Lagrange model at its four equilibria, and the paper's transfer functions.

At an equilibrium q* (q' = 0) the Coriolis terms are quadratic in the rates and drop out, so

    M(q*) dq'' + F dq' + K dq = (0, k, 0)^T u,      K = dg/dq (q*),   F = viscous friction (optional)

with ``u`` the amplifier input voltage [V] and ``k`` = c_a k_i [N m/V] (the torque k u; no PWM lag, no
extension: those live in :mod:`pendcon_course.actuator`); on a torque-input rig ``u`` is the torque
[N m] and k = 1. M(q*) includes the rotor inertias of geared motors (constant terms, see
:mod:`pendcon_course.equations`); encoder offsets do not enter (states are deviations). States are deviations from the equilibrium,
ordered (phi, phi_dot, psi, psi_dot[, z, z_dot]) as in :mod:`pendcon_course.mechanics`; outputs are
the measured ``delta`` = psi - phi and ``phi`` (both deviations) [rad]. Coulomb friction is not
linearisable and is left out; viscous friction is included only on request (the paper's transfer
functions are "if friction is neglected").
"""
from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

from . import mechanics as mech
from .parameters import NOMINAL, PlantParameters

__all__ = ["linear_model", "up_up", "PoleZero", "pole_zero_structure"]


def _stiffness(q, p, config):
    psi, phi, _ = q
    return np.diag([p.a2 * np.cos(psi), p.a1 * np.cos(phi), p.c if config == "spring" else 0.0])


def _damping(p):
    # d(friction)/d(q_dot) of the viscous part, over (psi, phi, z): f2 = r_psi_v (psi' - phi'),
    # f = (f2, f1 - f2, 0)
    rv1, rv2 = p.r_phi_v, p.r_psi_v
    return np.array([[rv2, -rv2, 0.0], [-rv2, rv1 + rv2, 0.0], [0.0, 0.0, 0.0]])


def linear_model(equilibrium: str = "up-up", p: PlantParameters = NOMINAL, config: str = "double",
                 viscous: bool = False, name: str | None = None) -> ct.StateSpace:
    """The linearised mechanics at a named equilibrium as a python-control StateSpace.

    Input ``u`` [V] (torque k u about D1), outputs ``delta``, ``phi`` [rad] (deviations).

    Examples
    --------
    >>> from pendcon_course.linearize import linear_model
    >>> G = linear_model("up-up")
    >>> G.input_labels, G.output_labels
    (['u'], ['delta', 'phi'])
    """
    x0 = mech.equilibrium_state(equilibrium, config)
    nd = mech.n_dof(config)
    q0 = np.array([x0[2], x0[0], 0.0])
    m = mech.mass_matrix(q0, p, config)[:nd, :nd]
    k = _stiffness(q0, p, config)[:nd, :nd]
    f = _damping(p)[:nd, :nd] if viscous else np.zeros((nd, nd))
    b = np.array([0.0, p.k, 0.0])[:nd]
    minv = np.linalg.inv(m)
    # q-order (psi, phi, z) -> state order (phi, phi_dot, psi, psi_dot, z, z_dot)
    pos = {0: 2, 1: 0, 2: 4}  # index of q_i in the state vector
    n = 2 * nd
    a = np.zeros((n, n))
    bb = np.zeros((n, 1))
    for i in range(nd):
        a[pos[i], pos[i] + 1] = 1.0
        for j in range(nd):
            a[pos[i] + 1, pos[j]] = -(minv @ k)[i, j]
            a[pos[i] + 1, pos[j] + 1] = -(minv @ f)[i, j]
        bb[pos[i] + 1, 0] = (minv @ b)[i]
    c = np.zeros((2, n))
    c[0, 2], c[0, 0] = 1.0, -1.0  # delta = psi - phi
    c[1, 0] = 1.0                 # phi
    states = [s for s in mech.state_names(config)]
    return ct.ss(a, bb, c, np.zeros((2, 1)), inputs=["u"], outputs=["delta", "phi"], states=states,
                 name=name or f"G_{config}_{equilibrium}")


def up_up(p: PlantParameters = NOMINAL, config: str = "double", viscous: bool = False) -> ct.StateSpace:
    """The design plant at up-up (CONTRACT's ``up_up``, ``up_up_bar``, ``up_up_spring``)."""
    return linear_model("up-up", p, config, viscous)


@dataclass(frozen=True)
class PoleZero:
    """The pole/zero structure of G_delta and G_phi at up-up (paper Sect. II), all in rad/s."""

    omega_1: float   # the two real pole pairs +-omega_1, +-omega_2 (omega_1 < omega_2)
    omega_2: float
    omega_z1: float  # zeros +-omega_z1 of G_delta
    omega_z2: float  # zeros +-omega_z2 of G_phi
    k_1: float       # high-frequency gains of G_delta, G_phi [rad/(V s^2)] (leading coefficients)
    k_2: float


def pole_zero_structure(p: PlantParameters = NOMINAL, config: str = "double") -> PoleZero:
    """omega_1, omega_2, omega_z1, omega_z2 and the gains k_1, k_2 of the frictionless up-up model.

    Closed form: with a frictionless model all poles and zeros are +-pairs, so they come from the
    polynomials in s^2 of G_delta and G_phi.
    """
    g = up_up(p, config)
    poles = np.sort(np.abs(np.real(g.poles()[np.abs(np.real(g.poles())) > 1e-9])))
    w = np.unique(np.round(poles, 9))
    tf = ct.ss2tf(g)

    def _zero(num):
        num = np.trim_zeros(np.asarray(num, float), "f")
        roots = np.roots(num)
        real = roots[np.abs(roots.imag) < 1e-6 * max(1.0, np.max(np.abs(roots)))].real
        return float(np.max(np.abs(real))) if real.size else float("nan"), float(num[0])

    (wz1, k1), (wz2, k2) = _zero(tf.num[0][0]), _zero(tf.num[1][0])
    return PoleZero(float(w[0]), float(w[-1]), wz1, wz2, k1, k2)
