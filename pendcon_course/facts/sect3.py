"""Sect. III claims: pole placement, LQ and H2 against the IdHFDyn and the 6 V input disturbance.

Plants: :func:`pendcon_course.evaluation.evaluation_plants` of the rig (``nominal``: mechanics, PWM
lag, limit; ``extended``: plus the identified IdHFDyn). Stability: eigenvalues of the linearised loop
(Re < -1e-6 1/s). Disturbance: 6 V from t = 0 on the nonlinear extended plant with friction and the
+-10 V limit, 10 s at 1 ms; falls = |phi - pi| > 1 rad; settling time = the last instant outside
0.05 rad (:mod:`pendcon_course.evaluation`).

The "large r" LQ and its H2 (the paper uses one r for both) are taken as a pair: the r values and LQ
differentiator ratios of the context's :class:`~pendcon_course.facts.context.Tuning` are tried in
order and the first pair with which the LQ is stable, stays up from a tilt and falls under 6 V while
the H2 survives is reported (else the first with a falling LQ, else the first tried).
"""
from __future__ import annotations

import numpy as np

from ..designs.h2 import H2_DEFAULTS
from ..designs.motor_strength import LIMIT_SHARE, fig_3_1_scan, fig_3_1_settings
from ..evaluation import nyquist_distance
from ..linearize import pole_zero_structure
from .registry import claim

SIGMA_W_LARGE = 1e-5
"""sigma_w [N^2 m^2 s] of the "large" end of the H2 trade-off (the course's scan: unstable from here)."""
SIGMA_W_SMALL = 1e-10
"""sigma_w [N^2 m^2 s] of the "small" end."""
SLOW = 1.0
"""Settling time [s] from which a return counts as 'a rather long time'."""


def _pp(ctx, lam, gamma):
    try:
        return ctx.pole_placement(lam, gamma).K
    except ValueError:
        return None


@claim("III.1", "Pole placement with lambda = 1, gamma = 0.05 works well in the simulation but the real "
                "closed loop is unstable; with the IdHFDyn it is unstable in the simulation too.",
       "lambda = 1, gamma = 0.05: the linearised loop is stable on the nominal plant and unstable on the "
       "extended plant.")
def aggressive(ctx):
    K = _pp(ctx, 1.0, 0.05)
    if K is None:
        return False, {"designable": False}
    nom, ext = ctx.max_real(K, "nominal"), ctx.max_real(K, "extended")
    return bool(nom < -1e-6 and ext >= -1e-6), {"max_real_nominal": nom, "max_real_extended": ext}


@claim("III.2", "An acceptable controller is obtained for lambda = 0.5, gamma = 0.05.",
       "lambda = 0.5, gamma = 0.05: stable on the extended plant and holds the pendulum up for 5 s from a "
       "0.01 rad tilt (nonlinear extended plant).")
def acceptable(ctx):
    K = _pp(ctx, 0.5, 0.05)
    if K is None:
        return False, {"designable": False}
    ext = ctx.max_real(K, "extended")
    up = ctx.tilted("pp0.5", K)
    return bool(ext < -1e-6 and up), {"max_real_extended": ext, "stays_up_from_tilt": up}


@claim("III.3", "Fig. 3.1: at the stability limit the linearised loop is unstable but the nonlinear one "
                "stays up, the control oscillating between its limits.",
       f"Pole placements on the grid lambda 0.5..1.5 x gamma 0.03..0.15 (designs.motor_strength): some "
       f"setting is linearly unstable with the IdHFDyn, holds the pendulum up for 6 s from a 0.01 rad tilt, "
       f"and has u at its limit in >= {LIMIT_SHARE:.0%} of the samples after 1 s.")
def fig_3_1(ctx):
    rows = ctx.memo("fig31", lambda: fig_3_1_scan(ctx.params))
    good = fig_3_1_settings(rows)
    best = max(good, key=lambda r: r["share_at_limit"]) if good else None
    return bool(good), {"unstable_settings": len(rows), "stay_up_at_limits": len(good),
                        "example": None if best is None else {k: best[k] for k in
                                                              ("lambda", "gamma", "max_real_pole",
                                                               "share_at_limit")}}


@claim("III.4", "For a large r the LQ closed-loop poles are the stable poles of the plant and the "
                "mirrored unstable ones, as with the pole placement.",
       "The LQ state feedback with the r of the LQ/H2 pair (q_e = 0.5): its four fastest closed-loop poles "
       "lie within 5 % of -omega_1, -omega_1, -omega_2, -omega_2.")
def lq_mirrored(ctx):
    from ..designs.lq import LQ_DEFAULTS, lq_gain
    r = lq_h2_pair(ctx)["r"]
    _, poles = lq_gain(r, LQ_DEFAULTS["q_e"], "double", ctx.params)
    pz = pole_zero_structure(ctx.params)
    fast = np.sort(np.abs(poles))[-4:]
    target = np.sort([pz.omega_1, pz.omega_1, pz.omega_2, pz.omega_2])
    dev = float(np.max(np.abs(fast - target) / target))
    left = bool(np.all(poles.real < 0))
    return bool(dev <= 0.05 and left), {"r": r, "largest_relative_deviation": dev,
                                        "omega_1": pz.omega_1, "omega_2": pz.omega_2,
                                        "pole_magnitudes": fast.tolist()}


def lq_h2_pair(ctx) -> dict:
    """The large-r LQ/H2 pair of the module docstring, with both runs' numbers."""
    def find():
        tried = []
        for rb in ctx.tuning.lq_r:
            try:
                Kh = ctx.h2(rb).K
                h2m = ctx.disturbance(("h2", rb), Kh)
                h2_stable = ctx.max_real(Kh, "extended") < -1e-6
            except ValueError:
                h2m, h2_stable = None, False
            for g in ctx.tuning.lq_gammas:
                try:
                    K = ctx.lq(rb, g).K
                except ValueError:
                    continue
                stable = ctx.max_real(K, "extended") < -1e-6
                lqm = ctx.disturbance(("lq", rb, g), K)
                up = ctx.tilted(("lq", rb, g), K) if stable else False
                row = {"r_base": rb, "r": ctx.r_equivalent(rb), "lq_gamma": g, "lq_stable_extended": stable,
                       "lq_stays_up_from_tilt": up, "lq": lqm, "h2_stable_extended": h2_stable, "h2": h2m}
                row["lq_falls"] = bool(stable and up and not lqm["survives"])
                row["h2_survives"] = bool(h2_stable and h2m is not None and h2m["survives"])
                tried.append(row)
        best = (next((t for t in tried if t["lq_falls"] and t["h2_survives"]), None)
                or next((t for t in tried if t["lq_falls"]), None) or tried[0])
        return {**best, "pairs_tried": len(tried)}
    return ctx.memo("lq_h2_pair", find)


@claim("III.5", "The LQ controller stabilizes the inverted pendulum but is not able to reject the 6 V "
                "disturbance: the pendulum falls.",
       "A large-r LQ (the pair of this module's docstring): stable on the extended plant, holds the pendulum "
       "up from a 0.01 rad tilt, and falls (|phi - pi| > 1 rad) under 6 V within 10 s.")
def lq_falls(ctx):
    p = lq_h2_pair(ctx)
    return p["lq_falls"], {k: p[k] for k in ("r_base", "r", "lq_gamma", "lq_stable_extended",
                                             "lq_stays_up_from_tilt", "pairs_tried")} | {
        "fell_at": p["lq"]["fell_at"], "peak_phi": p["lq"]["peak_phi"]}


@claim("III.6", "The H2 controller defeats the 6 V disturbance but needs a rather long time to bring the "
                "pendulum back.",
       f"The H2 with the same r (sigma_w = {H2_DEFAULTS['sigma_w']:g}): stable on the extended plant, "
       f"survives 6 V for 10 s and returns into 0.05 rad before the last second, after at least {SLOW:g} s.")
def h2_slow(ctx):
    p = lq_h2_pair(ctx)
    m = p["h2"] or {}
    ts = m.get("settling_time")
    holds = bool(p["h2_survives"] and ts is not None and ts >= SLOW)
    return holds, {"r": p["r"], "stable_extended": p["h2_stable_extended"], "survives": m.get("survives"),
                   "peak_phi": m.get("peak_phi"), "settling_time": ts}


@claim("III.7", "Of the three Sect. III controllers, H2 rejects the constant disturbance best.",
       "6 V runs: the H2 of the pair survives with a smaller peak |phi - pi| than pole placement "
       "(lambda = 0.5) and the LQ of the pair, each of which either falls or peaks higher.")
def h2_best(ctx):
    p = lq_h2_pair(ctx)
    K = _pp(ctx, 0.5, 0.05)
    ppm = ctx.disturbance("pp0.5", K) if K is not None else None
    h2m, lqm = p["h2"], p["lq"]
    if not p["h2_survives"]:
        return False, {"h2_survives": False}

    def worse(m):
        return m is None or not m["survives"] or m["peak_phi"] > h2m["peak_phi"]
    return bool(worse(ppm) and worse(lqm)), {
        "h2_peak_phi": h2m["peak_phi"],
        "pole_placement": None if ppm is None else {k: ppm[k] for k in ("survives", "peak_phi", "fell_at")},
        "lq": {k: lqm[k] for k in ("survives", "peak_phi", "fell_at")}}


@claim("III.8", "sigma_w trades the IdHFDyn against the Nyquist curve: large sigma_w behaves like the LQ "
                "(nice Nyquist curve) but is sensitive to the IdHFDyn; small sigma_w is insensitive to it "
                "but the Nyquist curve degrades.",
       f"H2 with the pair's r: sigma_w = {SIGMA_W_LARGE:g} is unstable on the extended plant; "
       f"sigma_w = {SIGMA_W_SMALL:g} is stable on it; the Nyquist distance min |1 + L_i| on the nominal "
       f"plant is at least twice as large for the large sigma_w as for the small one.")
def sigma_w_tradeoff(ctx):
    rb = lq_h2_pair(ctx)["r_base"]
    out = {}
    for tag, s in (("large", SIGMA_W_LARGE), ("small", SIGMA_W_SMALL)):
        try:
            K = ctx.h2(rb, s).K
        except ValueError:
            return False, {f"{tag}_designable": False}
        out[f"{tag}_max_real_extended"] = ctx.max_real(K, "extended")
        out[f"{tag}_nyquist_distance"] = nyquist_distance(K, ctx.plants["nominal"])[0]
    holds = (out["large_max_real_extended"] >= -1e-6 and out["small_max_real_extended"] < -1e-6
             and out["large_nyquist_distance"] >= 2 * out["small_nyquist_distance"])
    return bool(holds), {"sigma_w_large": SIGMA_W_LARGE, "sigma_w_small": SIGMA_W_SMALL, **out}
