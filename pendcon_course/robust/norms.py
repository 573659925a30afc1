"""The H-infinity norm by a dense frequency sweep: the independent check of every synthesis.

:func:`hinf_norm_sweep` evaluates the largest singular value on a logarithmic grid that spans the
system's own time scales (two decades beyond its slowest and fastest pole), adds the frequencies of
its lightly damped poles, and refines every local maximum by a bounded scalar search. It is slower than
a Hamiltonian bisection, but it shares no code with the synthesis, so it can catch it out.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

from .lft import FreqResp

__all__ = ["sigma_max", "hinf_norm_sweep", "default_grid"]


def sigma_max(A, B, C, D, omega) -> np.ndarray:
    """Largest singular value of the frequency response at each omega [rad/s]."""
    G = FreqResp(A, B, C, D)(omega)
    return np.linalg.svd(G, compute_uv=False)[:, 0] if G.size else np.zeros(len(omega))


def default_grid(A, n: int = 2000, wmin: float | None = None, wmax: float | None = None):
    """A log grid [rad/s] from 1/100 of the slowest to 100 x the fastest pole, plus the pole
    frequencies themselves (lightly damped modes peak there)."""
    ev = np.linalg.eigvals(np.atleast_2d(A)) if np.size(A) else np.array([1.0])
    mag = np.abs(ev)
    mag = mag[mag > 1e-9]
    lo = wmin if wmin is not None else (mag.min() / 100 if mag.size else 1e-3)
    hi = wmax if wmax is not None else (mag.max() * 100 if mag.size else 1e3)
    grid = np.logspace(np.log10(lo), np.log10(hi), n)
    extra = np.abs(ev.imag[ev.imag > 0])
    extra = extra[(extra > lo) & (extra < hi)]
    return np.unique(np.concatenate([grid, extra, extra * (1 - 1e-3), extra * (1 + 1e-3)]))


def hinf_norm_sweep(A, B, C, D, omega=None, refine: int = 4) -> tuple[float, float]:
    """(||G||_inf, peak frequency [rad/s]) by a dense sweep with local refinement.

    Returns ``(inf, nan)`` for an unstable A: the H-infinity norm is not defined there.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    if A.size and np.max(np.linalg.eigvals(A).real) >= 0:
        return float("inf"), float("nan")
    w = default_grid(A) if omega is None else np.asarray(omega, dtype=float)
    F = FreqResp(A, B, C, D)

    def smax(ws):
        G = F(ws)
        return np.linalg.svd(G, compute_uv=False)[:, 0]

    s = smax(w)
    best, wbest = float(np.max(s)), float(w[np.argmax(s)])
    dinf = np.linalg.svd(np.atleast_2d(D), compute_uv=False)
    if dinf.size and dinf[0] > best:
        best, wbest = float(dinf[0]), float("inf")
    # refine the largest local maxima on the log axis
    peaks = [i for i in range(1, len(w) - 1) if s[i] >= s[i - 1] and s[i] >= s[i + 1]]
    peaks = sorted(peaks, key=lambda i: -s[i])[:refine]
    for i in peaks:
        lo, hi = np.log(w[i - 1]), np.log(w[i + 1])
        r = minimize_scalar(lambda lw: -smax([np.exp(lw)])[0], bounds=(lo, hi),
                            method="bounded", options={"xatol": 1e-10})
        if -r.fun > best:
            best, wbest = float(-r.fun), float(np.exp(r.x))
    return best, wbest
