"""The compiled fixed-step kernel behind :mod:`pendcon_course.simulate` (numba, classic RK4).

Why a fixed-step RK4 on the whole loop works here: the stiffness of this system (the IdHFDyn poles at
2600 rad/s, the PWM pole at 2857 rad/s, fast controller poles) is all in *linear* blocks whose
eigenvalues are known before the run, so the step h is chosen from their spectral radius
(|h lambda| <= 1, well inside RK4's stability region |h lambda| < 2.78) and from the sample times (every
sample time is a whole number of steps, so zero-order-hold inputs jump only at step boundaries and
RK4 keeps its order). The mechanics are slow and smooth (Coulomb friction is regularised, see
:mod:`pendcon_course.equations`, whose :func:`~pendcon_course.equations.deriv` is the one
implementation of the equations of motion, shared with :func:`pendcon_course.mechanics.rhs`).
Accuracy is verified against ``solve_ivp`` on the sympy-derived equations (``tests/test_simulate.py``).

What :func:`run` takes (all built by :class:`pendcon_course.simulate.Simulator`):

* ``X``: the state ``(phi, phi_dot, psi, psi_dot[, z, z_dot], x_controller, x_actuator)``, advanced in
  place;
* ``prm``: the mechanics' parameter record (layout in :mod:`pendcon_course.equations`);
* ``li``, ``lf``: the loop's integer and float settings (layouts ``I_*`` and ``F_*`` below);
* ``ctrl = (Ak, Bk, Ck, Dk)``: the controller, u = K y (empty matrices in open loop);
* ``chain = (Aa, Ba, Ca)``: the linear actuator chain after the limit (its D is ``lf[F_DA]``);
* ``y0``: the operating point subtracted from the measured (delta, phi);
* ``signals``: one row per sample (zero-order hold at ``lf[F_TS]``), columns ``S_*`` below;
* ``hist``: the saturated input at every step (for a dead time), ``log_t``, ``log_x``, ``log_sig``:
  the log, one row every ``li[I_LOG_EVERY]`` steps.

Sign conventions: the paper's; u = K y with y = (delta, phi) measured - y0; measured = true + encoder
offset (+ held noise), quantised when ``lf[F_QRES] > 0``.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .equations import P_K, deriv

MODE_OPEN, MODE_CONT, MODE_DISC = 0, 1, 2

# integer settings li[...]
I_NSTEPS, I_LOG_EVERY, I_NM, I_NK, I_NA, I_MODE, I_K_EVERY, I_HIST_POS, I_HIST_INTERP = range(9)
N_I = 9
# float settings lf[...]
(F_T0, F_H, F_TS, F_U_MAX, F_DELAY, F_QRES, F_ABORT, F_DA, F_OFFSET_PHI,
 F_OFFSET_DELTA) = range(10)
N_F = 10
# columns of signals[sample, ...]: open-loop input u, disturbance d (closed loop), torque u2 at D2 [N m],
# measurement noise of delta and phi [rad]
S_U, S_D, S_U2, S_N_DELTA, S_N_PHI = range(5)
N_S = 5
# columns of log_sig
G_U_CMD, G_U_SAT, G_U_EFF, G_Y_DELTA, G_Y_PHI = range(5)
N_G = 5


@njit(cache=True, inline="always")
def _quant(v, res):
    if res > 0.0:
        return res * np.floor(v / res + 0.5)
    return v


@njit(cache=True, inline="always")
def _row(t, ts, n):
    """Index of the sample that holds at time t (clamped to the table)."""
    j = int(np.floor(t / ts + 1e-7))
    if j < 0:
        return 0
    if j >= n:
        return n - 1
    return j


@njit(cache=True, inline="always")
def _measure(X, lf, now):
    """What the encoders read: (delta, phi) true + offset + held noise, quantised (absolute) [rad]."""
    q = lf[F_QRES]
    return (_quant(X[2] - X[0] + lf[F_OFFSET_DELTA] + now[S_N_DELTA], q),
            _quant(X[0] + lf[F_OFFSET_PHI] + now[S_N_PHI], q))


@njit(cache=True, inline="always")
def _delayed(t, li, lf, hist, last, u_sat, u_del):
    """The input at the plant after the dead time lf[F_DELAY] (none: u_sat itself)."""
    tau = lf[F_DELAY]
    if tau <= 0.0:
        return u_sat
    if li[I_MODE] == MODE_OPEN:
        return u_del                  # looked up once per step from the known input
    s = t - tau
    if s < 0.0:
        return 0.0                    # at rest before the experiment began
    if last < 0:
        return u_sat
    js = s / lf[F_H]
    j = int(np.floor(js + 1e-9))
    if j >= last:
        return hist[last]
    if li[I_HIST_INTERP]:
        fr = js - j
        return (1.0 - fr) * hist[j] + fr * hist[j + 1]
    return hist[j]


@njit(cache=True)
def _stage(t, X, prm, li, lf, ctrl, chain, y0, now, u_hold, u_del, hist, last, dX, sig):
    """One evaluation of the closed-loop right-hand side dX = f(t, X); sig = (u_cmd, u_sat, u_eff,
    delta and phi as measured, absolute).

    ``now``: the sampled signals' row at this step (constant over it: every sample time is a whole
    number of steps); ``u_del``: the delayed open-loop input, taken at the middle of the step (a jump
    of the delayed input falls on the nearest step boundary); ``hist[:last + 1]``: the known input
    history (``last = -1``: none yet).
    """
    nm, nk, na, mode = li[I_NM], li[I_NK], li[I_NA], li[I_MODE]
    Ak, Bk, Ck, Dk = ctrl
    Aa, Ba, Ca = chain
    ym0, ym1 = _measure(X, lf, now)
    e0, e1 = ym0 - y0[0], ym1 - y0[1]   # the controller's input y
    # controller
    if mode == MODE_OPEN:
        u_cmd = now[S_U]
    elif mode == MODE_CONT:
        u_cmd = Dk[0, 0] * e0 + Dk[0, 1] * e1
        for i in range(nk):
            u_cmd += Ck[0, i] * X[nm + i]
        u_cmd += now[S_D]
        for i in range(nk):
            acc = Bk[i, 0] * e0 + Bk[i, 1] * e1
            for j in range(nk):
                acc += Ak[i, j] * X[nm + j]
            dX[nm + i] = acc
    else:
        u_cmd = u_hold + now[S_D]
        for i in range(nk):
            dX[nm + i] = 0.0          # a discrete controller's state jumps between steps
    u_sat = min(max(u_cmd, -lf[F_U_MAX]), lf[F_U_MAX])
    u_in = _delayed(t, li, lf, hist, last, u_sat, u_del)
    # actuator chain (linear, after the limit)
    off = nm + nk
    u_eff = lf[F_DA] * u_in
    for i in range(na):
        u_eff += Ca[0, i] * X[off + i]
    for i in range(na):
        acc = Ba[i, 0] * u_in
        for j in range(na):
            acc += Aa[i, j] * X[off + j]
        dX[off + i] = acc
    # mechanics: motor torque k u_eff about D1, the known torque u2 at D2
    deriv(X, prm[P_K] * u_eff, now[S_U2], prm, dX)
    sig[G_U_CMD] = u_cmd
    sig[G_U_SAT] = u_sat
    sig[G_U_EFF] = u_eff
    sig[G_Y_DELTA] = ym0
    sig[G_Y_PHI] = ym1


@njit(cache=True)
def _discrete_update(X, li, lf, ctrl, y0, now, xk_new):
    """x[k+1] = Ak x[k] + Bk y[k] in place; returns u[k] = Ck x[k] + Dk y[k]."""
    nm, nk = li[I_NM], li[I_NK]
    Ak, Bk, Ck, Dk = ctrl
    ym0, ym1 = _measure(X, lf, now)
    e0, e1 = ym0 - y0[0], ym1 - y0[1]
    u = Dk[0, 0] * e0 + Dk[0, 1] * e1
    for i in range(nk):
        u += Ck[0, i] * X[nm + i]
    for i in range(nk):
        acc = Bk[i, 0] * e0 + Bk[i, 1] * e1
        for j in range(nk):
            acc += Ak[i, j] * X[nm + j]
        xk_new[i] = acc
    for i in range(nk):
        X[nm + i] = xk_new[i]
    return u


@njit(cache=True)
def run(X, prm, li, lf, ctrl, chain, y0, signals, hist, log_t, log_x, log_sig):
    """Advance X (in place) li[I_NSTEPS] steps of RK4; log every li[I_LOG_EVERY] steps (before the step).

    ``hist`` must hold the saturated input at every step from the start of the run (``li[I_HIST_POS]``
    is the index of the current step). Returns (number of log rows written, aborted flag).
    For a discrete controller (mode 2) the controller state update runs every ``li[I_K_EVERY]`` steps.
    """
    n = X.shape[0]
    nm, mode, hist_pos = li[I_NM], li[I_MODE], li[I_HIST_POS]
    h, t0, ts, abort = lf[F_H], lf[F_T0], lf[F_TS], lf[F_ABORT]
    n_rows = signals.shape[0]
    k1 = np.zeros(n)
    k2 = np.zeros(n)
    k3 = np.zeros(n)
    k4 = np.zeros(n)
    Xs = np.zeros(n)
    sig = np.zeros(N_G)
    sig_tmp = np.zeros(N_G)
    xk_new = np.zeros(li[I_NK])
    now = np.zeros(N_S)
    u_hold = 0.0
    rows = 0
    aborted = False
    for step in range(li[I_NSTEPS]):
        t = t0 + step * h
        j = _row(t, ts, n_rows)
        for c in range(N_S):
            now[c] = signals[j, c]
        if mode != MODE_OPEN:
            now[S_U] = 0.0
        u_del = 0.0
        if mode == MODE_OPEN and lf[F_DELAY] > 0.0:
            s = t + 0.5 * h - lf[F_DELAY]
            u_del = 0.0 if s < -1e-12 else signals[_row(s, ts, n_rows), S_U]
            u_del = min(max(u_del, -lf[F_U_MAX]), lf[F_U_MAX])
        if mode == MODE_DISC and (step % li[I_K_EVERY]) == 0:
            u_hold = _discrete_update(X, li, lf, ctrl, y0, now, xk_new)
        _stage(t, X, prm, li, lf, ctrl, chain, y0, now, u_hold, u_del, hist, hist_pos + step - 1,
               k1, sig)
        hist[hist_pos + step] = sig[G_U_SAT]
        if step % li[I_LOG_EVERY] == 0:
            log_t[rows] = t
            for i in range(nm):
                log_x[rows, i] = X[i]
            for i in range(N_G):
                log_sig[rows, i] = sig[i]
            rows += 1
        if abort > 0.0 and abs(X[0] - np.pi) > abort:
            aborted = True
            break
        last = hist_pos + step
        for i in range(n):
            Xs[i] = X[i] + 0.5 * h * k1[i]
        _stage(t + 0.5 * h, Xs, prm, li, lf, ctrl, chain, y0, now, u_hold, u_del, hist, last, k2,
               sig_tmp)
        for i in range(n):
            Xs[i] = X[i] + 0.5 * h * k2[i]
        _stage(t + 0.5 * h, Xs, prm, li, lf, ctrl, chain, y0, now, u_hold, u_del, hist, last, k3,
               sig_tmp)
        for i in range(n):
            Xs[i] = X[i] + h * k3[i]
        _stage(t + h, Xs, prm, li, lf, ctrl, chain, y0, now, u_hold, u_del, hist, last, k4, sig_tmp)
        for i in range(n):
            X[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return rows, aborted
