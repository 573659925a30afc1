"""The robust part of the ``report`` command: H-infinity and mu controllers, their facts, Fig. 4.2-4.5.

Adds ``hinf`` and ``mu`` to ``controllers.json`` (u = K y, inputs delta, phi) and to
``summary.json`` their :func:`pendcon_course.evaluation.controller_facts` plus a ``robust`` entry:
synthesis numbers (gamma, sweep-verified norm, time; D-K history), the T_i roll-off, the all-pass
degradation (the 6 V disturbance with and without G_el, T_A = 4 ms) and the mu peaks (RS, NP, RP)
against the uncertainty set G (1 + W_Delta Delta).
"""
from __future__ import annotations

from ..evaluation import controller_facts
from ..report import controller_json
from .analysis import disturbance_metrics, rolloff
from .design import hinf_design, mu_design, robustness
from .plots import fig_4_2, fig_4_3, fig_4_4, fig_4_5, fig_w_delta

__all__ = ["contribute", "robust_facts"]


def _jsonable_settings(s):
    """A copy of a design's settings (plain numbers, strings, lists and dicts only)."""
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in s.items()}


def robust_facts(design, rob) -> dict:
    """The robust-specific facts of one design (JSON-able)."""
    ext = disturbance_metrics(design.K, "extended", 3.0)[1]
    allp = disturbance_metrics(design.K, "allpass", 3.0)[1]
    info = design.info
    out = {"ti_rolloff_db_per_decade": rolloff(design.K),
           "mu": {k: {"peak": rob[k]["peak"], "peak_frequency": rob[k]["peak_frequency"]}
                  for k in ("RS", "NP", "RP")},
           "allpass_degradation": {"extended": ext, "allpass": allp,
                                   "peak_phi_ratio": allp["peak_phi"] / ext["peak_phi"],
                                   "definition": "6 V disturbance for 3 s, nonlinear plant with the "
                                                 "limit; allpass adds G_el with T_A = 4 ms"},
           "controller_order": design.K.nstates,
           "fastest_controller_pole": float(abs(design.K.poles()).max()) if design.K.nstates else 0.0}
    if "gamma" in info:
        out["synthesis"] = {"gamma": info["gamma"], "gamma_opt": info["gamma_opt"],
                            "norm_frequency_sweep": info["norm_sweep"], "seconds": info["seconds"]}
    else:
        out["synthesis"] = {"mu_peak": info["mu_peak"], "iterations": info["iterations"],
                            "stop": info["stop"], "order_full": info["order_full"],
                            "seconds": info["seconds"],
                            "history": [{k: h[k] for k in ("iteration", "gamma", "mu_peak", "stable",
                                                          "d_orders")} for h in info["history"]]}
    return out


def contribute(ctx) -> None:
    """Add hinf and mu (controllers, facts, figures) to the report context ``ctx``."""
    import matplotlib.pyplot as plt
    hinf = hinf_design()
    mu = mu_design()
    robs = {}
    for d in (hinf, mu):
        ctx.controllers[d.name] = controller_json(d.K, _jsonable_settings(d.settings))
        ctx.objects[d.name] = d.K
        facts = controller_facts(d.K, "double")
        robs[d.name] = robustness(d.K)
        facts["robust"] = robust_facts(d, robs[d.name])
        ctx.summary["controllers"][d.name] = facts
    comp = {}
    for name, label in (("pole_placement", "pole placement"), ("h2", "H2")):
        if name in ctx.objects:
            comp[label] = ctx.objects[name]
    if len(comp) < 2:   # the designs part did not run: build them here
        from ..designs import h2, pole_placement
        comp = {"pole placement": pole_placement().K, "H2": h2().K}
    comp["H-infinity"] = hinf.K
    figs = [fig_4_2(comp, ctx.figure_path("fig_4_2")),
            fig_4_3(hinf.K, ctx.figure_path("fig_4_3"), others={"H2": comp["H2"]}),
            fig_4_4(hinf.K, mu.K, ctx.figure_path("fig_4_4")),
            fig_4_5({"H-infinity": robs["hinf"], "mu": robs["mu"]}, ctx.figure_path("fig_4_5")),
            fig_w_delta(path=ctx.figure_path("fig_4_w_delta"))]
    for f in figs:
        plt.close(f)
