"""95 % intervals for the parameters of a cause fitted by output error: a profile of the likelihood.

The fit's cost is turned into a likelihood whose scale the data measure themselves: each record and
channel is weighted by the mean square of the residual the best fit leaves there (the noise, or the
model error where that is larger) times the residual's integrated autocorrelation time (a smooth
model-error residual is not white and holds fewer independent samples than it has samples). With that
chi^2, the 95 % interval of parameter i is where the *profile* chi^2 (the others re-fitted) rises by
at most :data:`DCHI2` = 3.84 above its minimum (Wilks).

The profile is traced along the ridge of the quadratic approximation (the others moved as the
covariance says they follow parameter i), corrected by one Gauss-Newton step of the others at every
point, and searched outwards from the quadratic interval's end (a point whose rise is within
:data:`ACCEPT` of DCHI2 ends the search: the end is the quadratic's root through it): where the chi^2 rises more slowly than
the quadratic guess (a resonance above the highest probed frequency) the interval grows, up to the
cause's search bound. An interval that reaches a bound is *open* there: the data do not determine the
parameter on that side (:attr:`ParameterInterval.open`). Work is in the cause's scaled coordinates
(log for scale parameters), where the likelihood is closest to quadratic.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .comparison import measured, simulate_record
from .mechanics_fit import _tau_int

__all__ = ["DCHI2", "ParameterInterval", "profile_intervals"]

DCHI2 = 3.841459
"""chi^2 quantile (1 degree of freedom) of a two-sided 95 % profile interval."""
MAX_STEPS = 4
"""Evaluations allowed per side of each parameter's profile."""
ACCEPT = 0.25
"""A profile point whose chi^2 rise is within this fraction of :data:`DCHI2` ends the search of that
side: the end is placed where the quadratic through the minimum and that point reaches DCHI2
(t sqrt(DCHI2 / d); the end is then known to a few per cent of its distance from the estimate, far
better than the interval's own sampling spread)."""


@dataclass
class ParameterInterval:
    """[low, high] (SI), whether each end reached the search bound (``open``), and the evaluations."""

    low: float
    high: float
    open: tuple
    n_sim: int = 0


class _Chi2:
    """The likelihood-scaled chi^2 of one cause on its records, as a function of scaled coordinates."""

    def __init__(self, cand, plant, records, n_fit, best_x):
        self.cand, self.plant, self.records, self.n_fit = cand, plant, records, n_fit
        self.ys = [measured(r)[:n] for r, n in zip(records, n_fit)]
        self.n_sim = 0
        r0 = self.raw(best_x)
        self.yhat = [y - e for y, e in zip(self.ys, r0)]
        # per record and channel: residual mean square times its correlation time
        self.w = []
        for e in r0:
            tau = np.array([_tau_int(e[:, j]) for j in range(e.shape[1])])
            ms = np.maximum(np.mean(e ** 2, axis=0), 1e-30)
            self.w.append(1.0 / np.sqrt(ms * tau))
        self.r0 = self.weighted(r0)
        self.chi0 = float(self.r0 @ self.r0)

    def raw(self, x):
        try:
            pl = self.cand.apply(self.plant, self.cand.from_x(x))
        except ValueError:          # no physical plant there: infinitely unlikely
            return [np.full_like(y, 1e3) for y in self.ys]
        self.n_sim += 1
        return [y - simulate_record(pl, r, n) for y, r, n in zip(self.ys, self.records, self.n_fit)]

    def weighted(self, parts):
        out = np.concatenate([(e * w[None, :]).ravel() for e, w in zip(parts, self.w)])
        return np.nan_to_num(out, nan=1e6, posinf=1e6, neginf=-1e6)

    def residual(self, x):
        return self.weighted(self.raw(x))


def _jacobian(chi, x, lo, hi, step):
    """Forward differences of the weighted residual in scaled coordinates (one simulation each)."""
    J = np.empty((chi.r0.size, x.size))
    for j in range(x.size):
        h = step[j] if x[j] + step[j] <= hi[j] else -step[j]
        xp = x.copy()
        xp[j] += h
        J[:, j] = (chi.residual(xp) - chi.r0) / h
    return J


def profile_intervals(cand, plant, records, n_fit, x_best, steps=None, tolerance: float = 0.0,
                      profile: bool = True) -> dict:
    """{name: :class:`ParameterInterval`} for every parameter of ``cand`` fitted at ``x_best``
    (scaled coordinates) to ``records[i][:n_fit[i]]`` on the nominal ``plant``.

    ``tolerance``: the relative model error the rig's model is allowed [-]. A model whose response is
    off by that fraction moves the fit by ``delta = J^+ (tolerance * yhat)`` (least squares, to first
    order); each end of the interval is widened by it in quadrature, ``sqrt(t^2 + (1.96 delta)^2)``:
    the parameters a model error of the tolerated size could shift (a resonance's k absorbs an error of
    the inertia) are not claimed to better than that. ``profile=False``: the quadratic (Wald) interval
    only, no search (for causes with many parameters, where the profile would cost too many
    simulations)."""
    lo, hi = cand.bounds_x()
    x_best = np.clip(np.asarray(x_best, float), lo, hi)
    chi = _Chi2(cand, plant, records, n_fit, x_best)
    step = np.asarray(steps if steps is not None else [max(cand.diff_step, 1e-3) * 10] * x_best.size)
    J = _jacobian(chi, x_best, lo, hi, step)
    H = J.T @ J
    cov = np.linalg.pinv(H)
    sys_shift = np.abs(np.linalg.pinv(J) @ (tolerance * chi.weighted(chi.yhat))) if tolerance > 0 \
        else np.zeros(x_best.size)
    out = {}
    for i, name in enumerate(cand.names):
        var = max(cov[i, i], 1e-300)
        ridge = cov[:, i] / var                 # d x_others / d x_i along the quadratic profile
        others = [j for j in range(x_best.size) if j != i]
        Jo = J[:, others]
        pinv_o = np.linalg.pinv(Jo) if others else None
        ends, opened = [], []
        for sign in (-1.0, 1.0):
            edge = (lo[i] - x_best[i]) if sign < 0 else (hi[i] - x_best[i])
            t = min(np.sqrt(DCHI2 * var), abs(edge))
            t_in, t_out = 0.0, None     # largest t known inside, smallest known outside
            hit, t_acc = False, None
            if not profile:
                t_in = t
                hit = t >= abs(edge) - 1e-12
            for _ in range(MAX_STEPS if profile else 0):
                x = x_best + sign * t * ridge
                x = np.clip(x, lo, hi)
                r = chi.residual(x)
                if others and float(r @ r) - chi.chi0 > DCHI2:
                    # outside on the ridge: one Gauss-Newton step of the others (the profile) may
                    # bring it inside (inside already, it could only go lower: not needed)
                    x2 = x.copy()
                    x2[others] = np.clip(x[others] - pinv_o @ r, lo[others], hi[others])
                    r2 = chi.residual(x2)
                    if r2 @ r2 < r @ r:
                        r = r2
                d = float(r @ r) - chi.chi0
                if d <= DCHI2:
                    t_in = t
                    if t >= abs(edge) - 1e-12:
                        hit = True
                        break
                else:
                    t_out = t
                if abs(d - DCHI2) <= ACCEPT * DCHI2:    # close enough: the quadratic's root
                    t_acc = min(t * np.sqrt(DCHI2 / max(d, 1e-12)), abs(edge))
                    break
                if t_out is not None and t_out - t_in < 0.1 * max(t_out, 1e-12):
                    break
                if t_out is None:       # still inside: go further (quadratic guess, at least x2)
                    t = min(abs(edge), max(2.0 * t, t * np.sqrt(DCHI2 / max(d, 1e-3))))
                else:                   # bracketed: the quadratic's root, kept inside the bracket
                    g = t * np.sqrt(DCHI2 / max(d, 1e-12))
                    w = t_out - t_in
                    t = float(np.clip(g, t_in + 0.1 * w, t_out - 0.1 * w))
            if t_acc is not None:
                t_end = t_acc
            else:
                t_end = t_in if t_out is None or hit else 0.5 * (t_in + t_out)
            t_end = min(np.hypot(t_end, 1.959964 * sys_shift[i]), abs(edge))
            end = x_best[i] + sign * t_end
            ends.append(end)
            opened.append(hit)
        v = [cand.from_x(np.where(np.arange(x_best.size) == i, e, x_best))[name] for e in ends]
        out[name] = ParameterInterval(float(min(v)), float(max(v)), tuple(opened))
    for iv in out.values():
        iv.n_sim = chi.n_sim
    return out
