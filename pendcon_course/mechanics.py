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

Beyond the paper (real rigs, all neutral on the course's rig): the rotor inertias of geared motors at D1
and D2 (``J_rotor1``, ``gear1``, ``J_rotor2``, ``gear2``: constant terms in M(q)), a known torque ``u2``
at D2 (on delta = psi - phi, reaction on link 1) and a torque-input rig (``input = "torque"``: the
torque gain k is 1). The equations themselves are written once, in :mod:`pendcon_course.equations`
(compiled, shared with the simulator's kernel); this module wraps them for numpy callers.
"""
from __future__ import annotations

import numpy as np

from . import equations as eq
from .equations import V_EPS
from .parameters import NOMINAL, PlantParameters

__all__ = ["CONFIGURATIONS", "V_EPS", "n_dof", "state_names", "mass_matrix", "generalized_forces",
           "rhs", "energy", "equilibrium_state", "EQUILIBRIA"]

CONFIGURATIONS = ("double", "bar", "spring")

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


def _state(x, config) -> np.ndarray:
    n = 2 * n_dof(config)
    x = np.ascontiguousarray(x, dtype=float)
    if x.shape != (n,):
        raise ValueError(f"state must be {n} numbers {tuple(state_names(config))}, got shape {x.shape}")
    return x


def mass_matrix(q, p: PlantParameters = NOMINAL, config: str = "double") -> np.ndarray:
    """M(q) of the paper, rotor terms included (3x3 over (psi, phi, z)) [kg m^2, kg m, kg].

    ``q = (psi, phi, z)``; without the spring the z row and column are (0, 0, 1).
    """
    psi, phi, _ = q
    x = np.array([phi, 0.0, psi, 0.0, 0.0, 0.0])
    m11, m12, m22, m1z, mzz = eq.mass(x, eq.pack(p, config))
    return np.array([[m22, m12, 0.0], [m12, m11, m1z], [0.0, m1z, mzz]])


def generalized_forces(x, torque: float = 0.0, p: PlantParameters = NOMINAL, config: str = "double",
                       friction_on: bool = True, u2: float = 0.0) -> np.ndarray:
    """Q - C(q, q') q' - g(q) over (psi, phi, z) [N m, N m, N]: the right-hand side of M q'' = ...

    ``torque`` [N m] is the motor torque about D1, ``u2`` [N m] the known torque at D2.
    """
    x = _state(x, config)
    xx = np.concatenate([x, np.zeros(6 - x.size)])
    r_phi, r_psi, r_z = eq.forces(xx, float(torque), float(u2), eq.pack(p, config, bool(friction_on)))
    return np.array([r_psi, r_phi, r_z])


def rhs(x, torque: float, p: PlantParameters = NOMINAL, config: str = "double",
        friction_on: bool = True, u2: float = 0.0) -> np.ndarray:
    """dx/dt of the mechanics for a motor torque ``torque`` = M_a [N m] about D1 and a known torque
    ``u2`` [N m] at D2 (on delta = psi - phi, its reaction on link 1); state order of this module."""
    x = _state(x, config)
    out = np.empty(x.size)
    eq.deriv(x, float(torque), float(u2), eq.pack(p, config, bool(friction_on)), out)
    return out


def energy(x, p: PlantParameters = NOMINAL, config: str = "double") -> float:
    """Total energy T + P [J], rotors included, with P as in the paper (zero at phi = psi = pi/2, z = 0)."""
    x = _state(x, config)
    q = np.array([x[2], x[0], x[4] if x.size == 6 else 0.0])
    qd = np.array([x[3], x[1], x[5] if x.size == 6 else 0.0])
    m = mass_matrix(q, p, config)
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
