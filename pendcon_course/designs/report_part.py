"""The designs' part of ``python -m pendcon_course report`` (see :mod:`pendcon_course.report`).

Adds ``pole_placement`` (lambda = 0.5, gamma = 0.05), ``pole_placement_aggressive`` (lambda = 1,
gamma = 0.05), ``lq`` and ``h2`` (their documented defaults) to ``controllers.json``, keeps each
StateSpace in ``ctx.objects``, adds each controller's :func:`pendcon_course.evaluation.controller_facts`
to ``summary.json`` and writes ``fig_3_1.png``, ``fig_3_2.png``, ``fig_3_2_motors.png`` and
``fig_3_sigma_w.png``. The Sect. III experiment results go to ``summary["sect3"]``, the course motor
against the strong-motor variant (:mod:`pendcon_course.designs.motor_strength`) to
``summary["sect3"]["motor_strength"]``.
"""
from __future__ import annotations

import math

from ..evaluation import controller_facts
from ..report import controller_json
from .experiments import AGGRESSIVE, aggressive_vs_acceptable, stability_boundary, sigma_w_tradeoff
from .figures import fig_3_1, fig_3_2, fig_3_2_motors, fig_sigma_w
from .motor_strength import LIMIT_SHARE, MOTORS, fig_3_1_scan, fig_3_1_settings, motor_runs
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
    runs = {m: motor_runs(p) for m, p in MOTORS.items()}
    strength = {}
    for m, p in MOTORS.items():
        scan = fig_3_1_scan(p)
        strength[m] = {"c_a": p.c_a, "disturbance_torque": round(p.k * p.d_step, 9),
                       **{n: {"stable_extended": r["stable_extended"], **r["summary"]} for n, r in runs[m].items()},
                       "fig_3_1_scan": {"unstable_settings": len(scan),
                                        "stay_up_at_limits": len(fig_3_1_settings(scan))}}
    strength["definitions"] = {
        "c_a": "motor torque constant [N m/A]; 'strong' is parameters.STRONG_MOTOR, designs torque-equivalent",
        "disturbance_torque": "k d [N m] of the 6 V disturbance",
        "runs": "as summary controllers' disturbance facts: 6 V, 10 s, nonlinear extended plant of that motor",
        "fig_3_1_scan": f"pole placements on designs.motor_strength's lambda x gamma grid that are linearly "
                        f"unstable with the IdHFDyn / that stay up 6 s from a 0.01 rad tilt with u at its "
                        f"limit in >= {LIMIT_SHARE:.0%} of the samples after 1 s"}
    ctx.summary["sect3"]["motor_strength"] = strength
    plt.close(fig_3_2_motors(ctx.figure_path("fig_3_2_motors"), runs=runs))
    for name, fn in (("fig_3_1", fig_3_1), ("fig_3_2", fig_3_2)):
        fig = fn(ctx.figure_path(name))
        plt.close(fig)
    fig = fig_sigma_w(ctx.figure_path("fig_3_sigma_w"),
                      rows=[{k: (float("nan") if v is None else v) for k, v in r.items()} for r in rows])
    plt.close(fig)
