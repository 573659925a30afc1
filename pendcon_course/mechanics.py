"""The nonlinear Euler-Lagrange model (2.1) of the paper: M(q) q'' + C(q, q') q' + g(q) + M_f(q') = M_a.

Generalised coordinates ``q = (psi, phi, z)`` exactly as the paper orders them:

* ``phi``  [rad] angle of the lower (T-shaped) link from the hanging position (phi = pi is upright),
* ``psi``  [rad] absolute angle of the upper link, same reference; ``delta = psi - phi`` is what the
  joint encoder at D2 reads,
* ``z``    [m]   deflection of the spring mass (only in the ``"spring"`` configuration).

State vectors of this module are ordered ``x = (phi, phi_dot, psi, psi_dot[, z, z_dot])``, the order of
the paper's LQ output matrix C = (L 0 l2 0 q_e) (Sect. III).

Three configurations (paper Sect. II-V):

``"double"``  the plain double pendulum (Sect. II-IV);
``"bar"``     the horizontal bar with both masses m0 fixed on it: the design plant of Sect. V;
``"spring"``  the bar with one mass on its spring: the plant Sect. V's controllers really meet.

The paper's typos, and how this module resolves them:

1. *The torque vector.* The paper writes "the vector with the components 0, 0, M_a". The motor acts
   about D1, i.e. on phi, the *second* coordinate of q = (psi, phi, z); so the generalised force is
   (0, M_a, 0). Only this is consistent with the linearised equation of Sect. V, where M_a stands in the
   phi equation.
2. *Coulomb friction.* ``sign(phi)`` and ``sign(psi - phi)`` must be ``sign(phi_dot)`` and
   ``sign(psi_dot - phi_dot)``: friction opposes the joint *velocity*. The sign function is regularised
   as ``tanh(v / V_EPS)`` with ``V_EPS = 1e-2 rad/s`` so the right-hand side is Lipschitz (an integrator
   with an error bound needs that); below about 10 mrad/s the friction torque fades out smoothly.
3. *Viscous friction at D2.* ``r_psi_v (psi - phi_dot)`` must be ``r_psi_v (psi_dot - phi_dot)``.
4. *The reaction of the D2 friction.* The torque M_f_psi acts between the two links, so it enters the
   psi equation with - and the phi equation with + (generalised force -M_f_psi * d(delta)/dq). The paper
   lists it only on psi; the Lagrangian derivation (``tests/test_mechanics.py`` does it symbolically)
   gives both. The paper's name M_r in (2.1) is its M_f.
5. The spring mass's own contribution to J1 (its distance from D1 changes with z) is second order in z
   and, like the paper, neglected: M(q) is used exactly as printed.
"""
from __future__ import annotations

import numpy as np

from .parameters import NOMINAL, PlantParameters

__all__ = ["CONFIGURATIONS", "V_EPS", "n_dof", "state_names", "mass_matrix", "coriolis", "gravity",
           "friction", "rhs", "energy", "equilibrium_state", "EQUILIBRIA"]

CONFIGURATIONS = ("double", "bar", "spring")
V_EPS = 1e-2
"""Velocity scale [rad/s] of the regularised Coulomb friction sign(v) ~ tanh(v / V_EPS)."""

EQUILIBRIA = {"down-down": (0.0, 0.0), "up-up": (np.pi, 0.0), "down-up": (0.0, np.pi),
              "up-down": (np.pi, np.pi)}
"""Equilibria as (phi, delta) [rad]; the name gives the lower link first (CONTRACT)."""


def _check_config(config: str) -> None:
    if config not in CONFIGURATIONS:
        raise ValueError(f"unknown configuration {config!r}: use one of {', '.join(CONFIGURATIONS)}")


def n_dof(config: str) -> int:
    """Number of degrees of freedom: 3 with the spring, else 2."""
    _check_config(config)
    return 3 if config == "spring" else 2


def state_names(config: str) -> list[str]:
    """Names of the state vector of this module (absolute angles)."""
    names = ["phi", "phi_dot", "psi", "psi_dot"]
    return names + ["z", "z_dot"] if n_dof(config) == 3 else names


def _q(x, config):
    """(psi, phi, z) and their rates from a state vector."""
    x = np.asarray(x, dtype=float)
    if n_dof(config) == 3:
        return np.array([x[2], x[0], x[4]]), np.array([x[3], x[1], x[5]])
    return np.array([x[2], x[0], 0.0]), np.array([x[3], x[1], 0.0])


def mass_matrix(q, p: PlantParameters = NOMINAL, config: str = "double") -> np.ndarray:
    """M(q) of the paper (3x3 over (psi, phi, z)) [kg m^2, kg m, kg]."""
    psi, phi, _ = q
    cd = np.cos(psi - phi)
    m0, l0 = (p.m0, p.L0) if config == "spring" else (0.0, 0.0)
    return np.array([[p.J2, p.b * cd, 0.0],
                     [p.b * cd, p.J1(config), -m0 * l0 * np.cos(phi)],
                     [0.0, -m0 * l0 * np.cos(phi), m0 if config == "spring" else 1.0]])


def coriolis(q, qd, p: PlantParameters = NOMINAL, config: str = "double") -> np.ndarray:
    """C(q, q') q' of the paper [N m, N m, N]."""
    psi, phi, _ = q
    psid, phid, _ = qd
    sd = np.sin(psi - phi)
    m0l0 = p.m0 * p.L0 if config == "spring" else 0.0
    return np.array([p.b * sd * phid ** 2, -p.b * sd * psid ** 2, m0l0 * np.sin(phi) * phid ** 2])


def gravity(q, p: PlantParameters = NOMINAL, config: str = "double") -> np.ndarray:
    """g(q) of the paper: dP/dq [N m, N m, N]."""
    psi, phi, z = q
    return np.array([p.a2 * np.sin(psi), p.a1 * np.sin(phi), p.c * z if config == "spring" else 0.0])


def friction(qd, p: PlantParameters = NOMINAL) -> np.ndarray:
    """Generalised friction forces M_f (typos 2-4 resolved) [N m, N m, N]."""
    psid, phid, _ = qd
    dd = psid - phid
    f1 = p.r_phi_c * np.tanh(phid / V_EPS) + p.r_phi_v * phid
    f2 = p.r_psi_c * np.tanh(dd / V_EPS) + p.r_psi_v * dd
    return np.array([f2, f1 - f2, 0.0])


def rhs(x, torque: float, p: PlantParameters = NOMINAL, config: str = "double",
        friction_on: bool = True) -> np.ndarray:
    """dx/dt of the mechanics for a motor torque ``torque`` = M_a [N m] about D1."""
    q, qd = _q(x, config)
    tau = np.array([0.0, torque, 0.0])
    f = tau - coriolis(q, qd, p, config) - gravity(q, p, config)
    if friction_on:
        f = f - friction(qd, p)
    qdd = np.linalg.solve(mass_matrix(q, p, config), f)
    out = [qd[1], qdd[1], qd[0], qdd[0]]
    if n_dof(config) == 3:
        out += [qd[2], qdd[2]]
    return np.array(out)


def energy(x, p: PlantParameters = NOMINAL, config: str = "double") -> float:
    """Total energy K + P [J] with P as in the paper (zero at phi = psi = pi/2, z = 0)."""
    q, qd = _q(x, config)
    m = mass_matrix(q, p, config)
    if config != "spring":
        m[2, 2] = 0.0
    kin = 0.5 * qd @ m @ qd
    pot = -p.a1 * np.cos(q[1]) - p.a2 * np.cos(q[0])
    if config == "spring":
        pot += 0.5 * p.c * q[2] ** 2
    return float(kin + pot)


def equilibrium_state(name: str, config: str = "double") -> np.ndarray:
    """The state vector at rest in a named equilibrium (CONTRACT names)."""
    if name not in EQUILIBRIA:
        raise ValueError(f"unknown equilibrium {name!r}: use one of {', '.join(EQUILIBRIA)}")
    phi, delta = EQUILIBRIA[name]
    x = np.zeros(2 * n_dof(config))
    x[0], x[2] = phi, phi + delta
    return x

