"""Time-domain comparison of measured and simulated responses (MATLAB ``compare``'s NRMSE fit).

The fit of a channel is ``100 (1 - |y - yhat| / |y - mean(y)|)`` percent (2-norms over the samples):
100 % is a perfect match, 0 % is no better than the mean of the data, negative is worse than that.
A file's fit is the mean over the channels ``phi`` and ``delta`` (CONTRACT).

Examples
--------
>>> import numpy as np
>>> y = np.sin(np.linspace(0, 6, 100))
>>> round(nrmse_fit(y, y), 6), round(nrmse_fit(y, np.full(100, y.mean())), 6)
(100.0, 0.0)
"""
from __future__ import annotations

import numpy as np

from ..dataio import Record
from ..plant import Plant
from ..mechanics import V_EPS
from ..simulate import H_MAX, simulate, start_state

__all__ = ["CHANNELS", "nrmse_fit", "simulate_record", "measured", "record_fit", "open_loop_step"]

CHANNELS = ("phi", "delta")
"""The measured channels compared [rad]."""


def nrmse_fit(y, yhat) -> float | None:
    """NRMSE fit [%] of ``yhat`` to ``y``; ``None`` when ``y`` is constant (the fit is undefined)."""
    y = np.asarray(y, dtype=float)
    yhat = np.asarray(yhat, dtype=float)
    den = np.linalg.norm(y - y.mean())
    if den == 0.0:
        return None
    return float(100.0 * (1.0 - np.linalg.norm(y - yhat) / den))


def measured(rec: Record) -> np.ndarray:
    """The measured channels as an (N, 2) array, columns :data:`CHANNELS` [rad]."""
    return np.column_stack([rec.phi, rec.delta])


def open_loop_step(plant: Plant) -> float:
    """The integration step [s] :mod:`pendcon_course.simulate` chooses for an open-loop run of
    ``plant`` (the same rule, |h lambda| <= 1 for the fastest linear mode, at most ``H_MAX``), computed
    from the chain's known poles instead of a state-space model (a simulation in a fit loop saves the
    python-control overhead; the rig uses the same step, so simulation and rig integrate alike)."""
    a, p = plant.actuator, plant.params
    rho = [1.0 / a.T_pwm if a.T_pwm > 0 else 0.0, 1.0 / a.lag if a.lag > 0 else 0.0,
           1.0 / a.allpass if a.allpass > 0 else 0.0, a.resonance.omega if a.resonance else 0.0]
    if plant.friction:
        rho.append(max(p.r_phi_c, p.r_psi_c) / V_EPS / min(p.J2, p.J1(plant.config)))
    return min(H_MAX, 1.0 / max(max(rho), 1e-9))


def simulate_record(plant: Plant, rec: Record, n: int | None = None) -> np.ndarray:
    """Simulate ``plant`` driven by the record's ``u`` (and ``u2``, ZOH at its sample_time) from the
    record's start (:func:`pendcon_course.simulate.start_state`: rest at its equilibrium, or its
    measured start); returns the encoder readings (phi, delta) as an (n, 2) array [rad] (the plant's
    encoder offsets added, noise-free, not quantised).

    ``n`` limits the run to the first ``n`` samples (the simulation is causal, so those samples are
    the same as in the full run).
    """
    u = rec.u if n is None else rec.u[:n]
    u2 = rec.u2 if n is None else rec.u2[:n]
    res = simulate(plant, u=u, u2=u2, sample_time=rec.sample_time, equilibrium=rec.equilibrium,
                   x0=start_state(rec, plant.params, plant.config), h=open_loop_step(plant))
    out = np.column_stack([res.phi_meas, res.delta_meas])
    if out.shape[0] < u.size:  # cannot happen open loop (no abort); keep the shapes honest anyway
        out = np.vstack([out, np.full((u.size - out.shape[0], 2), np.nan)])
    return out


def record_fit(rec: Record, y_sim: np.ndarray, sl: slice = slice(None)) -> dict:
    """Fit [%] per channel and their mean (``"mean"``) of a simulation to a record (over ``sl``).

    Channels whose measurement is constant have no defined fit and are left out of the mean.
    """
    y = measured(rec)[sl]
    ys = np.asarray(y_sim)[sl]
    out = {ch: nrmse_fit(y[:, j], ys[:, j]) for j, ch in enumerate(CHANNELS)}
    vals = [v for v in out.values() if v is not None]
    out["mean"] = float(np.mean(vals)) if vals else None
    return out
