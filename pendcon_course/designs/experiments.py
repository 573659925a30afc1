"""The Sect. III experiments, as functions the notebooks, the report and the tests share.

* :func:`aggressive_vs_acceptable`: pole placement with lambda = 1 (gamma = 0.05) is stable on the
  nominal model and unstable with the IdHFDyn; lambda = 0.5 is stable on both. Eigenvalues and a
  nonlinear run from a small initial tilt (a noise-free simulation that starts exactly at up-up never
  leaves it, unstable or not, so the runs start tilted by :data:`TILT` rad).
* :func:`stability_boundary`: the Fig. 3.1 situation, the setting :data:`BOUNDARY`: the linearised
  closed loop with the IdHFDyn is unstable (a pole pair near the resonance at ~2700 rad/s with
  positive real part) while the nonlinear loop with the +-10 V limit stays up, the control
  oscillating between its limits. The resonance mode comes in bursts: it grows while u is inside the
  limits, the saturation caps it (lowering the loop gain at the resonance), and it dies away while
  the slow swing of the pendulum holds u at one limit; meanwhile phi oscillates slowly (~1 Hz,
  |phi - pi| < 0.25 rad).
* :func:`disturbance_runs`: Fig. 3.2, the 6 V input disturbance on the nonlinear extended plant.
* :func:`sigma_w_tradeoff`: the H2 design parameter sigma_w against IdHFDyn sensitivity (largest
  real part of the closed-loop poles with the IdHFDyn) and the Nyquist distance on the nominal plant.
"""
from __future__ import annotations

import numpy as np

from ..evaluation import (FALL_ANGLE, closed_loop, closed_loop_poles, disturbance_response,
                          evaluation_plants, nyquist_distance, settling_time)
from ..parameters import NOMINAL
from ..simulate import simulate
from .h2 import h2
from .lq import lq
from .pole_placement import pole_placement

__all__ = ["TILT", "BOUNDARY", "AGGRESSIVE", "tilt_state", "tilted_run", "linear_initial_response",
           "aggressive_vs_acceptable", "stability_boundary", "disturbance_runs", "sigma_w_tradeoff",
           "SIGMA_W_GRID", "run_summary"]

TILT = 0.01
"""Initial tilt [rad] of both links for the runs without disturbance."""
AGGRESSIVE = {"lam": 1.0, "gamma": 0.05}
"""The paper's "reasonable choice" that turns out unstable on the real rig."""
BOUNDARY = {"lam": 0.8, "gamma": 0.05}
"""A pole-placement setting at the stability boundary of Fig. 3.1 (found by a scan over lambda in
steps of 0.02 with gamma = 0.05 on the course's rig: the linearised loop with the IdHFDyn is unstable
from lambda = 0.68 on (+1.6 1/s; +20.7 1/s at 0.8), the noise-free nonlinear loop from a 0.01 rad tilt
stays up to lambda = 0.82 with u at its limits in 1.5 % (0.68) to 27 % (0.82) of the samples after 1 s,
and falls from 0.84 on. 0.8 (19 %) is the setting with u clearly at its limits that also stays up on
the noisy reference rig (31 % of the samples, data/closed_loop_pole_placement_boundary.csv). On the
former course rig the setting was 0.7.)"""
SIGMA_W_GRID = np.logspace(-10, -4, 13)
"""sigma_w values [N^2 m^2 s] of the trade-off scan."""


def tilt_state(tilt: float = TILT, config: str = "double") -> np.ndarray:
    """Mechanical state at rest, both links tilted by ``tilt`` [rad] from up-up (delta = 0)."""
    x = np.zeros(6 if config == "spring" else 4)
    x[0] = x[2] = np.pi + tilt
    return x


def tilted_run(K, plant, t_final: float = 5.0, tilt: float = TILT, sample_time: float = 1e-3):
    """Nonlinear run without disturbance from a tilt; stops when |phi - pi| > FALL_ANGLE."""
    return simulate(plant, controller=K, t_final=t_final, sample_time=sample_time,
                    x0=tilt_state(tilt, plant.config), equilibrium="up-up", abort_angle=FALL_ANGLE)


def linear_initial_response(K, plant, t_final: float = 0.5, tilt: float = TILT, n: int = 2001):
    """(t, phi - pi, u) of the *linearised* closed loop from the tilt (no limit): exact matrix exponential."""
    from scipy.linalg import expm
    cl = closed_loop(K, plant)
    x0 = np.zeros(cl.nstates)
    x0[0] = x0[2] = tilt
    t = np.linspace(0.0, t_final, n)
    step = expm(np.asarray(cl.A) * (t[1] - t[0]))
    X = np.empty((n, cl.nstates))
    X[0] = x0
    for k in range(1, n):
        X[k] = step @ X[k - 1]
    Y = X @ np.asarray(cl.C).T
    return t, Y[:, 1], Y[:, 2]


def run_summary(res) -> dict:
    """survives, peak |phi - pi| [rad], settling time [s], peak |u| [V], fell_at [s] of a SimResult."""
    err = res.phi - np.pi
    return {"survives": not res.aborted, "peak_phi": float(np.max(np.abs(err))),
            "settling_time": settling_time(res.t, err) if not res.aborted else None,
            "peak_u": float(np.max(np.abs(res.u))),
            "fell_at": float(res.t[-1]) if res.aborted else None}


def aggressive_vs_acceptable(config: str = "double") -> dict:
    """For lambda = 1 and lambda = 0.5 (gamma = 0.05): the largest real closed-loop pole [1/s] and the
    tilted nonlinear run on the nominal and the extended plant."""
    plants = evaluation_plants(config)
    out = {}
    for name, lam in (("aggressive", AGGRESSIVE["lam"]), ("acceptable", 0.5)):
        K = pole_placement(lam, AGGRESSIVE["gamma"], config).K
        row = {"lambda": lam}
        for pl in ("nominal", "extended"):
            p = closed_loop_poles(K, plants[pl])
            i = int(np.argmax(p.real))
            row[pl] = {"max_real_pole": float(p[i].real), "at_omega": float(abs(p[i].imag)),
                       "stable": bool(p[i].real < 0), **run_summary(tilted_run(K, plants[pl]))}
        out[name] = row
    return out


def stability_boundary(t_final: float = 8.0) -> dict:
    """Fig. 3.1 on the model: the boundary setting's poles, the linear and the nonlinear response."""
    plants = evaluation_plants()
    K = pole_placement(**BOUNDARY).K
    p = closed_loop_poles(K, plants["extended"])
    i = int(np.argmax(p.real))
    res = tilted_run(K, plants["extended"], t_final=t_final)
    lin = linear_initial_response(K, plants["extended"])
    late = np.abs(res.u_sat[res.t > 1.0])
    return {"K": K, "pole": complex(p[i]), "nonlinear": res, "linear": lin,
            "summary": {**run_summary(res),
                        # None when the run ended (fell) before 1 s: no late samples to count
                        "fraction_at_limit": (float(np.mean(late >= 0.999 * NOMINAL.u_max)) if late.size
                                              else None)}}


def disturbance_runs(t_final: float = 10.0) -> dict:
    """Fig. 3.2 on the model: pole placement (lambda = 0.5), LQ and H2 at their defaults, 6 V, 10 s (as
    ``facts``: the H2 comes back after about 7.4 s)."""
    ext = evaluation_plants()["extended"]
    out = {}
    for name, d in (("pole_placement", pole_placement()), ("lq", lq()), ("h2", h2())):
        res = disturbance_response(d.K, ext, d=NOMINAL.d_step, t_final=t_final)
        out[name] = {"design": d, "result": res, "summary": run_summary(res)}
    return out


def sigma_w_tradeoff(sigmas=SIGMA_W_GRID, disturbance: bool = True) -> list[dict]:
    """Per sigma_w: the largest real closed-loop pole with the IdHFDyn [1/s] (and that of the poles
    above 1000 rad/s, the resonance mode, ``resonance_pole_real``), the Nyquist distance on
    the nominal plant, the Kalman filter's fastest pole [rad/s] and (optionally) the 6 V run summary."""
    plants = evaluation_plants()
    rows = []
    for s in np.atleast_1d(sigmas):
        d = h2(sigma_w=float(s))
        pe = closed_loop_poles(d.K, plants["extended"])
        fast = pe[np.abs(pe.imag) > 1000.0]
        row = {"sigma_w": float(s), "max_real_extended": float(np.max(pe.real)),
               "resonance_pole_real": float(np.max(fast.real)) if fast.size else float("nan"),
               "stable_extended": bool(np.max(pe.real) < 0),
               "nyquist_distance": nyquist_distance(d.K, plants["nominal"])[0],
               "filter_speed": float(np.max(np.abs(d.info["filter_poles"])))}
        if disturbance and row["stable_extended"]:
            row.update(run_summary(disturbance_response(d.K, plants["extended"], t_final=6.0)))
        rows.append(row)
    return rows
