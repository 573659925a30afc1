"""A slow, tight reference for the simulator: ``scipy.integrate.solve_ivp`` on the same loop.

It shares no code with the compiled kernel: the mechanics come from the sympy derivation of
:mod:`pendcon_course.symbolic` (Euler-Lagrange from the energies, rotors and the D2 torque included;
not :mod:`pendcon_course.equations`, which the kernel uses), the actuator chain from
:func:`pendcon_course.actuator.chain_lti`. Used by the tests and the benchmark only. Continuous
controllers and open-loop inputs (``u`` and ``u2`` zero-order held), no delay, no quantisation.
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from .actuator import chain_lti
from .symbolic import numeric_rhs
from .mechanics import EQUILIBRIA, equilibrium_state, n_dof
from .plant import Plant

__all__ = ["reference_simulate"]


def reference_simulate(plant: Plant, t_eval, *, controller=None, u=None, sample_time=None,
                       disturbance: float = 0.0, x0=None, equilibrium="up-up", rtol=1e-10,
                       atol=1e-12, method="Radau", u2=None):
    """Mechanical states at ``t_eval`` for a continuous controller (u = K y) or a ZOH input ``u``.

    A ZOH input is integrated sample by sample (the integrator restarts at every jump), so the
    reference is not smeared by the discontinuities. ``u2`` [N m]: the known torque at D2, one value
    per sample (open loop only). Returns an array (len(t_eval), n_mech).
    """
    if plant.actuator.delay:
        raise ValueError("reference_simulate: no delay support (it is the simulator that has one)")
    chain = chain_lti(plant.actuator)
    Aa, Ba, Ca, Da = (np.asarray(M, float) for M in (chain.A, chain.B, chain.C, chain.D))
    nm = 2 * n_dof(plant.config)
    if x0 is None:
        x0 = equilibrium_state(equilibrium, plant.config)
    phi_e, delta_e = EQUILIBRIA[equilibrium]
    y0 = np.array([delta_e, phi_e])
    umax = np.inf if plant.actuator.u_max is None else plant.actuator.u_max
    if controller is not None:
        K = controller
        Ak, Bk, Ck, Dk = (np.asarray(M, float) for M in (K.A, K.B, K.C, K.D))
        nk = K.nstates
    else:
        nk = 0

    p, cfg, fric = plant.params, plant.config, plant.friction

    def f(t, X, u_const, u2_const=0.0):
        xm, xk, xa = X[:nm], X[nm:nm + nk], X[nm + nk:]
        y = np.array([xm[2] - xm[0], xm[0]]) - y0
        if controller is not None:
            uc = float((Ck @ xk + Dk @ y)[0]) + disturbance
            dxk = Ak @ xk + Bk @ y
        else:
            uc, dxk = u_const, np.zeros(0)
        us = min(max(uc, -umax), umax)
        ueff = float((Ca @ xa)[0] + Da[0, 0] * us)
        dxa = Aa @ xa + Ba[:, 0] * us
        dxm = numeric_rhs(xm, p.k * ueff, p, cfg, u2=u2_const, friction_on=fric)
        return np.concatenate([dxm, dxk, dxa])

    X0 = np.concatenate([np.asarray(x0, float), np.zeros(nk + chain.nstates)])
    t_eval = np.asarray(t_eval, float)
    if controller is not None:
        sol = solve_ivp(f, (0.0, t_eval[-1]), X0, method=method, t_eval=t_eval, rtol=rtol, atol=atol,
                        args=(0.0,))
        return sol.y[:nm].T
    out = np.zeros((t_eval.size, nm))
    u = np.asarray(u, float)
    u2 = np.zeros_like(u) if u2 is None else np.broadcast_to(np.asarray(u2, float), u.shape)
    X = X0
    for j, (uj, u2j) in enumerate(zip(u, u2)):
        t0, t1 = j * sample_time, (j + 1) * sample_time
        mask = (t_eval >= t0 - 1e-12) & (t_eval < t1 - 1e-12)
        sol = solve_ivp(f, (t0, t1), X, method=method, rtol=rtol, atol=atol,
                        args=(float(uj), float(u2j)), dense_output=True)
        if mask.any():
            out[mask] = sol.sol(t_eval[mask])[:nm].T
        X = sol.y[:, -1]
    return out
