"""Sect. IV claims: H-infinity against H2, the T_i roll-off, the all-pass, the mu controller.

Controllers: the rig's H-infinity (Fig. 4.1 weights of the context's tuning, designed on the rig's
extended linear model), its mu controller (D-K iteration against G (1 + W_Delta Delta) covering the
all-pass G_el, T_A = 4 ms), the H2 of the Sect. III pair (:func:`.sect3.lq_h2_pair`) and pole placement
lambda = 0.5. Runs as in :mod:`.sect3` (6 V, nonlinear extended plant, 10 s); ``allpass`` adds G_el.
IAE = integral of |phi - pi| dt over the 10 s run [rad s]; drift as
:func:`pendcon_course.facts.context.drift`. mu peaks: upper bound on 1e-2..1e5 rad/s
(:func:`pendcon_course.robust.design.robustness`, the mu design's performance weights).
"""
from __future__ import annotations

from .registry import claim
from .sect3 import _pp, lq_h2_pair

PAPER_SLOPES = {"pole_placement": -40.0, "h2": -60.0, "hinf": -80.0}
"""The paper's T_i roll-offs [dB/decade] (Fig. 4.2)."""
SLOPE_TOL = 5.0
"""|measured - paper| [dB/decade] that still counts as the paper's slope."""
SAME = 1.5
"""'approximately the same' / 'only mildly degraded': within this factor [-]."""
SETTLE_FLOOR = 0.1
"""[s] H-infinity's settling time is taken as at least this in the ratio (it may never leave the band)."""
DRIFT_MAX = 0.01
"""Largest drift [rad] (range of the 1 s moving average after settling) that counts as none."""


def _hinf_run(ctx, plant="extended"):
    return ctx.disturbance("hinf", ctx.hinf().K, plant)


def _mu_run(ctx, plant="extended"):
    return ctx.disturbance("mu", ctx.mu().K, plant)


def _short(m):
    return {k: m[k] for k in ("survives", "peak_phi", "settling_time", "iae", "drift", "fell_at")}


@claim("IV.1", "The H-infinity controller rejects the 6 V disturbance considerably better than the H2 "
               "controller.",
       "6 V runs: H-infinity survives with a smaller peak |phi - pi| than the H2 of the Sect. III pair and "
       "settles (0.05 rad) earlier; H2 falling or not settling counts as worse.")
def hinf_beats_h2(ctx):
    hm = _hinf_run(ctx)
    h2m = lq_h2_pair(ctx)["h2"]
    if not hm["survives"] or hm["settling_time"] is None:
        return False, {"hinf": _short(hm)}
    better = (h2m is None or not h2m["survives"] or h2m["settling_time"] is None
              or (hm["peak_phi"] < h2m["peak_phi"] and hm["settling_time"] < h2m["settling_time"]))
    return bool(better), {"hinf": _short(hm), "h2": None if h2m is None else _short(h2m)}


@claim("IV.2", "T_i rolls off at 80 dB/decade with H-infinity, 60 with H2 and 40 with pole placement.",
       f"Least-squares slope of 20 log10 |T_i| over 1e3..1e4 rad/s on the mechanics alone (evaluation): "
       f"each within {SLOPE_TOL:g} dB/decade of the paper's -40 (pole placement lambda = 0.5), -60 (H2 "
       f"of the pair), -80 (H-infinity).")
def rolloff(ctx):
    Ks = {"pole_placement": _pp(ctx, 0.5, 0.05), "h2": ctx.h2(lq_h2_pair(ctx)["r_base"]).K,
          "hinf": ctx.hinf().K}
    slopes = {n: (None if K is None else ctx.rolloff(K)) for n, K in Ks.items()}
    holds = all(s is not None and abs(s - PAPER_SLOPES[n]) <= SLOPE_TOL for n, s in slopes.items())
    return bool(holds), {"slopes_db_per_decade": slopes, "paper": PAPER_SLOPES, "tolerance": SLOPE_TOL}


@claim("IV.3", "The all-pass before the amplifier degrades the performance of the H-infinity controller.",
       f"H-infinity on the extended plant with G_el (T_A = 4 ms): unstable, falls under 6 V, or its IAE is "
       f"more than {SAME:g} x that without G_el.")
def allpass_degrades_hinf(ctx):
    K = ctx.hinf().K
    nom, allp = _hinf_run(ctx), _hinf_run(ctx, "allpass")
    stable = ctx.max_real(K, "allpass") < -1e-6
    ratio = (allp["iae"] / nom["iae"]) if (allp["iae"] is not None and nom["iae"]) else None
    holds = (not stable) or (not allp["survives"]) or (ratio is not None and ratio > SAME)
    return bool(holds), {"stable_allpass": stable, "extended": _short(nom), "allpass": _short(allp),
                         "iae_ratio": ratio}


@claim("IV.4", "The mu controller has approximately the same performance for the nominal plant as the "
               "H-infinity controller.",
       f"6 V runs on the extended plant: mu survives, its IAE and its settling time are each within "
       f"{SAME:g} x H-infinity's (whose settling time counts as at least {SETTLE_FLOOR:g} s), and it does not drift after settling (drift <= {DRIFT_MAX:g} rad).")
def mu_like_hinf(ctx):
    hm, mm = _hinf_run(ctx), _mu_run(ctx)
    nums = {"hinf": _short(hm), "mu": _short(mm), "drift_max": DRIFT_MAX}
    if not (mm["survives"] and hm["survives"]) or mm["settling_time"] is None or hm["settling_time"] is None:
        return False, nums
    iae = mm["iae"] / hm["iae"]
    ts = mm["settling_time"] / max(hm["settling_time"], SETTLE_FLOOR)
    drift_ok = mm["drift"] is not None and mm["drift"] <= DRIFT_MAX
    nums |= {"iae_ratio": iae, "settling_ratio": ts}
    return bool(iae <= SAME and ts <= SAME and drift_ok), nums


@claim("IV.5", "The mu controller's performance is only mildly degraded by the all-pass.",
       f"mu on the extended plant with G_el: stable, survives 6 V, IAE within {SAME:g} x its IAE without G_el.")
def mu_mild(ctx):
    K = ctx.mu().K
    nom, allp = _mu_run(ctx), _mu_run(ctx, "allpass")
    stable = ctx.max_real(K, "allpass") < -1e-6
    ratio = (allp["iae"] / nom["iae"]) if (allp["iae"] is not None and nom["iae"]) else None
    return bool(stable and allp["survives"] and ratio is not None and ratio <= SAME), {
        "stable_allpass": stable, "extended": _short(nom), "allpass": _short(allp), "iae_ratio": ratio}


@claim("IV.6", "The mu controller has robust performance for every plant of the set G (1 + W_Delta Delta).",
       "Peak over frequency of the mu upper bound of the full structure (RP) of the mu loop <= 1.")
def mu_rp(ctx):
    rob = ctx.robustness("mu")
    return bool(rob["stable"] and rob["RP"]["peak"] <= 1.0), {
        "rp_peak": rob["RP"]["peak"], "rp_peak_frequency": rob["RP"]["peak_frequency"],
        "rs_peak": rob["RS"]["peak"], "np_peak": rob["NP"]["peak"],
        "dk_iterations": ctx.mu().info.get("iterations")}


@claim("IV.7", "Fig. 4.5: the mu controller's robust stability and robust performance are clearly better "
               "than the H-infinity controller's.",
       "RS and RP peaks of mu below H-infinity's (same uncertainty set and weights), and mu robustly "
       "stable (RS peak < 1).")
def fig_4_5(ctx):
    rh, rm = ctx.robustness("hinf"), ctx.robustness("mu")
    nums = {"hinf": {k: rh[k]["peak"] for k in ("RS", "NP", "RP")},
            "mu": {k: rm[k]["peak"] for k in ("RS", "NP", "RP")}}
    holds = rm["RS"]["peak"] < min(1.0, rh["RS"]["peak"]) and rm["RP"]["peak"] < rh["RP"]["peak"]
    return bool(holds), nums
