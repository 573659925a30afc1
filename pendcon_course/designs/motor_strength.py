"""Does the LQ fall under 6 V? It depends on the motor, which the paper does not give.

The paper (Sect. III, Fig. 3.2) says: "The LQ controller stabilizes the inverted pendulum but is not
able to reject this large disturbance, the pendulum falls down. The H2 controller is capable to defeat
this disturbance but needs a rather long time". The H2 controller has the *same* state-feedback gain as
the LQ (large r); only the rates differ (differentiators for LQ, a Kalman filter for H2). Whether a
stable LQ falls depends on how strong 6 V is against gravity, i.e. on the torque constant
k = c_a k_i [N m/V], and the paper gives no motor data.

This module compares the course's motor (c_a = 0.12448 N m/A: 6 V = 0.37 N m against the gravity
torque amplitude a1 = 0.74 N m of link 1) with the strong-motor variant
(:data:`pendcon_course.parameters.STRONG_MOTOR`, c_a = 0.25 N m/A: 6 V = 0.75 N m), with the *same
designs in torque terms* (:func:`torque_equivalent_r`: r scales with k^2, so the gains in V/rad scale
with 1/k and every linear fact, poles, margins, Nyquist curve, is identical). Measured 2026-12-16 with
the course's defaults (LQ r = 1e-2, gamma = 0.3; 10 s runs on the nonlinear extended plant):

* course motor: pole placement (lambda = 0.5) falls at 0.70 s; the LQ (stable, also with the IdHFDyn)
  falls at 3.2 s, its input driven into the 10 V limit by the differentiators' overshoot; the H2
  survives (peak 0.22 rad) and is back within 0.05 rad after 7.4 s; Fig. 3.1 exists (5 of the 28
  linearly unstable settings of :func:`fig_3_1_scan` stay up with u at its limits);
* strong motor: pole placement falls at 0.53 s, the LQ at 0.63 s, the H2 survives (peak 0.42 rad)
  but is not back within 0.05 rad after 10 s; no setting of the scan shows Fig. 3.1.

With the former LQ differentiators (gamma = 0.1) the LQ survives 6 V on the course's motor; on the
strong one it falls for every large r tried (r = 1e-2, 1e-1 x q_e = 0.2, 0.5, 1): "LQ falls" *with
gentle differentiators* wants a strong motor, and Fig. 3.1 a weak one. On the former course rig
(profile ``former_course``, c_a = 0.10) no motor had both with gamma = 0.1; the Sect. III search
(:mod:`pendcon_course.facts.search_sect3`, docs/designs.md) found the way out, the LQ's own gamma, and
the course's rig and LQ defaults are what it found.

Sign conventions as everywhere: u = K y + d [V], y = (delta, phi - pi) [rad].
"""
from __future__ import annotations

import numpy as np

from ..evaluation import closed_loop_poles, disturbance_response, evaluation_plants, is_stable
from ..parameters import NOMINAL, STRONG_MOTOR, PlantParameters
from .experiments import run_summary, tilted_run
from .h2 import H2_DEFAULTS, h2
from .lq import LQ_DEFAULTS, lq
from .pole_placement import pole_placement

__all__ = ["MOTORS", "torque_equivalent_r", "motor_designs", "motor_runs", "fig_3_1_scan",
           "fig_3_1_settings", "fig_3_1_possible", "LAMBDA_GRID", "GAMMA_GRID", "LIMIT_SHARE"]

MOTORS = {"course": NOMINAL, "strong": STRONG_MOTOR}
"""The two motors compared: name -> parameters (they differ in c_a only)."""
LAMBDA_GRID = (0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.2, 1.5)
"""lambda values [-] of the Fig. 3.1 scan."""
GAMMA_GRID = (0.03, 0.04, 0.05, 0.07, 0.1, 0.15)
"""gamma = T_0 / T_D values [-] of the Fig. 3.1 scan."""
LIMIT_SHARE = 0.1
"""Share of the samples after 1 s with u at its limit for "the control oscillating between its limits"."""


def torque_equivalent_r(r: float, params: PlantParameters, reference: PlantParameters = NOMINAL) -> float:
    """The weight r [m^2/V^2] on ``params`` that gives the same design in torque terms as ``r`` on
    ``reference``: the cost weighs (k u)^2 / k^2, so r scales with k^2.

    Examples
    --------
    >>> from pendcon_course.parameters import STRONG_MOTOR
    >>> torque_equivalent_r(1e-3, STRONG_MOTOR)          # (0.25 / 0.12448)^2 * 1e-3
    0.00403348882508
    """
    return float(f"{float(r) * (params.k / reference.k) ** 2:.12g}")   # 12 digits: no 0.0122499999...


def motor_designs(params: PlantParameters, r: float = LQ_DEFAULTS["r"], q_e: float = LQ_DEFAULTS["q_e"]):
    """Pole placement (lambda = 0.5), LQ and H2 at the course's defaults, made torque-equivalent on
    ``params`` (r given for the nominal motor); name -> Design."""
    r_eq = torque_equivalent_r(r, params)
    return {"pole_placement": pole_placement(params=params),
            "lq": lq(r=r_eq, q_e=q_e, params=params),
            "h2": h2(sigma_w=H2_DEFAULTS["sigma_w"], r=r_eq, q_e=q_e, params=params)}


def motor_runs(params: PlantParameters, d: float = NOMINAL.d_step, t_final: float = 10.0,
               r: float = LQ_DEFAULTS["r"], q_e: float = LQ_DEFAULTS["q_e"]) -> dict:
    """For each design of :func:`motor_designs`: whether its linear loop with the IdHFDyn is stable,
    the 6 V run on the nonlinear extended plant of ``params`` (``result``) and its summary."""
    ext = evaluation_plants(params=params)["extended"]
    out = {}
    for name, design in motor_designs(params, r, q_e).items():
        res = disturbance_response(design.K, ext, d=d, t_final=t_final)
        out[name] = {"design": design, "result": res,
                     "stable_extended": is_stable(design.K, ext),
                     "summary": run_summary(res)}
    return out


def fig_3_1_scan(params: PlantParameters, lambdas=LAMBDA_GRID, gammas=GAMMA_GRID,
                 t_final: float = 6.0) -> list[dict]:
    """Every pole placement (lambda, gamma) on the grid whose linear loop with the IdHFDyn is unstable:
    its largest real pole [1/s], the tilted nonlinear run (survives, fell_at) and the share of the
    samples after 1 s with u at its limit. Designs that cannot be made (T_D <= 0) are skipped."""
    plants = evaluation_plants(params=params)
    ext = plants["extended"]
    rows = []
    for gamma in gammas:
        for lam in lambdas:
            try:
                K = pole_placement(lam, gamma, params=params).K
            except ValueError:
                continue
            worst = float(np.max(closed_loop_poles(K, ext).real))
            if worst < 0:
                continue
            res = tilted_run(K, ext, t_final=t_final)
            late = np.abs(res.u_sat[res.t > 1.0])
            share = float(np.mean(late >= 0.999 * params.u_max)) if late.size else 0.0
            rows.append({"lambda": lam, "gamma": gamma, "max_real_pole": worst,
                         "survives": not res.aborted, "fell_at": float(res.t[-1]) if res.aborted else None,
                         "share_at_limit": share})
    return rows


def fig_3_1_settings(rows) -> list[dict]:
    """The rows of :func:`fig_3_1_scan` that show Fig. 3.1: linearly unstable, stays up, and u at its
    limits in at least :data:`LIMIT_SHARE` of the late samples."""
    return [r for r in rows if r["survives"] and r["share_at_limit"] >= LIMIT_SHARE]


def fig_3_1_possible(rows) -> bool:
    """True when some row of :func:`fig_3_1_scan` shows Fig. 3.1 (:func:`fig_3_1_settings`)."""
    return bool(fig_3_1_settings(rows))
