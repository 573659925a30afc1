"""The designs' part of ``python -m pendcon_course report`` (see :mod:`pendcon_course.report`).

Adds ``pole_placement`` (lambda = 0.5, gamma = 0.05), ``pole_placement_aggressive`` (lambda = 1,
gamma = 0.05), ``lq`` and ``h2`` (their documented defaults) to ``controllers.json``, keeps each
StateSpace in ``ctx.objects``, adds each controller's :func:`pendcon_course.evaluation.controller_facts`
to ``summary.json`` and writes ``fig_3_1.png``, ``fig_3_2.png`` and ``fig_3_sigma_w.png``. The Sect. III
experiment results go to ``summary["sect3"]``.
"""
from __future__ import annotations

import math

from ..evaluation import controller_facts
from ..report import controller_json
from .experiments import AGGRESSIVE, aggressive_vs_acceptable, stability_boundary, sigma_w_tradeoff
from .figures import fig_3_1, fig_3_2, fig_sigma_w
from .h2 import h2
from .lq import lq
from .pole_placement import pole_placement

__all__ = ["contribute", "designs"]


def designs() -> dict:
    """The four Sect. III controllers of the report, by CONTRACT name."""
    return {"pole_placement": pole_placement(), "pole_placement_aggressive": pole_placement(**AGGRESSIVE),
            "lq": lq(), "h2": h2()}


def contribute(ctx) -> None:
    """Add the Sect. III controllers, their facts and figures to the report context ``ctx``."""
    import matplotlib.pyplot as plt
    for name, d in designs().items():
        ctx.controllers[name] = controller_json(d.K, d.settings)
        ctx.objects[name] = d.K
        ctx.summary["controllers"][name] = controller_facts(d.K, d.settings.get("config", "double"))
    rows = [{k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in r.items()}
            for r in sigma_w_tradeoff()]
    b = stability_boundary()
    ctx.summary["sect3"] = {
        "aggressive_vs_acceptable": aggressive_vs_acceptable(),
        "stability_boundary": {"lambda": 0.7, "gamma": 0.05,
                               "unstable_pole": [b["pole"].real, b["pole"].imag], **b["summary"]},
        "sigma_w_tradeoff": rows,
    }
    for name, fn in (("fig_3_1", fig_3_1), ("fig_3_2", fig_3_2)):
        fig = fn(ctx.figure_path(name))
        plt.close(fig)
    fig = fig_sigma_w(ctx.figure_path("fig_3_sigma_w"),
                      rows=[{k: (float("nan") if v is None else v) for k, v in r.items()} for r in rows])
    plt.close(fig)
