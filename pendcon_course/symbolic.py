"""The Euler-Lagrange equations derived symbolically (sympy) from the paper's energies alone.

This is the second, independent route to the model of :mod:`pendcon_course.mechanics` (whose equations
are written once, in :mod:`pendcon_course.equations`): nothing here uses M(q), C(q, q') or g(q) as
the paper prints them. The kinetic energy K (links, the spring mass, and the rotors of geared motors:
1/2 J_r1 (g1 phi')^2 at D1, 1/2 J_r2 (phi' + g2 delta')^2 at D2) and the potential energy P are
written down, the motor torque, the known torque u2 at D2 and the friction torques enter as generalised
forces by virtual work (the torque at D1 on phi, the torques at D2 on delta = psi - phi), and sympy
does the rest. Notebook 01 renders the result; ``tests/test_mechanics.py`` compares it with the
numeric model at random states and random parameters.
"""
from __future__ import annotations

import functools

import numpy as np
import sympy as sp

from . import mechanics as mech
from .parameters import NOMINAL, PlantParameters

__all__ = ["Derivation", "derive", "numeric_rhs"]

t = sp.symbols("t")
SYMBOLS = dict(zip(["J1", "J2", "b", "a1", "a2", "m0", "L0", "c", "tau", "r_phi_c", "r_phi_v",
                    "r_psi_c", "r_psi_v", "v_eps", "J_rotor1", "gear1", "J_rotor2", "gear2", "u2"],
                   sp.symbols("J_1 J_2 b a_1 a_2 m_0 L_0 c tau r_phic r_phiv r_psic r_psiv v_eps "
                              "J_r1 g_1 J_r2 g_2 u_2")))


class Derivation:
    """The pieces of the derivation, for display: q, K, P, the generalised forces Q, the equations."""

    def __init__(self, q, K, P, Q, equations, accelerations):
        self.q, self.K, self.P, self.Q = q, K, P, Q
        self.equations = equations          # d/dt dL/dq' - dL/dq - Q = 0, one per coordinate
        self.accelerations = accelerations  # q'' solved, same order as q

    def mass_matrix(self) -> sp.Matrix:
        """M(q) read off the equations: the coefficients of q''."""
        acc = [sp.diff(x, t, 2) for x in self.q]
        return sp.Matrix([[sp.expand(e).coeff(a) for a in acc] for e in self.equations])


@functools.lru_cache(maxsize=None)
def derive(config: str = "double") -> Derivation:
    """Derive the equations of motion for a configuration (``double``, ``bar``, ``spring``)."""
    s = SYMBOLS
    psi, phi, z = (sp.Function(n)(t) for n in ("psi", "phi", "z"))
    spring = mech.n_dof(config) == 3
    q = [psi, phi, z] if spring else [psi, phi]
    qd = [sp.diff(x, t) for x in q]
    delta_dot = qd[0] - qd[1]
    K = (s["J2"] * qd[0] ** 2 + 2 * s["b"] * sp.cos(psi - phi) * qd[0] * qd[1]
         + s["J1"] * qd[1] ** 2) / 2
    # rotors: the D1 motor's turns at gear1 phi' (stator on the base), the D2 motor's at
    # phi' + gear2 delta' (stator on link 1, rotor geared to link 2)
    K += (s["J_rotor1"] * (s["gear1"] * qd[1]) ** 2
          + s["J_rotor2"] * (qd[1] + s["gear2"] * delta_dot) ** 2) / 2
    P = -s["a1"] * sp.cos(phi) - s["a2"] * sp.cos(psi)
    if spring:
        K += (-2 * s["m0"] * s["L0"] * sp.cos(phi) * qd[1] * qd[2] + s["m0"] * qd[2] ** 2) / 2
        P += s["c"] * z ** 2 / 2
    lag = K - P
    f1 = s["r_phi_c"] * sp.tanh(qd[1] / s["v_eps"]) + s["r_phi_v"] * qd[1]
    f2 = s["r_psi_c"] * sp.tanh(delta_dot / s["v_eps"]) + s["r_psi_v"] * delta_dot
    F1, F2 = sp.symbols("F1 F2")  # friction torques, held fixed while differentiating the power
    power = (s["tau"] - F1) * qd[1] + (s["u2"] - F2) * delta_dot
    Q = [sp.diff(power, v).subs({F1: f1, F2: f2}) for v in qd]
    eqs = [sp.diff(sp.diff(lag, v), t) - sp.diff(lag, x) - Qi for x, v, Qi in zip(q, qd, Q)]
    acc = [sp.diff(v, t) for v in qd]
    A, B = sp.linear_eq_to_matrix([sp.expand(e) for e in eqs], acc)
    sol = list(A.LUsolve(B))
    return Derivation(q, K, P, Q, eqs, sol)


@functools.lru_cache(maxsize=None)
def _lambdified(config):
    d = derive(config)
    n = len(d.q)
    xs = sp.symbols(f"x0:{2 * n}")
    qd = [sp.diff(x, t) for x in d.q]
    rep = {v: xs[n + i] for i, v in enumerate(qd)}
    rep2 = {x: xs[i] for i, x in enumerate(d.q)}
    expr = [a.subs(rep).subs(rep2) for a in d.accelerations]
    return sp.lambdify(list(xs) + list(SYMBOLS.values()), expr, "math", cse=True), n


def numeric_rhs(x, torque: float, p: PlantParameters = NOMINAL, config: str = "double",
                u2: float = 0.0, friction_on: bool = True):
    """dx/dt from the symbolic derivation, in the state order of :mod:`pendcon_course.mechanics`.

    ``torque`` [N m] about D1, ``u2`` [N m] at D2; the parameters enter from ``p`` directly (links,
    rotors, gears, friction), not through the numeric model's parameter record.
    """
    f, n = _lambdified(config)
    x = np.asarray(x, dtype=float)
    s = [x[2], x[0], x[4], x[3], x[1], x[5]] if n == 3 else [x[2], x[0], x[3], x[1]]
    fr = 1.0 if friction_on else 0.0
    vals = [p.J1(config), p.J2, p.b, p.a1, p.a2, p.m0, p.L0, p.c, torque, fr * p.r_phi_c,
            fr * p.r_phi_v, fr * p.r_psi_c, fr * p.r_psi_v, mech.V_EPS, p.J_rotor1, p.gear1,
            p.J_rotor2, p.gear2, u2]
    acc = np.array(f(*(float(v) for v in s), *(float(v) for v in vals)), dtype=float).ravel()
    out = [x[1], acc[1], x[3], acc[0]]
    return np.array(out + [x[5], acc[2]] if n == 3 else out)
