"""Which of the paper's Sect. III facts hold on a given parameter set (a calibration check).

The course's mechanics are chosen, not given by the paper (``docs/calibration.md``); this module says,
for any :class:`~pendcon_course.parameters.PlantParameters`, which of five facts hold on its extended
plant (the identified IdHFDyn included), so a student or a maintainer can try a calibration:

* ``F1``: pole placement lambda = 1, gamma = 0.05 is stable on the nominal plant, unstable with the
  IdHFDyn;
* ``F2``: lambda = 0.5, gamma = 0.05 is stable with the IdHFDyn and falls under the 6 V disturbance;
* ``F3``: Fig. 3.1, a linearly unstable pole placement that stays up with u at its limits
  (:func:`~pendcon_course.designs.motor_strength.fig_3_1_possible`);
* ``F4``: a large-r LQ (r from ``r_base`` times (k / k_nominal)^2, q_e = 0.5, gamma from ``lq_gammas``)
  that is stable with the IdHFDyn, stays up from a 0.01 rad tilt, and falls under 6 V;
* ``F5``: the H2 with the same r and q_e (sigma_w = 3e-8) survives 6 V -- for the same r as F4.

Runs: 8 s, 1 ms, the nonlinear plant with friction and the +-10 V limit; the same definitions as
:mod:`pendcon_course.evaluation`. A design that cannot be made counts as the fact failing.
"""
from __future__ import annotations

from ..evaluation import disturbance_response, evaluation_plants, is_stable
from ..parameters import PlantParameters
from .experiments import tilted_run
from .h2 import H2_DEFAULTS, h2
from .lq import LQ_DEFAULTS, lq
from .motor_strength import fig_3_1_possible, fig_3_1_scan, torque_equivalent_r
from .pole_placement import pole_placement

__all__ = ["sect3_facts", "FACTS"]

FACTS = ("F1", "F2", "F3", "F4", "F5")
"""The fact names of :func:`sect3_facts`, in the module docstring's order."""


def _falls(K, plant, t_final) -> bool:
    return disturbance_response(K, plant, d=plant.params.d_step, t_final=t_final).aborted


def sect3_facts(params: PlantParameters, r_base=(1e-2, 1e-1), lq_gammas=(LQ_DEFAULTS["gamma"], 0.1, 0.15),
                q_e: float = LQ_DEFAULTS["q_e"], t_final: float = 8.0) -> dict:
    """``{"F1": bool, ..., "F5": bool, "r_base": r or None, "lq_gamma": gamma or None}`` on ``params``:
    F4 and F5 are reported for the first ``r_base`` [m^2/V^2, nominal-motor terms] at which both hold
    (else for the first at which F4 holds, else the first tried)."""
    plants = evaluation_plants(params=params)
    nom, ext = plants["nominal"], plants["extended"]
    out = {}
    try:
        K = pole_placement(1.0, 0.05, params=params).K
        out["F1"] = is_stable(K, nom) and not is_stable(K, ext)
    except ValueError:
        out["F1"] = False
    try:
        K = pole_placement(0.5, 0.05, params=params).K
        out["F2"] = is_stable(K, ext) and _falls(K, ext, t_final)
    except ValueError:
        out["F2"] = False
    out["F3"] = fig_3_1_possible(fig_3_1_scan(params))
    tried = []
    for rb in r_base:
        r = torque_equivalent_r(rb, params)
        f4_gamma = None
        for g in lq_gammas:
            try:
                K = lq(r=r, q_e=q_e, params=params, gamma=g).K
            except ValueError:
                continue
            if is_stable(K, ext) and _falls(K, ext, t_final) and not tilted_run(K, ext).aborted:
                f4_gamma = g
                break
        try:
            Kh = h2(sigma_w=H2_DEFAULTS["sigma_w"], r=r, q_e=q_e, params=params).K
            f5 = is_stable(Kh, ext) and not _falls(Kh, ext, t_final)
        except ValueError:
            f5 = False
        tried.append({"F4": f4_gamma is not None, "F5": f5, "r_base": rb, "lq_gamma": f4_gamma})
    best = next((t for t in tried if t["F4"] and t["F5"]), None) or next((t for t in tried if t["F4"]), tried[0])
    out.update(best)
    return out
