"""Sect. V claims: the spring-mass disturbance and the three criteria.

Controllers designed on the bar plant (both masses fixed) of the rig, met by the spring plant
(:mod:`pendcon_course.oscillatory`): pole placement, H2, H-infinity with a constant W_d
(``hinf_bar``), H-infinity with the notch W_d (``hinf_notch``), settings from the context's tuning.
Criteria as :func:`pendcon_course.oscillatory.criteria.criteria`: 1. the pendulum poles shift by at
most 25 %; 2. the spring poles get a damping in (0, 0.3]; 3. rho = A_spring / A_friction: <= 0.2
fulfilled, <= 1 partially (A_spring: phi's spring-frequency amplitude after a release from z_max).
"""
from __future__ import annotations

from .registry import claim

HALF = 0.5
"""'suppresses' the oscillation against pole placement: A_spring at most this share of pole placement's."""


def _c(ctx, name):
    c = ctx.criteria(name)
    return {k: c[k] for k in ("pole_shift", "criterion_1", "spring_damping", "criterion_2",
                              "phi_spring_amplitude", "friction_amplitude", "rho", "criterion_3", "falls")}


@claim("V.1", "The H2 controller fails criterion 2: the spring poles get a negative damping, the oscillation "
              "grows and the pendulum falls.",
       "h2_bar on the spring plant: spring-pole damping < 0 (criterion 2 not met).")
def h2_unstable(ctx):
    c = _c(ctx, "h2_bar")
    return bool(c["spring_damping"] < 0), c


@claim("V.2", "The pole placement controller fulfils criteria 1 and 2 but not 3.",
       "pole_placement_bar: criteria 1 and 2 met, criterion 3 'partially' or 'not fulfilled'.")
def pp_misses_3(ctx):
    c = _c(ctx, "pole_placement_bar")
    return bool(c["criterion_1"] and c["criterion_2"] and c["criterion_3"] != "fulfilled"), c


@claim("V.3", "The H-infinity controller (constant W_d) fulfils criteria 1 and 2, criterion 3 only to some "
              "extent.",
       "hinf_bar: criteria 1 and 2 met, criterion 3 'partially'.")
def hinf_partial(ctx):
    c = _c(ctx, "hinf_bar")
    return bool(c["criterion_1"] and c["criterion_2"] and c["criterion_3"] == "partially"), c


@claim("V.4", "The H-infinity controller with the notch weight W_d meets all three criteria and the loop "
              "with the spring is stable.",
       "hinf_notch: criteria 1, 2 met and criterion 3 'fulfilled'.")
def notch_all(ctx):
    c = _c(ctx, "hinf_notch")
    return bool(c["criterion_1"] and c["criterion_2"] and c["criterion_3"] == "fulfilled"), c


@claim("V.5", "With the notch weight the spring oscillations are almost completely suppressed, where pole "
              "placement leaves them.",
       f"A_spring of hinf_notch at most {HALF:g} x A_spring of pole_placement_bar (same release from z_max).")
def notch_halves(ctx):
    a_n = ctx.criteria("hinf_notch")["phi_spring_amplitude"]
    a_p = ctx.criteria("pole_placement_bar")["phi_spring_amplitude"]
    ratio = a_n / a_p if a_p and a_p == a_p else None
    return bool(ratio is not None and ratio <= HALF), {"a_spring_notch": a_n, "a_spring_pole_placement": a_p,
                                                       "ratio": ratio}
