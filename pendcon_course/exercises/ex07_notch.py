"""Exercise 07 · the notch weight for a spring at another frequency (notebook 07, Sect. V).

Each student's bar carries a spring of their own stiffness c [N/m] (drawn from the id: the
spring-mass frequency sqrt(c/m0) lies between 10 and 15 rad/s instead of the course's 17.3). The
student chooses the notch-like weight W_d(s) = w_d (s^2 + 2 w_s s + w_s^2)/(s^2 + 2 d_N w_s s + w_s^2)
(``w_s`` [rad/s], ``d_N`` [-], ``w_d`` [V]); the grader designs the course's H-infinity controller with
it on the student's bar plant (:func:`pendcon_course.oscillatory.hinf_notch`) and evaluates the three
Sect. V criteria on the student's spring plant (:func:`pendcon_course.oscillatory.criteria`):

* criterion 2 (the spring poles get a small positive damping, 0 < zeta <= 0.3) is required;
* criterion 3 (the spring's oscillation at maximum deflection almost completely rejected:
  rho = A_spring / A_friction <= 0.2, no fall, no growth) is required;
* criterion 1 (pendulum poles shifted by at most 25 %) is reported, not required: the course's own
  notch design does not meet it (its poles sit near the spring's frequency and the spring mass moves
  them: fact V.4, the README's table of departures), so requiring it would ask for more than the
  course itself shows.

The notch must also sit near the student's spring: |w_s / sqrt(c/m0) - 1| <= :data:`W_S_TOL`
(the paper: "w_s is close to the eigenfrequency of the spring-mass system").

What the notch's place does, measured on the course rig with d_N = 0.3, w_d = 400 V: the closed-loop
spring mode stays within 0.3 % of sqrt(c/m0), and its damping grows as w_s moves above it (spring
10 rad/s: zeta -0.008, 0.0001, 0.0085 for w_s = 0.9, 1.0, 1.1 sqrt(c/m0); 15 rad/s: 0.008, 0.020,
0.032) while the rejection gets worse (15 rad/s: rho 0.113 at 1.0, 0.185 at 1.1). A notch centred on
a soft spring (10.5 rad/s and below; 11 rad/s passes) damps it so little that, released at z_max, it
swings past its end stop (criterion 3 not fulfilled); a few per cent above the mode it passes. The
feedback names both sides of that trade-off.
"""
from __future__ import annotations

import numpy as np

from ..parameters import NOMINAL, PlantParameters
from ..robust.hinf import HinfError
from .checks import Feedback
from .grading import call, quiet, student_float
from .variant import rng

__all__ = ["EXERCISE", "spring_parameters", "check_notch_design", "W_S_TOL"]

EXERCISE = "ex07_notch"
W_S_TOL = 0.15
"""Largest relative distance [-] of w_s from the student's spring frequency sqrt(c/m0)."""


def spring_parameters(student_id: str | None = None) -> PlantParameters:
    """The course's parameters with the student's spring stiffness c [N/m] (sqrt(c/m0) in 10..15 rad/s)."""
    w = float(rng(student_id, EXERCISE).uniform(10.0, 15.0))
    return NOMINAL.with_(c=round(NOMINAL.m0 * w * w, 3))


def check_notch_design(func, student_id: str | None = None) -> Feedback:
    """``func(params) -> (w_s [rad/s], d_N [-], w_d [V])`` for the student's spring (module docstring)."""
    from ..oscillatory import criteria, hinf_notch, spring_frequency
    from ..oscillatory.notch import check_notch
    fb = Feedback("notch weight for your spring")
    p = spring_parameters(student_id)
    w0 = spring_frequency(p)
    got, ok = call(fb, func, p)
    if not ok:
        return fb
    try:
        w_s, d_N, w_d = got
    except (TypeError, ValueError):
        return fb.fail("return three numbers (w_s [rad/s], d_N [-], w_d [V])")
    vals = [student_float(fb, v, n) for v, n in ((w_s, "w_s"), (d_N, "d_N"), (w_d, "w_d"))]
    if None in vals:
        return fb
    try:
        w_s, d_N, w_d = check_notch(*vals)
    except ValueError as exc:
        return fb.fail(str(exc))
    if abs(w_s / w0 - 1) > W_S_TOL:
        if abs(w_s * 2 * np.pi / w0 - 1) <= W_S_TOL:
            return fb.fail(f"w_s = {w_s:.3g} looks like Hz: the weight's frequencies are in rad/s "
                           f"(your spring: {w0:.2f} rad/s)")
        if abs(w_s / spring_frequency(NOMINAL) - 1) <= 0.02:
            return fb.fail(f"w_s = {w_s:.3g} rad/s is the course's spring (c = {NOMINAL.c:g} N/m); yours has "
                           f"c = {p.c:g} N/m: compute sqrt(c/m0) from the parameters you are given")
        return fb.fail(f"w_s = {w_s:.3g} rad/s is not near your spring's frequency sqrt(c/m0) = {w0:.2f} rad/s "
                       f"(within {W_S_TOL:.0%})")
    try:
        with quiet():
            K = hinf_notch(w_s=w_s, d_N=d_N, w_d=w_d, params=p).K
    except HinfError as exc:
        return fb.fail(f"no H-infinity controller with this notch ({exc}): a very sharp or very high peak "
                       "w_d/d_N asks for more rejection than the loop can give")
    with quiet():
        c = criteria(K, p)
    fb.messages.append(f"on your spring plant (c = {p.c:g} N/m, sqrt(c/m0) = {w0:.2f} rad/s): pendulum pole "
                       f"shift {c['pole_shift']:.2f} (criterion 1: {c['criterion_1']}, reported only); spring "
                       f"damping {c['spring_damping']:.3f} (criterion 2: {c['criterion_2']}); rho = "
                       f"{c['rho']:.3f} (criterion 3: {c['criterion_3']})")
    if c["falls"]:
        return fb.fail("the pendulum falls after the spring is released")
    if not c["criterion_2"]:
        if c["spring_damping"] <= 0:
            return fb.fail("the spring mode is not damped (zeta <= 0): the loop pumps energy into the "
                           f"spring. Its closed-loop frequency is {c['spring_frequency']:.2f} rad/s; on this "
                           "plant a notch at or below it undamps it, one a few per cent above it damps it")
        return fb.fail("the spring mode is damped more than 'small' (zeta > 0.3)")
    if c["exceeds_end_stop"]:
        return fb.fail(f"released at z_max = {p.z_max:g} m the spring swings past its end stop (|z| up "
                       f"to {c['z_peak']:.4f} m): its mode is damped too little (zeta = "
                       f"{c['spring_damping']:.4f}). A notch centred on the mode adds almost no damping "
                       "there; moving w_s a few per cent above the mode damps it more (at some cost in "
                       "rejection, rho)")
    if c["criterion_3"] != "fulfilled":
        return fb.fail(f"criterion 3 is {c['criterion_3']}: the spring's share of phi is {c['rho']:.2f} of the "
                       "friction oscillation (<= 0.2 needed): raise the notch's weight w_d (its peak is w_d/d_N) "
                       "or sharpen it (smaller d_N)")
    fb.messages.append("criteria 2 and 3 hold on your spring plant")
    return fb
