"""The catalogue of model extensions the diagnosis tries, each fitted by output error.

Every candidate is a change of the nominal :class:`~pendcon_course.plant.Plant` (``plant.with_``):

=============== ====================================== =============================================
cause           parameters (CONTRACT)                  in the plant
=============== ====================================== =============================================
``resonance``   omega [rad/s], damping [-], k [-]      H(s) of eq. (2.3) in series at the plant input
``delay``       tau [s]                                input dead time
``actuator_lag`` T [s]                                 an extra first-order lag 1/(T s + 1)
``gain``        factor [-]                             the input multiplied by ``factor``
``friction``    r_c [N m], r_v [N m s/rad]             Coulomb and viscous friction of joint 1
=============== ====================================== =============================================

A fit has two stages. (1) An initial value from the frequency-domain ratios measured / simulated
(:mod:`.frequency`): for an extension E(s) at the input of the (locally linear) mechanics the ratio is
E(j omega), so a grid search over E's parameters against the ratios is cheap and global. (2) Output
error: the simulated response of the extended plant to the recorded inputs is fitted to the measured
angles (weighted least squares, each file's residual scaled by its noise level and length so that every
file counts equally), with :func:`scipy.optimize.least_squares` in scaled coordinates.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..extension import with_extension
from ..plant import Plant
from .comparison import measured, simulate_record

__all__ = ["Candidate", "CANDIDATES", "fit_candidate", "FitResult", "extension_response"]


@dataclass(frozen=True)
class Candidate:
    """One cause: its parameter names, the scaled coordinates the optimiser sees, its bounds.

    ``to_x`` / ``from_x`` map parameters to scaled coordinates (log for positive scale parameters, so
    that a relative step means the same everywhere); ``bounds`` are in scaled coordinates.
    """

    cause: str
    names: tuple
    lower: tuple
    upper: tuple
    log: tuple                 # per parameter: optimise log(value)? (else value / unit)
    records: str = "all"       # which records carry the information: "all", "fast", "slow"
    diff_step: float = 1e-3    # relative finite-difference step in scaled coordinates
    unit: float = 1.0          # scale of the linear coordinates (x = value / unit)

    def to_x(self, p: dict) -> np.ndarray:
        return np.array([np.log(p[n]) if lg else p[n] / self.unit for n, lg in zip(self.names, self.log)])

    def from_x(self, x) -> dict:
        return {n: float(np.exp(v) if lg else v * self.unit) for n, v, lg in zip(self.names, x, self.log)}

    def bounds_x(self):
        lo = [np.log(v) if lg else v / self.unit for v, lg in zip(self.lower, self.log)]
        hi = [np.log(v) if lg else v / self.unit for v, lg in zip(self.upper, self.log)]
        return np.array(lo), np.array(hi)

    def apply(self, plant: Plant, p: dict) -> Plant:
        """The plant with this extension, parameters ``p`` (CONTRACT names, SI)."""
        return with_extension(plant, self.cause, p)


CANDIDATES = (
    Candidate("resonance", ("omega", "damping", "k"), (300.0, 0.003, 0.5), (20000.0, 1.0, 3000.0),
              (True, True, True), records="fast", diff_step=1e-3),
    # the simulated dead time moves in steps of half an integration step: a 0.1 ms difference step
    # (x in ms) sees the slope, not the staircase
    Candidate("delay", ("tau",), (0.0,), (0.2,), (False,), diff_step=0.1, unit=1e-3),
    Candidate("actuator_lag", ("T",), (1e-5,), (0.5,), (True,), diff_step=2e-3),
    Candidate("gain", ("factor",), (0.05,), (20.0,), (True,), diff_step=1e-3),
    Candidate("friction", ("r_c", "r_v"), (1e-5, 1e-6), (0.5, 0.1), (True, True), records="slow",
              diff_step=2e-3),
)
"""The catalogue, in the order the diagnosis tries it."""


def extension_response(cause: str, p: dict, omega) -> np.ndarray:
    """E(j omega) of an input extension (friction has none: 1) [-]."""
    s = 1j * np.asarray(omega, dtype=float)
    if cause == "resonance":
        w, d, k = p["omega"], p["damping"], p["k"]
        return ((1 + k) * s ** 2 + 2 * d * w * s + w * w) / (s ** 2 + 2 * d * w * s + w * w)
    if cause == "delay":
        return np.exp(-s * p["tau"])
    if cause == "actuator_lag":
        return 1.0 / (1.0 + s * p["T"])
    if cause == "gain":
        return np.full(s.shape, p["factor"], dtype=complex)
    return np.ones(s.shape, dtype=complex)


def _freq_cost(cause, p, w, R, wt):
    return float(np.sum(wt * np.abs(R - extension_response(cause, p, w)) ** 2))


def initial_guess(cand: Candidate, points, plant: Plant) -> dict:
    """A global initial value from the frequency-domain ratio points ``(omega, R, weight)``.

    Without usable points (or for friction) the nominal-neutral values are returned.
    """
    if cand.cause == "friction" or not points:
        return {"r_c": plant.params.r_phi_c, "r_v": plant.params.r_phi_v} if cand.cause == "friction" \
            else _neutral(cand)
    w = np.array([p[0] for p in points])
    R = np.array([p[1] for p in points])
    wt = np.array([p[2] for p in points])
    if cand.cause == "gain":
        return {"factor": float(np.clip(np.sum(wt * R.real) / np.sum(wt), 0.06, 19.0))}
    if cand.cause == "delay":
        grid = np.linspace(0.0, 0.1, 2001)
        cost = [_freq_cost("delay", {"tau": g}, w, R, wt) for g in grid]
        return {"tau": float(grid[int(np.argmin(cost))])}
    if cand.cause == "actuator_lag":
        grid = np.geomspace(2e-5, 0.3, 600)
        cost = [_freq_cost("actuator_lag", {"T": g}, w, R, wt) for g in grid]
        return {"T": float(grid[int(np.argmin(cost))])}
    # resonance: H = 1 + k G(s), G = s^2 / (s^2 + 2 d w s + w^2): linear in k for given (w, d)
    s = 1j * w
    wi = np.geomspace(400.0, 15000.0, 400)[:, None, None]
    d = np.geomspace(0.005, 0.5, 25)[None, :, None]
    G = s ** 2 / (s ** 2 + 2 * d * wi * s + wi * wi)                       # (n_omega, n_d, n_points)
    k = np.sum(wt * (np.conj(G) * (R - 1)).real, axis=2) / np.maximum(np.sum(wt * np.abs(G) ** 2, axis=2),
                                                                       1e-300)
    k = np.clip(k, 0.6, 2900.0)
    cost = np.sum(wt * np.abs(R - 1 - k[:, :, None] * G) ** 2, axis=2)
    i, j = np.unravel_index(int(np.argmin(cost)), cost.shape)
    return {"omega": float(wi[i, 0, 0]), "damping": float(d[0, j, 0]), "k": float(k[i, j])}


def _neutral(cand):
    return {"resonance": {"omega": 3000.0, "damping": 0.05, "k": 1.0}, "delay": {"tau": 1e-3},
            "actuator_lag": {"T": 1e-3}, "gain": {"factor": 1.0}}[cand.cause]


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

    def resid(x):
        pl = cand.apply(plant, cand.from_x(x))
        count[0] += 1
        parts = []
        for r, n, y, sc in zip(records, n_fit, ys, scale):
            parts.append(((y - simulate_record(pl, r, n)) * sc).ravel())
        out = np.concatenate(parts)
        return np.nan_to_num(out, nan=1e6, posinf=1e6, neginf=-1e6)

    sol = least_squares(resid, x0, bounds=(lo, hi), diff_step=cand.diff_step, x_scale=1.0,
                        max_nfev=max_nfev, ftol=1e-6, xtol=1e-6, method="trf")
    p = cand.from_x(sol.x)
    return FitResult(cand.cause, p, cand.apply(plant, p), float(2 * sol.cost), count[0], p0)
