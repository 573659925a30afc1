"""The global linear least-squares fit of the base parameters on the inverse dynamics.

Every training sample of every record gives two equations (:mod:`.regressor`), with the angles
smoothed and differentiated by the zero-phase filter of :mod:`.differentiate` and the known torques
passed through the same filter. Closed-loop records are fine here: the regressor is built from the
measured motion, not simulated. The two equations are weighted by the inverse of their residual
standard deviation (a second pass after an unweighted one), and the encoder offsets are found through
the split gravity columns; the Coriolis and cos(delta) terms then use the offset found, and the fit is
repeated (:data:`PASSES` times).

This is the *starting point* of the output-error refinement (:mod:`.shooting`): the errors of the
differentiated accelerations make its estimate slightly biased and its textbook covariance
(returned for information) too optimistic, so the reported intervals come from the refinement.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import BASE
from .differentiate import smooth, smooth_derivatives, window_samples
from .records import segments
from .regressor import COLUMNS, regressor

__all__ = ["LinearFit", "fit", "PASSES"]

PASSES = 3
"""Passes of the fit (offset estimate fed back into the Coriolis and M12 terms)."""


@dataclass
class LinearFit:
    """Result: ``base`` (every name of :data:`.base.BASE`), ``cov`` over ``active`` (the fitted
    regressor columns), residual standard deviations of the two equations [N m]."""

    base: dict
    active: tuple
    cov: np.ndarray
    sigma: tuple
    n_rows: int


def _record_rows(rec, offsets, train_only=True):
    w = window_samples(rec.sample_time)
    phi, phid, phidd = smooth_derivatives(rec.phi_m, rec.sample_time)
    psi, psid, psidd = smooth_derivatives(rec.phi_m + rec.delta_m, rec.sample_time)
    ts, T = rec.sample_time, rec.T_pwm
    # mean actuator output over each sample, then centred on the sample instants
    frac = 0.0 if T <= 0 else T / ts * (1.0 - np.exp(-ts / T))
    uavg = rec.u_sat + (rec.u_eff0 - rec.u_sat) * frac
    ucen = 0.5 * (np.concatenate([uavg[:1], uavg[:-1]]) + uavg)
    u2cen = 0.5 * (np.concatenate([rec.u2[:1], rec.u2[:-1]]) + rec.u2)
    u_f, u2_f = smooth(ucen, ts), smooth(u2cen, ts)
    mask = np.zeros(len(rec), bool)
    starts, n, held = segments(rec, margin=w)
    for s, h in zip(starts, held):
        if not (h and train_only):
            mask[s:s + n] = True
    Y, rhs = regressor(phi[mask], phid[mask], phidd[mask], (psi - phi)[mask], psid[mask], psidd[mask],
                       u_f[mask], u2_f[mask], offsets)
    return Y, rhs


def fit(records, fixed: dict, drop: tuple = (), offsets0=(0.0, 0.0)) -> LinearFit:
    """Fit the base parameters to ``records`` (:class:`.records.CalRecord`).

    ``fixed``: regressor columns held at a known value (``{"k": 1.0}`` on a torque rig, START's k on
    a voltage rig without u2): they move to the right-hand side and fix the scale. ``drop``: columns
    known to be zero (M12c when START's gear2 makes it so).
    """
    active = tuple(c for c in COLUMNS if c not in fixed and c not in drop)
    idx = [COLUMNS.index(c) for c in active]
    offsets = tuple(offsets0)
    for _ in range(PASSES):
        Ys, rs = [], []
        for rec in records:
            Y, rhs = _record_rows(rec, offsets)
            for c, v in fixed.items():
                rhs = rhs - Y[:, COLUMNS.index(c)] * v
            Ys.append(Y)
            rs.append(rhs)
        n_eq = [y.shape[0] // 2 for y in Ys]
        Y = np.vstack([y[:, idx] for y in Ys])
        r = np.concatenate(rs)
        eq = np.concatenate([np.r_[np.zeros(m), np.ones(m)] for m in n_eq]).astype(int)
        wts = np.ones(r.size)
        for _pass in range(2):
            sw = np.sqrt(wts)
            col = np.linalg.norm(Y * sw[:, None], axis=0)
            col[col == 0] = 1.0
            A = Y * sw[:, None] / col
            theta = np.linalg.solve(A.T @ A + 1e-12 * np.eye(A.shape[1]), A.T @ (r * sw)) / col
            res = r - Y @ theta
            sig = np.array([np.std(res[eq == e]) for e in (0, 1)])
            sig[sig == 0] = 1e-12
            wts = 1.0 / sig[eq] ** 2
        vals = dict(zip(active, theta))
        a1c, a1s = vals.get("a1c", 0.0), vals.get("a1s", 0.0)
        a2c, a2s = vals.get("a2c", 0.0), vals.get("a2s", 0.0)
        o1 = float(np.arctan2(a1s, a1c))
        o2 = float(np.arctan2(a2s, a2c)) - o1
        offsets = (o1, o2)
    A = Y * np.sqrt(wts)[:, None]
    cov = np.linalg.pinv(A.T @ A)
    base = {name: 0.0 for name in BASE}
    for c, v in list(fixed.items()) + list(vals.items()):
        if c in base:
            base[c] = float(v)
    base["a1"], base["a2"] = float(np.hypot(a1c, a1s)), float(np.hypot(a2c, a2s))
    base["offset_phi"], base["offset_delta"] = offsets
    return LinearFit(base, active, cov, (float(sig[0]), float(sig[1])), int(r.size))
