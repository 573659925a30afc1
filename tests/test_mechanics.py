"""The Euler-Lagrange model checked two independent ways.

1. A symbolic derivation (sympy) from the kinetic and potential energy of the paper alone, with the
   friction torques entering as generalised forces through the joint angles they act on, against the
   numeric right-hand side :func:`pendcon_course.mechanics.rhs` (and the compiled kernel) at random
   states.
2. Energy: with friction and input off, K + P is conserved along a tightly integrated trajectory.
"""
import functools

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from pendcon_course import mechanics as mech
from pendcon_course import _kernel
from pendcon_course.parameters import NOMINAL
from pendcon_course.plant import Plant
from pendcon_course.simulate import _pack_params


@functools.lru_cache(maxsize=None)
def _symbolic_rhs(config):
    """q'' from d/dt dL/dq' - dL/dq = Q, derived symbolically; returns a numpy function."""
    t = sp.symbols("t")
    psi, phi, z = (sp.Function(n)(t) for n in ("psi", "phi", "z"))
    J1, J2, b, a1, a2, m0, L0, c, tau = sp.symbols("J1 J2 b a1 a2 m0 L0 c tau")
    rpc, rpv, rsc, rsv, veps = sp.symbols("rpc rpv rsc rsv veps")
    spring = config == "spring"
    q = [psi, phi, z] if spring else [psi, phi]
    qd = [sp.diff(x, t) for x in q]
    # kinetic energy straight from the paper's M(q); potential P(q)
    K = (J2 * qd[0] ** 2 + 2 * b * sp.cos(psi - phi) * qd[0] * qd[1] + J1 * qd[1] ** 2) / 2
    P = -a1 * sp.cos(phi) - a2 * sp.cos(psi)
    if spring:
        K += (-2 * m0 * L0 * sp.cos(phi) * qd[1] * qd[2] + m0 * qd[2] ** 2) / 2
        P += c * z ** 2 / 2
    Lag = K - P
    # generalised forces by virtual work: motor torque and joint-1 friction act on phi,
    # joint-2 friction on delta = psi - phi
    delta = psi - phi
    f1 = rpc * sp.tanh(qd[1] / veps) + rpv * qd[1]
    dd = sp.diff(delta, t)
    f2 = rsc * sp.tanh(dd / veps) + rsv * dd
    F1, F2 = sp.symbols("F1 F2")  # the friction torques, held fixed while taking d/dq'
    work_rate = (tau - F1) * qd[1] - F2 * dd
    Q = [sp.diff(work_rate, v).subs({F1: f1, F2: f2}) for v in qd]
    eqs = [sp.diff(sp.diff(Lag, v), t) - sp.diff(Lag, x) - Qi for x, v, Qi in zip(q, qd, Q)]
    acc = [sp.diff(v, t) for v in qd]
    A, B = sp.linear_eq_to_matrix([sp.expand(e) for e in eqs], acc)
    sol = A.LUsolve(B)
    syms = sp.symbols(f"s0:{2 * len(q)}")
    subs = {}
    for i, (x, v) in enumerate(zip(q, qd)):
        subs[v] = syms[len(q) + i]
        subs[x] = syms[i]
    # derivatives first, then the functions
    expr = [s.subs({k: subs[k] for k in qd}).subs({k: subs[k] for k in q}) for s in sol]
    params = (J1, J2, b, a1, a2, m0, L0, c, tau, rpc, rpv, rsc, rsv, veps)
    return sp.lambdify(syms + params, expr, "numpy"), len(q)


def _sym_eval(config, x, torque, p=NOMINAL):
    f, nq = _symbolic_rhs(config)
    # state (phi, phid, psi, psid[, z, zd]) -> (psi, phi[, z], psid, phid[, zd])
    if nq == 3:
        s = [x[2], x[0], x[4], x[3], x[1], x[5]]
    else:
        s = [x[2], x[0], x[3], x[1]]
    acc = f(*s, p.J1(config), p.J2, p.b, p.a1, p.a2, p.m0, p.L0, p.c, torque, p.r_phi_c,
            p.r_phi_v, p.r_psi_c, p.r_psi_v, mech.V_EPS)
    acc = np.array(acc, dtype=float).ravel()
    out = [x[1], acc[1], x[3], acc[0]]
    if nq == 3:
        out += [x[5], acc[2]]
    return np.array(out)


@pytest.mark.parametrize("config", mech.CONFIGURATIONS)
def test_numeric_rhs_matches_symbolic_lagrange(config):
    rng = np.random.default_rng(7)
    n = 2 * mech.n_dof(config)
    for _ in range(25):
        x = rng.uniform(-np.pi, np.pi, n)
        x[1::2] = rng.uniform(-5, 5, n // 2)          # rates [rad/s] (or m/s for z)
        if n == 6:
            x[4], x[5] = rng.uniform(-0.02, 0.02), rng.uniform(-0.5, 0.5)
        tau = rng.uniform(-0.5, 0.5)
        ref = _sym_eval(config, x, tau)
        got = mech.rhs(x, tau, NOMINAL, config)
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("config", mech.CONFIGURATIONS)
def test_compiled_kernel_rhs_matches_numpy(config):
    rng = np.random.default_rng(3)
    prm = _pack_params(Plant(config=config))
    n = 2 * mech.n_dof(config)
    out = np.zeros(n)
    for _ in range(25):
        x = rng.uniform(-3, 3, n)
        tau = rng.uniform(-0.5, 0.5)
        _kernel.mech_deriv(x, tau, prm, config == "spring", True, out)
        np.testing.assert_allclose(out, mech.rhs(x, tau, NOMINAL, config), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("config", mech.CONFIGURATIONS)
def test_energy_is_conserved_without_friction_and_input(config):
    x0 = mech.equilibrium_state("up-up", config)
    x0[0] += 0.4
    x0[2] -= 0.3
    x0[1] = 1.0
    if config == "spring":
        x0[4] = 0.01
    sol = solve_ivp(lambda t, x: mech.rhs(x, 0.0, NOMINAL, config, friction_on=False), (0, 3.0), x0,
                    method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    e = [mech.energy(sol.sol(t), NOMINAL, config) for t in np.linspace(0, 3, 61)]
    # the motion is violent (the links swing through), so the energy check is meaningful
    assert np.ptp(sol.y[0]) > 1.0
    scale = NOMINAL.a1 + NOMINAL.a2
    assert np.ptp(e) < 1e-8 * scale


def test_friction_dissipates_energy():
    x0 = mech.equilibrium_state("down-down")
    x0[0], x0[2] = 0.5, 0.8
    sol = solve_ivp(lambda t, x: mech.rhs(x, 0.0), (0, 2.0), x0, rtol=1e-9, atol=1e-11,
                    dense_output=True)
    e = np.array([mech.energy(sol.sol(t)) for t in np.linspace(0, 2, 41)])
    assert np.all(np.diff(e) <= 1e-9) and e[-1] < e[0] - 1e-3


def test_equilibria_are_at_rest():
    for name in mech.EQUILIBRIA:
        for config in mech.CONFIGURATIONS:
            x = mech.equilibrium_state(name, config)
            np.testing.assert_allclose(mech.rhs(x, 0.0, NOMINAL, config), 0.0, atol=1e-12)


def test_bad_configuration_and_equilibrium_names():
    with pytest.raises(ValueError, match="unknown configuration 'tripple'"):
        mech.n_dof("tripple")
    with pytest.raises(ValueError, match="unknown equilibrium 'upup'"):
        mech.equilibrium_state("upup")
