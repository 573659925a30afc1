"""The identification part of ``python -m pendcon_course report``.

:func:`contribute` diagnoses the bundled open-loop data (``data/``, see
:func:`.regenerate.bundled_files`), and records

* ``plant.json``'s ``extension``: the identified H(s) (omega [rad/s], damping, k, source);
* ``summary.json``'s ``data``: per bundled file ``fit_before`` / ``fit_after`` [%];
* ``summary.json``'s ``identification``: cause, parameters, evidence, the amplitude error at
  2470 rad/s before/after [dB], and the closed-loop consequence: the aggressive pole placement
  (lambda = 1, gamma = 0.05) on the nominal and on the extended model (largest real part of the
  closed-loop poles [1/s], stable or not);
* figures ``fig_2_2`` (long step) and ``fig_2_3`` (fast step and 2470 rad/s sine).
"""
from __future__ import annotations

import os

import numpy as np

from .. import dataio
from ..plant import Plant
from . import diagnose
from .figures import fig_2_2, fig_2_3
from .regenerate import bundled_files

__all__ = ["contribute", "amplitude_error_2470", "pole_placement_consequence"]


def amplitude_error_2470(diag) -> dict | None:
    """The amplitude error measured - simulated at 2470 rad/s before/after [dB] (None without that
    sine)."""
    for k, e in diag.amplitude_errors.items():
        if abs(e["omega"] - 2470.0) < 1.0:
            return {"file": os.path.basename(k), "omega": e["omega"],
                    "before_db": round(e["before_db"], 2), "after_db": round(e["after_db"], 2)}
    return None


def pole_placement_consequence(extended: Plant, lam: float = 1.0, gamma: float = 0.05) -> dict:
    """Largest real part [1/s] of the closed-loop poles of the pole placement (lam, gamma) on the
    nominal and on ``extended``, and whether each is stable."""
    from ..designs import pole_placement
    from ..evaluation import closed_loop_poles

    K = pole_placement(lam, gamma).K
    out = {"lambda": lam, "gamma": gamma}
    for name, plant in (("nominal", Plant.nominal()), ("extended", extended)):
        m = float(np.max(closed_loop_poles(K, plant).real))
        out[name] = {"max_real_pole": round(m, 3), "stable": bool(m < 0)}
    return out


def contribute(ctx) -> None:
    """Add the identification's results and figures to the report context ``ctx``."""
    recs = [dataio.load(p) for p in bundled_files()]
    diag = diagnose(recs)
    summary = {"cause": diag.cause, "parameters": diag.parameters, "evidence": diag.evidence,
               "amplitude_error_2470": amplitude_error_2470(diag), "elapsed_s": round(diag.elapsed, 2)}
    if diag.cause == "resonance":
        p = diag.parameters
        ctx.plant["extension"] = {"omega": p["omega"], "damping": p["damping"], "k": p["k"],
                                  "source": "identified by pendcon_course.identification from data/"}
        summary["pole_placement_aggressive"] = pole_placement_consequence(diag.plant)
    data = ctx.summary.setdefault("data", {})
    for r in recs:
        key = r.path
        data[os.path.basename(key)] = {"fit_before": diag.fit_before[key], "fit_after": diag.fit_after[key]}
    ctx.summary["identification"] = summary
    fig_2_2(recs, diag, ctx.figure_path("fig_2_2"))
    fig_2_3(recs, diag, ctx.figure_path("fig_2_3"))
