"""The Sect. V part of ``python -m pendcon_course report`` (see :mod:`pendcon_course.report`).

Adds ``pole_placement_bar``, ``h2_bar``, ``hinf_bar`` and ``hinf_notch`` (designed on ``up_up_bar``)
to ``controllers.json``, keeps each StateSpace in ``ctx.objects``, adds to ``summary.json`` each
controller's :func:`pendcon_course.evaluation.controller_facts` (``config="bar"``: stability on the
spring plant, spring-pole damping, ...) with the three Sect. V criteria under ``"sect5"``
(:func:`pendcon_course.oscillatory.criteria.criteria`), a table ``summary["sect5"]``, and writes
``fig_5_1.png``, ``fig_5_2.png`` and ``fig_5_3.png``.
"""
from __future__ import annotations

from ..evaluation import controller_facts
from ..report import controller_json
from .criteria import ALMOST_COMPLETE, MODERATE_SHIFT, SMALL_DAMPING, criteria
from .designs import sect5_designs
from .figures import fig_5_1, fig_5_2, fig_5_3

__all__ = ["contribute", "criteria_table"]


def criteria_table(designs: dict) -> dict:
    """{name: criteria(K)} for a dict of Designs."""
    return {name: criteria(d.K) for name, d in designs.items()}


def contribute(ctx) -> None:
    """Add the Sect. V controllers, their facts, the criteria and Fig. 5.1-5.3 to ``ctx``."""
    import matplotlib.pyplot as plt
    designs = sect5_designs()
    table = criteria_table(designs)
    for name, d in designs.items():
        ctx.controllers[name] = controller_json(d.K, d.settings)
        ctx.objects[name] = d.K
        facts = controller_facts(d.K, "bar")
        facts["sect5"] = table[name]
        ctx.summary["controllers"][name] = facts
    ctx.summary["sect5"] = {
        "criteria": table,
        "synthesis_seconds": {n: d.info.get("seconds") for n, d in designs.items() if "seconds" in d.info},
        "definitions": {
            "criterion_1": f"largest |s_spring - s_bar|/|s_bar| of the pendulum poles (|s| < 100 rad/s) "
                           f"<= {MODERATE_SHIFT}",
            "criterion_2": f"spring-pole damping in (0, {SMALL_DAMPING}]",
            "criterion_3": f"rho = A_spring / A_friction <= {ALMOST_COMPLETE}: fulfilled, <= 1: partially; "
                           "A_spring = z_max |phi/z| at the spring mode in the nonlinear run released "
                           "from z_max, A_friction = the Coulomb-friction oscillation of the same loop"}}
    figs = (("fig_5_1", lambda p: fig_5_1({k: designs[k].K for k in ("h2_bar", "hinf_notch", "hinf_bar")},
                                          path=p)),
            ("fig_5_2", lambda p: fig_5_2(designs["h2_bar"].K, path=p)),
            ("fig_5_3", lambda p: fig_5_3(designs["hinf_notch"].K, path=p)))
    for name, fn in figs:
        plt.close(fn(ctx.figure_path(name)))
