"""The one source of the equations of motion: compiled (numba) functions on one parameter record.

Both the simulator's kernel (:mod:`pendcon_course._kernel`) and :func:`pendcon_course.mechanics.rhs`
(a thin wrapper) call :func:`deriv`; nothing else in the package writes the equations of motion down.
The independent check is :mod:`pendcon_course.symbolic` (sympy derives them from the energies alone).

Coordinates and sign conventions (the paper's): ``phi`` [rad] lower link from hanging (pi = upright),
``psi`` [rad] upper link absolute, ``delta = psi - phi`` [rad] the joint encoder's angle, ``z`` [m] the
spring mass's deflection (``"spring"`` configuration only). State vector
``x = (phi, phi_dot, psi, psi_dot[, z, z_dot])``.

The model, with ``b = m2 l2 L``, ``a1 = (m1 l1 + m2 L) g``, ``a2 = m2 l2 g``:

* kinetic energy ``T = 1/2 J1 phid^2 + 1/2 J2 psid^2 + b cos(delta) phid psid
  + 1/2 J_rotor1 (gear1 phid)^2 + 1/2 J_rotor2 (phid + gear2 deltad)^2`` (+ the spring mass's
  ``1/2 m0 zd^2 - m0 L0 cos(phi) phid zd``), potential ``P = -a1 cos(phi) - a2 cos(psi)`` (+ ``1/2 c z^2``);
* so ``M11 = J1 + J_rotor1 gear1^2 + J_rotor2 (1 - gear2)^2``, ``M22 = J2 + J_rotor2 gear2^2``,
  ``M12 = b cos(delta) + J_rotor2 gear2 (1 - gear2)``; the rotor terms are constant, so the Coriolis
  terms are the plain double pendulum's;
* generalised forces: the motor torque ``tau1`` on phi; a known torque ``tau2`` (``u2``) at D2 acts on
  delta: ``Q_psi += tau2, Q_phi -= tau2``; friction of joint 1 on phi,
  ``f1 = r_phi_c sign(phid) + r_phi_v phid``; friction of joint 2 on delta (``Q_psi -= f2, Q_phi += f2``),
  ``f2 = r_psi_c sign(deltad) + r_psi_v deltad``; ``sign(v)`` is regularised as ``tanh(v / v_eps)``.

Equations (phi row, psi row, z row)::

    M11 phidd + M12 psidd - m0 L0 cos(phi) zdd = tau1 - tau2 - f1 + f2 + b sin(delta) psid^2 - a1 sin(phi)
    M12 phidd + M22 psidd                     = tau2 - f2 - b sin(delta) phid^2 - a2 sin(psi)
    -m0 L0 cos(phi) phidd + m0 zdd            = -m0 L0 sin(phi) phid^2 - c z

The parameter record is a float64 vector; its layout (the ``P_*`` indices) is defined here and only
here, and :func:`pack` is the only code that fills it from a :class:`PlantParameters`. Friction switched
off is a record with zero friction coefficients; the spring is a flag in the record.
"""
from __future__ import annotations

import functools

import numpy as np
from numba import njit

from .parameters import PlantParameters

__all__ = ["P_M11", "P_M12", "P_M22", "P_B", "P_A1", "P_A2", "P_M0L0", "P_M0", "P_C", "P_SPRING",
           "P_RPC", "P_RPV", "P_RSC", "P_RSV", "P_VEPS", "P_K", "N_PRM", "V_EPS", "pack", "mass",
           "forces", "deriv"]

V_EPS = 1e-2
"""Velocity scale [rad/s] of the regularised Coulomb friction sign(v) ~ tanh(v / V_EPS)."""

# ---- the parameter record: index of each entry (SI units) ----
P_M11 = 0     # [kg m^2] constant part of M11: J1 (configuration's) + J_rotor1 gear1^2 + J_rotor2 (1-gear2)^2
P_M12 = 1     # [kg m^2] constant part of M12: J_rotor2 gear2 (1 - gear2)
P_M22 = 2     # [kg m^2] M22: J2 + J_rotor2 gear2^2
P_B = 3       # [kg m^2] b = m2 l2 L, the coefficient of cos(delta) in M12
P_A1 = 4      # [N m] a1 = (m1 l1 + m2 L) g
P_A2 = 5      # [N m] a2 = m2 l2 g
P_M0L0 = 6    # [kg m] m0 L0 of the spring mass
P_M0 = 7      # [kg] m0, the spring mass
P_C = 8       # [N/m] spring constant
P_SPRING = 9  # 1.0 with the spring degree of freedom z, else 0.0
P_RPC = 10    # [N m] Coulomb friction of joint 1 (0 with friction off)
P_RPV = 11    # [N m s/rad] viscous friction of joint 1
P_RSC = 12    # [N m] Coulomb friction of joint 2
P_RSV = 13    # [N m s/rad] viscous friction of joint 2
P_VEPS = 14   # [rad/s] V_EPS
P_K = 15      # [N m per unit u_eff] torque gain: c_a k_i [N m/V], or 1 on a torque-input rig
N_PRM = 16


@functools.lru_cache(maxsize=256)
def pack(p: PlantParameters, config: str = "double", friction: bool = True) -> np.ndarray:
    """The parameter record of :func:`deriv` for a parameter set and configuration (read-only, cached).

    ``friction=False`` zeroes the four friction coefficients.
    """
    from .mechanics import n_dof  # the configuration names live there

    spring = n_dof(config) == 3
    r11, r12, r22 = p.rotor_inertias
    prm = np.zeros(N_PRM)
    prm[P_M11] = p.J1(config) + r11
    prm[P_M12] = r12
    prm[P_M22] = p.J2 + r22
    prm[P_B], prm[P_A1], prm[P_A2] = p.b, p.a1, p.a2
    prm[P_M0L0], prm[P_M0], prm[P_C] = p.m0 * p.L0, p.m0, p.c
    prm[P_SPRING] = 1.0 if spring else 0.0
    if friction:
        prm[P_RPC], prm[P_RPV], prm[P_RSC], prm[P_RSV] = p.r_phi_c, p.r_phi_v, p.r_psi_c, p.r_psi_v
    prm[P_VEPS] = V_EPS
    prm[P_K] = p.k
    prm.setflags(write=False)
    return prm


@njit(cache=True, inline="always")
def mass(x, prm):
    """M(q) over (phi, psi, z): returns (M11, M12, M22, M1z, Mzz); without the spring M1z = 0, Mzz = 1."""
    phi, psi = x[0], x[2]
    m11 = prm[P_M11]
    m12 = prm[P_M12] + prm[P_B] * np.cos(psi - phi)
    m22 = prm[P_M22]
    if prm[P_SPRING] > 0.0:
        return m11, m12, m22, -prm[P_M0L0] * np.cos(phi), prm[P_M0]
    return m11, m12, m22, 0.0, 1.0


@njit(cache=True, inline="always")
def forces(x, tau1, tau2, prm):
    """Right-hand sides (phi, psi, z rows) of M q'' = Q - C(q, q') q' - g(q): what is not inertia.

    ``tau1`` [N m] motor torque about D1 (on phi), ``tau2`` [N m] known torque at D2 (on delta).
    """
    phi, phid, psi, psid = x[0], x[1], x[2], x[3]
    sd = np.sin(psi - phi)
    dd = psid - phid
    veps = prm[P_VEPS]
    f1 = prm[P_RPC] * np.tanh(phid / veps) + prm[P_RPV] * phid
    f2 = prm[P_RSC] * np.tanh(dd / veps) + prm[P_RSV] * dd
    b = prm[P_B]
    # (the order of the terms is the original kernel's: the course's bundled logs regenerate bit for bit)
    r_phi = b * sd * psid * psid - prm[P_A1] * np.sin(phi) + tau1 - (f1 - f2) - tau2
    r_psi = -b * sd * phid * phid - prm[P_A2] * np.sin(psi) - f2 + tau2
    r_z = 0.0
    if prm[P_SPRING] > 0.0:
        r_z = -prm[P_M0L0] * np.sin(phi) * phid * phid - prm[P_C] * x[4]
    return r_phi, r_psi, r_z


@njit(cache=True, inline="always")
def deriv(x, tau1, tau2, prm, out):
    """Writes dx/dt of (phi, phid, psi, psid[, z, zd]) into ``out[0:4]`` (``out[0:6]`` with the spring).

    Solves M q'' = r for q'': the z row is eliminated first (z'' = (r_z + m0 L0 cos(phi) phi'') / m0),
    then the 2x2 system in (phi'', psi'') by Cramer's rule. (Written in the original kernel's order of
    operations, so that the course's rig, with no rotors, gives the same bits as before.)
    """
    m11, m12, m22, _, _ = mass(x, prm)
    r_phi, r_psi, r_z = forces(x, tau1, tau2, prm)
    spring = prm[P_SPRING] > 0.0
    if spring:
        m0l0, m0 = prm[P_M0L0], prm[P_M0]
        cphi = np.cos(x[0])
        m11 = m11 - m0l0 * m0l0 * cphi * cphi / m0
        r_phi = r_phi + m0l0 * cphi * r_z / m0
    # M12^2 = (r12 + b cos(delta))^2 expanded: b^2 cos(delta)^2 exactly when r12 = 0
    r12, b, cd = prm[P_M12], prm[P_B], np.cos(x[2] - x[0])
    det = m11 * m22 - ((r12 + 2.0 * b * cd) * r12 + b * b * cd * cd)
    psidd = (m11 * r_psi - m12 * r_phi) / det
    phidd = (m22 * r_phi - m12 * r_psi) / det
    out[0] = x[1]
    out[1] = phidd
    out[2] = x[3]
    out[3] = psidd
    if spring:
        out[4] = x[5]
        out[5] = (r_z + prm[P_M0L0] * np.cos(x[0]) * phidd) / prm[P_M0]
