"""The model error a calibrated profile carries (its ``model_error`` [-]: the diagnosis's tolerance).

The diagnosis judges every model against a floor of encoder noise plus ``model_error`` times the
response (docs/diagnosis.md). What a calibrated model gets wrong has two parts, and the profile holds
the larger:

1. **what it leaves on held-out segments** (:func:`held_out_model_error`): the residual RMS beyond the
   record's encoder noise over the response RMS, larger of phi and delta, largest over the records
   (:func:`pendcon_course.identification.selection.relative_model_error`, the measure the diagnosis
   applies to its own records). It holds what the model cannot represent, but the segments are short
   (0.2 s, each from its own best start), so it barely sees how well slow terms are known;
2. **what the parameters' uncertainty leaves on a long record** (:func:`uncertainty_model_error`): the
   RMS change of the response of the diagnosis's longest experiment, the course's long step
   (:data:`PROBE`: a step of 0.1 N m at D1 (1.6 V on the course's rig), 3 s at 1 ms from rest at
   down-down), that the calibration's covariance of the base parameters and encoder offsets makes,
   propagated to first order: Var y(t) = s(t)^T C s(t), with the sensitivities s(t) taken as secants
   over one standard deviation of each parameter. On a rig that is exactly the model (the reference
   rig) this is the whole model error: a Coulomb friction known to +-5 % moves the last swings of a
   3 s step by a count or so.
"""
from __future__ import annotations

from dataclasses import fields

import numpy as np

__all__ = ["PROBE", "held_out_model_error", "uncertainty_model_error"]

PROBE = {"torque": 0.1, "t_step": 0.1, "sample_time": 1e-3, "duration": 3.0}
"""The probe experiment of :func:`uncertainty_model_error`: the Sect. II long step of the course's
protocol (``pendcon_course.refrig.SECTION_II_PLAN['step_long']``: 2 V x 0.05 N m/V = 0.1 N m at D1 on
the former course rig, 1.6 V on the course's rig now) [N m], stepped at 0.1 s, sampled at 1 ms [s] for 3 s [s]), as a torque so that it means the same on
any rig."""


def held_out_model_error(held: list, cal_records) -> dict:
    """{record name: relative model error [-]} of the held-out predictions ``held`` (a list of
    ``(name, measured (n, 2), predicted (n, 2))``) against each record's encoder noise (its third
    difference, :func:`pendcon_course.identification.selection.noise_sigma`); records whose response is
    not above the noise are left out."""
    from ..identification.selection import noise_sigma, relative_model_error

    by_name = {c.name: c for c in cal_records}
    out = {}
    for name, y, yhat in held:
        c = by_name[name]
        rel = [relative_model_error(y[:, j], yhat[:, j], noise_sigma(m))
               for j, m in enumerate((c.phi_m, c.delta_m))]
        rel = [v for v in rel if v is not None]
        if rel:
            out[name] = max(rel)
    return out


def _probe_response(named: dict) -> np.ndarray:
    """The encoder readings (phi, delta) [rad] of the probe step on the rig ``named``."""
    from ..identification.comparison import open_loop_step
    from ..parameters import COURSE, PlantParameters
    from ..plant import Plant
    from ..simulate import simulate

    keep = {f.name for f in fields(PlantParameters)}
    changes = {k: v for k, v in named.items() if k in keep}
    for k in ("r_phi_c", "r_phi_v", "r_psi_c", "r_psi_v"):   # as the profile holds them (>= 0)
        changes[k] = max(float(changes[k]), 0.0)
    p = COURSE.with_(**changes)
    plant = Plant.nominal(params=p)
    n = int(round(PROBE["duration"] / PROBE["sample_time"]))
    t = np.arange(n) * PROBE["sample_time"]
    u = np.where(t >= PROBE["t_step"] - 1e-12, PROBE["torque"] / p.k, 0.0)
    res = simulate(plant, u=u, sample_time=PROBE["sample_time"], equilibrium="down-down",
                   h=open_loop_step(plant))
    return np.column_stack([res.phi_meas, res.delta_meas])


def uncertainty_model_error(start: dict, base: dict, names: list, cov: np.ndarray) -> float:
    """The relative RMS change [-] of the probe step's response (larger of phi and delta) that the
    covariance ``cov`` of the base parameters ``names`` (any of :data:`.base.BASE`; other names, such
    as an input timing, are left out) makes, to first order, around ``base`` on START's named rig
    ``start``. The response RMS is the probe's own, about its mean."""
    from .base import BASE, named_from_base

    use = [i for i, n in enumerate(names) if n in BASE]
    if not use:
        return 0.0
    y0 = _probe_response(named_from_base(start, base, check=False)[0])
    sens = []
    for i in use:
        sd = float(np.sqrt(max(cov[i, i], 0.0)))
        if sd == 0.0:
            sens.append(np.zeros_like(y0))
            continue
        moved = dict(base)
        moved[names[i]] = base[names[i]] + sd
        y = _probe_response(named_from_base(start, moved, check=False)[0])
        sens.append((y - y0) / sd)
    S = np.stack(sens, axis=-1)                           # (n, 2, p)
    C = cov[np.ix_(use, use)]
    var = np.einsum("tcp,pq,tcq->tc", S, C, S)            # Var y(t) per channel
    amp = np.std(y0, axis=0)
    ok = amp > 0
    if not np.any(ok):
        return 0.0
    return float(np.max(np.sqrt(np.mean(np.clip(var, 0.0, None), axis=0))[ok] / amp[ok]))
