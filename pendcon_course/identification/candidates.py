"""The catalogue of model extensions the diagnosis tries, each fitted by output error.

Every candidate is a :class:`pendcon_course.causes.Cause` (its parameters, bounds, how it changes the
nominal :class:`~pendcon_course.plant.Plant`, its input response E(j omega) and its initial-value rule
all live there, in one registry): ``resonance``, ``delay``, ``actuator_lag``, ``gain``, ``friction``.
The ``parameters`` cause (the mechanics themselves) is fitted linearly by :mod:`.mechanics_fit`.

A fit has two stages. (1) An initial value from the frequency-domain ratios measured / simulated
(:mod:`.frequency`): for an extension E(s) at the input of the (locally linear) mechanics the ratio is
E(j omega), so a grid search over E's parameters against the ratios is cheap and global. (2) Output
error: the simulated response of the extended plant to the recorded inputs is fitted to the measured
angles (weighted least squares, each file's residual scaled by its noise level and length so that every
file counts equally), with :func:`scipy.optimize.least_squares` in scaled coordinates.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from ..causes import FITTED, Cause, get
from ..plant import Plant
from .comparison import measured, simulate_record

__all__ = ["Candidate", "CANDIDATES", "fit_candidate", "FitResult", "extension_response"]


Candidate = Cause
"""A candidate is a :class:`pendcon_course.causes.Cause` the diagnosis fits."""

CANDIDATES = tuple(c for c in FITTED if c.kind != "mechanics")
"""The output-error candidates, in the order the diagnosis tries them (the ``parameters`` cause is
fitted linearly by :mod:`.mechanics_fit`)."""


def extension_response(cause: str, p: dict, omega) -> np.ndarray:
    """E(j omega) of an input extension (friction has none: 1) [-]."""
    s = 1j * np.asarray(omega, dtype=float)
    c = get(cause)
    if c.response is None:
        return np.ones(s.shape, dtype=complex)
    return np.asarray(c.response(p, s), dtype=complex) * np.ones(s.shape)


def initial_guess(cand: Cause, points, plant: Plant) -> dict:
    """A global initial value from the frequency-domain ratio points ``(omega, R, weight)`` (the
    cause's own ``guess``); without usable points the cause's neutral values (friction: the plant's)."""
    if cand.guess is None:
        raise ValueError(f"no initial value for {cand.name!r}")
    if not points and cand.neutral:
        return dict(cand.neutral)
    w = np.array([p[0] for p in points], dtype=float)
    R = np.array([p[1] for p in points], dtype=complex)
    wt = np.array([p[2] for p in points], dtype=float)
    return cand.guess(w, R, wt, plant.params)


@dataclass
class FitResult:
    """A fitted candidate: parameters (CONTRACT names, SI), the plant, the optimiser's cost and the
    number of simulations it took."""

    cause: str
    parameters: dict
    plant: Plant
    cost: float
    n_sim: int
    initial: dict
    x: np.ndarray = field(default_factory=lambda: np.zeros(0))   # optimum, scaled coordinates
    jac: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))  # residual Jacobian there
    residual: np.ndarray = field(default_factory=lambda: np.zeros(0))  # weighted residual there


def fit_candidate(cand: Candidate, plant: Plant, records: list, sigmas: list, n_fit: list,
                  points, max_nfev: int = 10, start: dict | None = None) -> FitResult:
    """Output-error fit of one candidate on the fit segments ``[:n_fit[i]]`` of ``records``.

    ``sigmas[i]``: noise standard deviation of (phi, delta) of record i [rad]. The residual of record i
    is divided by sigma and by sqrt(number of its residuals), so each record weighs the same.
    ``start``: initial parameters (default: :func:`initial_guess` from the ratio ``points``).
    """
    p0 = dict(start) if start is not None else initial_guess(cand, points, plant)
    lo, hi = cand.bounds_x()
    x0 = np.clip(cand.to_x(p0), lo + 1e-9, hi - 1e-9)
    ys = [measured(r)[:n] for r, n in zip(records, n_fit)]
    scale = [1.0 / (np.asarray(s)[None, :] * np.sqrt(y.size)) for s, y in zip(sigmas, ys)]
    count = [0]

    n_out = sum(y.size for y in ys)

    def resid(x):
        try:
            pl = cand.apply(plant, cand.from_x(x))
        except ValueError:          # no physical plant has these parameters (the mechanics)
            return np.full(n_out, 1e6)
        count[0] += 1
        parts = []
        for r, n, y, sc in zip(records, n_fit, ys, scale):
            parts.append(((y - simulate_record(pl, r, n)) * sc).ravel())
        out = np.concatenate(parts)
        return np.nan_to_num(out, nan=1e6, posinf=1e6, neginf=-1e6)

    sol = least_squares(resid, x0, bounds=(lo, hi), diff_step=cand.diff_step, x_scale=1.0,
                        max_nfev=max_nfev, ftol=1e-6, xtol=1e-6, method="trf")
    p = cand.from_x(sol.x)
    return FitResult(cand.cause, p, cand.apply(plant, p), float(2 * sol.cost), count[0], p0,
                     np.array(sol.x), np.array(sol.jac), np.array(sol.fun))
