"""The base-parameter regressor: the inverse dynamics written as Y(q, q', q'') theta = known torques.

Rows come in pairs per sample: the phi equation and the psi equation of :mod:`.base` (angles absolute,
from hanging; delta = psi - phi). Columns are :data:`.base.BASE` without the offsets, except that the
gravity terms are split so the encoder offsets stay linear: with measured = true + offset,
``a1 sin(phi) = a1 cos(o1) sin(phi_m) - a1 sin(o1) cos(phi_m)``; the columns ``a1c, a1s`` (and
``a2c, a2s`` for psi, offset o1 + o2) carry them and :func:`.linear_fit.fit` turns them back into
(a1, offset_phi), (a2, offset_delta).

Coulomb friction uses the course's regularised sign, tanh(v / V_EPS) (:mod:`pendcon_course.mechanics`).
"""
from __future__ import annotations

import numpy as np

from ..mechanics import V_EPS

__all__ = ["COLUMNS", "regressor"]

COLUMNS = ("M11", "M22", "b", "M12c", "a1c", "a1s", "a2c", "a2s", "r_phi_c", "r_phi_v", "r_psi_c",
           "r_psi_v", "k")
"""Regressor columns; ``a1c = a1 cos(offset_phi)``, ``a1s = a1 sin(offset_phi)``, ``a2c, a2s`` the same
with a2 and offset_phi + offset_delta."""


def regressor(phi_m, phid, phidd, delta_m, psid, psidd, u_eff, u2, offsets=(0.0, 0.0)):
    """Y (2N x 13) and the known torques (2N,) of N samples; rows 0..N-1 phi, N..2N-1 psi.

    Parameters
    ----------
    phi_m, delta_m : measured angles [rad] (true + offset); the Coriolis and M12 terms use
        ``delta_m - offsets[1]`` (the current offset estimate).
    phid, phidd, psid, psidd : rates [rad/s] and accelerations [rad/s^2] of phi and psi.
    u_eff : the torque-producing input [V] (the k column), or torque [N m] on a torque rig (then the
        caller moves it to the right-hand side).
    u2 : known torque at D2 [N m] (acts on delta, reaction on link 1).
    """
    n = np.size(phi_m)
    delta = np.asarray(delta_m) - offsets[1]
    psi_m = np.asarray(phi_m) + np.asarray(delta_m)
    cd, sd = np.cos(delta), np.sin(delta)
    dd = psid - phid
    Y = np.zeros((2 * n, len(COLUMNS)))
    top, bot = Y[:n], Y[n:]
    top[:, 0] = phidd
    top[:, 2] = cd * psidd - sd * psid ** 2
    top[:, 3] = psidd
    top[:, 4] = np.sin(phi_m)
    top[:, 5] = -np.cos(phi_m)
    top[:, 8] = np.tanh(phid / V_EPS)
    top[:, 9] = phid
    top[:, 10] = -np.tanh(dd / V_EPS)
    top[:, 11] = -dd
    top[:, 12] = -np.asarray(u_eff)
    bot[:, 1] = psidd
    bot[:, 2] = cd * phidd + sd * phid ** 2
    bot[:, 3] = phidd
    bot[:, 6] = np.sin(psi_m)
    bot[:, 7] = -np.cos(psi_m)
    bot[:, 10] = np.tanh(dd / V_EPS)
    bot[:, 11] = dd
    rhs = np.concatenate([-np.asarray(u2, dtype=float) * np.ones(n), np.asarray(u2, dtype=float) * np.ones(n)])
    return Y, rhs
