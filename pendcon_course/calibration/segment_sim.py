"""Short open-loop simulations of many record segments at once in the base parameters (numba, RK4).

The mechanics of :mod:`.base` written with the base parameters ``th = (M11, M22, b, M12c, a1, a2,
r_phi_c, r_phi_v, r_psi_c, r_psi_v, k)``; state ``(phi, phi_dot, psi, psi_dot)`` (absolute angles from
hanging, the paper's convention). The input within each sample is the exact actuator output of
:mod:`.records` (u_eff decays from its value at the sample instant towards the held u_sat with the PWM
time constant), u2 is held over the sample. Classic RK4 with ``substeps`` steps per sample: the
mechanics are slow and smooth (Coulomb friction regularised by tanh(v / V_EPS), V_EPS = 1e-2 rad/s, as
in :mod:`pendcon_course.mechanics`).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..mechanics import V_EPS

__all__ = ["N_TH", "simulate_segments", "substeps_for"]

N_TH = 11
"""Mechanical base parameters in ``th`` (the offsets act on the outputs only)."""

H_MAX = 6.25e-4
"""Largest RK4 step [s]."""


def substeps_for(sample_time: float) -> int:
    """RK4 steps per sample: the step is at most :data:`H_MAX`."""
    return max(1, int(np.ceil(sample_time / H_MAX - 1e-9)))


@njit(cache=True, inline="always")
def _deriv(phi, phid, psi, psid, ue, u2, th, veps):
    d = psi - phi
    cd, sd = np.cos(d), np.sin(d)
    m11, m22, b, m12c, a1, a2 = th[0], th[1], th[2], th[3], th[4], th[5]
    m12 = b * cd + m12c
    dd = psid - phid
    f1 = th[6] * np.tanh(phid / veps) + th[7] * phid
    f2 = th[8] * np.tanh(dd / veps) + th[9] * dd
    r1 = th[10] * ue - f1 + f2 - u2 + b * sd * psid * psid - a1 * np.sin(phi)
    r2 = u2 - f2 - b * sd * phid * phid - a2 * np.sin(psi)
    det = m11 * m22 - m12 * m12
    return (m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det


@njit(cache=True)
def _run(th, x0, starts, n_samp, ts, tpwm, sub, u_sat, ue0, u2, veps, out):
    n_s = starts.shape[0]
    for s in range(n_s):
        phi, phid, psi, psid = x0[s, 0], x0[s, 1], x0[s, 2], x0[s, 3]
        h = ts[s] / sub[s]
        for j in range(n_samp[s]):
            out[s, j, 0] = phi
            out[s, j, 1] = psi - phi
            if j == n_samp[s] - 1:
                break
            k = starts[s] + j
            us, u0, v2 = u_sat[k], ue0[k], u2[k]
            for i in range(sub[s]):
                t0 = i * h
                if tpwm[s] > 0:
                    ua = us + (u0 - us) * np.exp(-t0 / tpwm[s])
                    ub = us + (u0 - us) * np.exp(-(t0 + 0.5 * h) / tpwm[s])
                    uc = us + (u0 - us) * np.exp(-(t0 + h) / tpwm[s])
                else:
                    ua = us
                    ub = us
                    uc = us
                a1, b1 = _deriv(phi, phid, psi, psid, ua, v2, th, veps)
                p2, pd2, s2, sd2 = phi + 0.5 * h * phid, phid + 0.5 * h * a1, psi + 0.5 * h * psid, \
                    psid + 0.5 * h * b1
                a2, b2 = _deriv(p2, pd2, s2, sd2, ub, v2, th, veps)
                p3, pd3, s3, sd3 = phi + 0.5 * h * pd2, phid + 0.5 * h * a2, psi + 0.5 * h * sd2, \
                    psid + 0.5 * h * b2
                a3, b3 = _deriv(p3, pd3, s3, sd3, ub, v2, th, veps)
                p4, pd4, s4, sd4 = phi + h * pd3, phid + h * a3, psi + h * sd3, psid + h * b3
                a4, b4 = _deriv(p4, pd4, s4, sd4, uc, v2, th, veps)
                phi += h / 6.0 * (phid + 2 * pd2 + 2 * pd3 + pd4)
                psi += h / 6.0 * (psid + 2 * sd2 + 2 * sd3 + sd4)
                phid += h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
                psid += h / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4)
    return out


def simulate_segments(th, x0, seg, u_sat=None, ue0=None, u2=None) -> np.ndarray:
    """(phi, delta) [rad] of every segment, shape (n_segments, n_max, 2) (true angles, no offsets).

    ``seg`` is a :class:`.shooting.Segments` (global sample indices, lengths, sample times, PWM time
    constants and the concatenated inputs of all records); ``u_sat``, ``ue0``, ``u2`` replace its
    inputs when given.
    """
    u_sat = seg.u_sat if u_sat is None else u_sat
    ue0 = seg.ue0 if ue0 is None else ue0
    u2 = seg.u2 if u2 is None else u2
    out = np.zeros((seg.starts.size, seg.y.shape[1], 2))
    return _run(np.ascontiguousarray(th, dtype=float), np.ascontiguousarray(x0, dtype=float),
                seg.starts, seg.n_samp, seg.ts, seg.tpwm, seg.sub, u_sat, ue0, u2,
                V_EPS, out)
