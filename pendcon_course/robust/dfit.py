"""Fitting D-scales d(omega) > 0 by stable, minimum-phase transfer functions (the D step of D-K).

d_hat(s) = c * prod_k (s + z_k)/(s + p_k) with z_k, p_k > 0 (real, in the open left half-plane), so
d_hat and 1/d_hat are both stable: that is what lets D-K iteration put d_hat on one side of the plant
and 1/d_hat on the other. The fit minimises the *weighted* error of log|d_hat(j omega)| - log d(omega)
(scipy's least_squares over log z_k, log p_k, log c); the weight emphasises the frequencies where mu is
close to its peak, because only there does a misfit cost anything (elsewhere the mu bound has slack).
:func:`fit_dscale` tries orders 0..max_order and keeps the lowest one whose weighted rms log-error is
within ``tol`` of the best.
"""
from __future__ import annotations

import control as ct
import numpy as np
from scipy.optimize import least_squares

__all__ = ["fit_dscale", "peak_weights"]


def peak_weights(mu, floor: float = 0.02, power: float = 4.0) -> np.ndarray:
    """Fit weights (mu / max mu)^power, at least ``floor``: large near the mu peak."""
    mu = np.asarray(mu, dtype=float)
    return np.maximum((mu / np.max(mu)) ** power, floor)


def _logmag(theta, lw, n):
    lc = theta[0]
    z, p = np.exp(theta[1:1 + n]), np.exp(theta[1 + n:1 + 2 * n])
    w = np.exp(lw)[:, None]
    return lc + 0.5 * np.sum(np.log(w ** 2 + z[None] ** 2) - np.log(w ** 2 + p[None] ** 2), axis=1)


def _jac(theta, lw, n, sw):
    z, p = np.exp(theta[1:1 + n]), np.exp(theta[1 + n:1 + 2 * n])
    w2 = np.exp(2 * lw)[:, None]
    J = np.empty((lw.size, 1 + 2 * n))
    J[:, 0] = 1.0
    J[:, 1:1 + n] = z[None] ** 2 / (w2 + z[None] ** 2)
    J[:, 1 + n:] = -p[None] ** 2 / (w2 + p[None] ** 2)
    return sw[:, None] * J


def _fit_order(lw, ld, wt, n, wmin, wmax, prev=None, warm=None):
    sw = np.sqrt(wt)
    best = None
    c0 = np.sum(wt * ld) / np.sum(wt)
    inits = []
    if warm is not None and len(warm) == 1 + 2 * n:
        inits.append(np.asarray(warm, dtype=float))   # last D-K iteration's fit: usually enough
    elif n == 0:
        inits.append(np.array([c0]))
    else:
        grid = np.linspace(np.log(wmin), np.log(wmax), n + 2)[1:-1]
        inits.append(np.concatenate([[c0], grid + 0.5, grid - 0.5]))
        if prev is not None:   # warm start: the previous order plus a new pole-zero pair
            m = n - 1
            new = lw[int(np.argmax(np.abs(sw * (_logmag(prev, lw, m) - ld))))]
            inits.append(np.concatenate([[prev[0]], prev[1:1 + m], [new + 0.3], prev[1 + m:],
                                         [new - 0.3]]))
    lo = np.concatenate([[-np.inf], np.full(2 * n, np.log(wmin))])
    hi = np.concatenate([[np.inf], np.full(2 * n, np.log(wmax))])
    for th0 in inits:
        th0 = np.clip(th0, lo + 1e-9, hi - 1e-9)
        r = least_squares(lambda th: sw * (_logmag(th, lw, n) - ld), th0,
                          jac=lambda th: _jac(th, lw, n, sw), bounds=(lo, hi), method="trf",
                          max_nfev=40 * (n + 1), xtol=1e-6, ftol=1e-6)
        err = float(np.sqrt(np.sum(r.fun ** 2) / np.sum(wt)))
        if best is None or err < best[1]:
            best = (r.x, err)
    return best


def fit_dscale(omega, d, weights=None, max_order: int = 4, tol: float = 0.01,
               spread: float = 100.0, warm=None):
    """Fit d(omega) > 0 (omega in rad/s) by a stable minimum-phase SISO d_hat(s).

    ``warm``: the ``thetas`` of a previous call (e.g. the last D-K iteration), used as the starting
    points of the same orders.

    Returns
    -------
    (d_hat as control.StateSpace, order, weighted rms error of log|d_hat| - log d, thetas), thetas
    being the fitted parameters of every order (log c, log zeros, log poles).
    """
    omega, d = np.asarray(omega, dtype=float), np.asarray(d, dtype=float)
    if omega.shape != d.shape or omega.size < 2:
        raise ValueError("fit_dscale: omega and d must be equal-length arrays (>= 2 points)")
    if not (np.all(d > 0) and np.all(np.isfinite(d)) and np.all(omega > 0)):
        raise ValueError("fit_dscale: needs positive finite d and omega")
    wt = np.ones_like(d) if weights is None else np.asarray(weights, dtype=float)
    # far from the mu peak the optimal d is arbitrary (any d leaves slack there): keep the data within
    # a factor ``spread`` of its value where the weight is largest, so the fit stays well conditioned
    dpk = d[int(np.argmax(wt))]
    d = np.clip(d, dpk / spread, dpk * spread)
    lw, ld = np.log(omega), np.log(d)
    fits = []
    for n in range(max_order + 1):
        fits.append(_fit_order(lw, ld, wt, n, omega[0], omega[-1], fits[-1][0] if fits else None,
                               None if warm is None or n >= len(warm) else warm[n]))
    errs = np.array([f[1] for f in fits])
    n = int(np.nonzero(errs <= errs.min() + tol)[0][0])
    th = fits[n][0]
    c, z, p = np.exp(th[0]), np.exp(th[1:1 + n]), np.exp(th[1 + n:1 + 2 * n])
    num, den = np.array([c]), np.array([1.0])
    for zk, pk in zip(z, p):
        num, den = np.polymul(num, [1.0, zk]), np.polymul(den, [1.0, pk])
    return ct.ss(ct.tf(num, den)), n, float(errs[n]), [f[0] for f in fits]
