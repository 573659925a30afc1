"""The compiled fixed-step kernel behind :mod:`pendcon_course.simulate` (numba, classic RK4).

Why a fixed-step RK4 on the whole loop works here: the stiffness of this system (the IdHFDyn poles at
2600 rad/s, the PWM pole at 2857 rad/s, fast controller poles) is all in *linear* blocks whose
eigenvalues are known before the run, so the step h is chosen from their spectral radius
(|h lambda| <= 1, well inside RK4's stability region |h lambda| < 2.78) and from the sample times (every
sample time is a whole number of steps, so zero-order-hold inputs jump only at step boundaries and
RK4 keeps its order). The mechanics are slow and smooth (Coulomb friction is regularised, see
:mod:`pendcon_course.mechanics`). Accuracy is verified against ``solve_ivp`` (Radau, rtol 1e-10) in
``tests/test_simulate.py``.

State layout: ``X = (phi, phi_dot, psi, psi_dot[, z, z_dot], x_controller, x_actuator)``.
Sign conventions: the paper's (``pendcon_course.mechanics``); u = K y with y = (delta, phi) - y0.
"""
from __future__ import annotations

import numpy as np
from numba import njit

# prm layout (all SI): see _pack_params in simulate.py
P_J1, P_J2, P_B, P_A1, P_A2, P_M0L0, P_M0, P_C, P_RPC, P_RPV, P_RSC, P_RSV, P_VEPS, P_K, P_KI = range(15)
N_PRM = 15

MODE_OPEN, MODE_CONT, MODE_DISC = 0, 1, 2


@njit(cache=True, inline="always")
def mech_deriv(x, tau, prm, spring, fric, out):
    """Mechanics: writes dx/dt of (phi, phid, psi, psid[, z, zd]) into out[0:nm]."""
    phi, phid, psi, psid = x[0], x[1], x[2], x[3]
    dl = psi - phi
    cd, sd = np.cos(dl), np.sin(dl)
    b = prm[P_B]
    if fric:
        f1 = prm[P_RPC] * np.tanh(phid / prm[P_VEPS]) + prm[P_RPV] * phid
        dd = psid - phid
        f2 = prm[P_RSC] * np.tanh(dd / prm[P_VEPS]) + prm[P_RSV] * dd
    else:
        f1 = 0.0
        f2 = 0.0
    f_psi = -b * sd * phid * phid - prm[P_A2] * np.sin(psi) - f2
    f_phi = b * sd * psid * psid - prm[P_A1] * np.sin(phi) + tau - (f1 - f2)
    j1 = prm[P_J1]
    j2 = prm[P_J2]
    if spring:
        z, zd = x[4], x[5]
        cphi = np.cos(phi)
        m0l0 = prm[P_M0L0]
        m0 = prm[P_M0]
        f_z = -m0l0 * np.sin(phi) * phid * phid - prm[P_C] * z
        # eliminate z'' with the third row: m0 z'' = f_z + m0 L0 cos(phi) phi''
        j1e = j1 - m0l0 * m0l0 * cphi * cphi / m0
        f_phi = f_phi + m0l0 * cphi * f_z / m0
    else:
        j1e = j1
    det = j2 * j1e - b * b * cd * cd
    psidd = (j1e * f_psi - b * cd * f_phi) / det
    phidd = (j2 * f_phi - b * cd * f_psi) / det
    out[0] = phid
    out[1] = phidd
    out[2] = psid
    out[3] = psidd
    if spring:
        out[4] = zd
        out[5] = (f_z + prm[P_M0L0] * np.cos(phi) * phidd) / prm[P_M0]


@njit(cache=True, inline="always")
def _quant(v, res):
    if res > 0.0:
        return res * np.floor(v / res + 0.5)
    return v


@njit(cache=True, inline="always")
def _noise_at(t, noise, noise_dt):
    """The jitter held over the sample that contains t (zeros without noise)."""
    if noise.shape[0] == 0:
        return 0.0, 0.0
    j = int(np.floor(t / noise_dt + 1e-7))
    if j >= noise.shape[0]:
        j = noise.shape[0] - 1
    return noise[j, 0], noise[j, 1]


@njit(cache=True, inline="always")
def _measure(X, qres, n0, n1, y0):
    """What the encoders give the controller: (delta, phi) plus held jitter, quantised, minus y0."""
    return _quant(X[2] - X[0] + n0, qres) - y0[0], _quant(X[0] + n1, qres) - y0[1]


@njit(cache=True, inline="always")
def _lookup(arr, dt, t):
    """Zero-order hold lookup of a sampled signal; before t = 0 the signal is 0, after its end it holds."""
    if t < -1e-12:
        return 0.0
    j = int(np.floor(t / dt + 1e-7))
    if j >= arr.shape[0]:
        j = arr.shape[0] - 1
    return arr[j]


@njit(cache=True)
def _stage(t, X, nm, nk, na, prm, spring, fric, mode, Ak, Bk, Ck, Dk, u_hold, y0, Aa, Ba, Ca, Da,
           u_del, u_now, d_now, u_max, tau_delay, hist, last, h, hist_interp, qres, n0, n1,
           dX, sig):
    """One evaluation of the closed-loop right-hand side; sig = (u_cmd, u_sat, u_eff, y_meas0, y_meas1).

    ``u_now``, ``d_now``, ``n0``, ``n1``: the open-loop input, disturbance and jitter, constant over
    the step (every sample time is a whole number of steps); ``u_del``: the delayed open-loop input,
    taken at the middle of the step (a jump of the delayed input falls on the nearest step boundary). ``hist[:last + 1]`` is the known input
    history (``last = -1``: none yet).
    """
    # measurements (encoder reading: quantised, plus held noise)
    ym0, ym1 = _measure(X, qres, n0, n1, y0)
    # controller
    if mode == MODE_OPEN:
        u_cmd = u_now
    elif mode == MODE_CONT:
        u_cmd = Dk[0, 0] * ym0 + Dk[0, 1] * ym1
        for i in range(nk):
            u_cmd += Ck[0, i] * X[nm + i]
        u_cmd += d_now
    else:
        u_cmd = u_hold + d_now
    u_sat = min(max(u_cmd, -u_max), u_max)
    # dead time at the plant input
    if tau_delay > 0.0:
        s = t - tau_delay
        if mode == MODE_OPEN:
            u_in = u_del
        elif s < 0.0:
            u_in = 0.0  # at rest before the experiment began
        elif last < 0:
            u_in = u_sat
        else:
            js = s / h
            j = int(np.floor(js + 1e-9))
            if j >= last:
                u_in = hist[last]
            elif hist_interp:
                fr = js - j
                u_in = (1.0 - fr) * hist[j] + fr * hist[j + 1]
            else:
                u_in = hist[j]
    else:
        u_in = u_sat
    # actuator chain
    u_eff = Da * u_in
    off = nm + nk
    for i in range(na):
        u_eff += Ca[i] * X[off + i]
    for i in range(na):
        acc = Ba[i] * u_in
        for j in range(na):
            acc += Aa[i, j] * X[off + j]
        dX[off + i] = acc
    # controller states
    if mode == MODE_CONT:
        for i in range(nk):
            acc = Bk[i, 0] * ym0 + Bk[i, 1] * ym1
            for j in range(nk):
                acc += Ak[i, j] * X[nm + j]
            dX[nm + i] = acc
    else:
        for i in range(nk):
            dX[nm + i] = 0.0
    mech_deriv(X, prm[P_K] * u_eff, prm, spring, fric, dX)
    sig[0] = u_cmd
    sig[1] = u_sat
    sig[2] = u_eff
    sig[3] = ym0
    sig[4] = ym1


@njit(cache=True)
def run(X, t0, n_steps, h, log_every, nm, nk, na, prm, spring, fric, mode, Ak, Bk, Ck, Dk, k_every,
        y0, Aa, Ba, Ca, Da, u_open, u_dt, d_arr, d_dt, u_max, tau_delay, hist, hist_pos, hist_interp,
        qres, noise, noise_dt, abort_angle, log_t, log_x, log_sig):
    """Advance X (in place) n_steps of RK4; log every ``log_every`` steps (before the step).

    ``hist`` must hold the saturated input at every step from the start of the run (``hist_pos`` is the
    index of the current step). Returns (number of log rows written, u_hold, aborted flag).
    For a discrete controller (mode 2) the controller state update runs every ``k_every`` steps:
    x[k+1] = Ak x[k] + Bk y[k], u[k] = Ck x[k] + Dk y[k].
    """
    n = X.shape[0]
    k1 = np.zeros(n)
    k2 = np.zeros(n)
    k3 = np.zeros(n)
    k4 = np.zeros(n)
    Xs = np.zeros(n)
    sig = np.zeros(5)
    sig_tmp = np.zeros(5)
    xk_new = np.zeros(nk)
    u_hold = 0.0
    rows = 0
    aborted = False
    for step in range(n_steps):
        t = t0 + step * h
        n0, n1 = _noise_at(t, noise, noise_dt)
        u_now = _lookup(u_open, u_dt, t) if mode == MODE_OPEN else 0.0
        u_del = 0.0
        if mode == MODE_OPEN and tau_delay > 0.0:
            u_del = min(max(_lookup(u_open, u_dt, t + 0.5 * h - tau_delay), -u_max), u_max)
        d_now = _lookup(d_arr, d_dt, t)
        if mode == MODE_DISC and (step % k_every) == 0:
            ym0, ym1 = _measure(X, qres, n0, n1, y0)
            u_hold = Dk[0, 0] * ym0 + Dk[0, 1] * ym1
            for i in range(nk):
                u_hold += Ck[0, i] * X[nm + i]
            for i in range(nk):
                acc = Bk[i, 0] * ym0 + Bk[i, 1] * ym1
                for j in range(nk):
                    acc += Ak[i, j] * X[nm + j]
                xk_new[i] = acc
            for i in range(nk):
                X[nm + i] = xk_new[i]
        _stage(t, X, nm, nk, na, prm, spring, fric, mode, Ak, Bk, Ck, Dk, u_hold, y0, Aa, Ba, Ca, Da,
               u_del, u_now, d_now, u_max, tau_delay, hist, hist_pos + step - 1, h,
               hist_interp, qres, n0, n1, k1, sig)
        hist[hist_pos + step] = sig[1]
        if step % log_every == 0:
            log_t[rows] = t
            for i in range(nm):
                log_x[rows, i] = X[i]
            for i in range(5):
                log_sig[rows, i] = sig[i]
            rows += 1
        if abort_angle > 0.0 and abs(X[0] - np.pi) > abort_angle:
            aborted = True
            break
        last = hist_pos + step
        for i in range(n):
            Xs[i] = X[i] + 0.5 * h * k1[i]
        _stage(t + 0.5 * h, Xs, nm, nk, na, prm, spring, fric, mode, Ak, Bk, Ck, Dk, u_hold, y0, Aa,
               Ba, Ca, Da, u_del, u_now, d_now, u_max, tau_delay, hist, last, h, hist_interp,
               qres, n0, n1, k2, sig_tmp)
        for i in range(n):
            Xs[i] = X[i] + 0.5 * h * k2[i]
        _stage(t + 0.5 * h, Xs, nm, nk, na, prm, spring, fric, mode, Ak, Bk, Ck, Dk, u_hold, y0, Aa,
               Ba, Ca, Da, u_del, u_now, d_now, u_max, tau_delay, hist, last, h, hist_interp,
               qres, n0, n1, k3, sig_tmp)
        for i in range(n):
            Xs[i] = X[i] + h * k3[i]
        _stage(t + h, Xs, nm, nk, na, prm, spring, fric, mode, Ak, Bk, Ck, Dk, u_hold, y0, Aa, Ba,
               Ca, Da, u_del, u_now, d_now, u_max, tau_delay, hist, last, h, hist_interp, qres,
               n0, n1, k4, sig_tmp)
        for i in range(n):
            X[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return rows, u_hold, aborted
