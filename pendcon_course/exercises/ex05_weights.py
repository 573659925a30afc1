"""Exercise 05 · weights that meet a specification (notebook 05, Sect. IV).

The student chooses the mixed-sensitivity weights (:class:`pendcon_course.robust.weights.HinfWeights`)
for a specification drawn from their id; the grader runs the course's H-infinity synthesis
(:func:`pendcon_course.robust.design.hinf_design`, Fig. 4.1 on the extended design plant) with the
student's weights and checks the closed-loop facts on the course's evaluation plants:

1. stable on the extended plant (mechanics, PWM lag, the IdHFDyn identified from ``data/``);
2. stable with the all-pass G_el(s) = (1 - T_A s)/(1 + T_A s) before the amplifier, T_A from the
   specification [s];
3. the 6 V input disturbance (nonlinear run, friction, +-10 V limit, 3 s at 1 ms): the pendulum
   survives, peak |phi - pi| <= ``peak_phi`` [rad] and peak |u| <= ``peak_u`` [V].

The exercise starts from :data:`START_WEIGHTS`, a slow set (the course's Sect. IV defaults before they
were retuned to the paper's facts): on the course rig their peak angle, 0.127 rad at 8.77 V, is above
every variant's bound (0.075-0.10 rad), and they stay stable with the all-pass only up to T_A = 3.56 ms,
so the student has to move them. (The course's retuned defaults ``DEFAULT_WEIGHTS`` reject the
disturbance far better, 0.015 rad, but are stable with the all-pass only up to 2.26 ms, the paper's
point that the all-pass degrades the H-infinity controller; they are refused as an answer.)

What moves what, measured on the course rig (W_d 30-400, k2 1.5e3-4e4, w_N 3-80 rad/s): a larger W_d
lowers both the peak angle and the peak voltage (the rejection is faster and overshoots less); a
larger W2 level k2 lowers the peak angle but shortens the all-pass the loop takes (k2 1.2e4 -> 3e3 at
w_N 40 rad/s and W_d 100: 2.97 -> 4.31 ms); a higher corner w_N lowers the peak voltage. So every
variant is reachable with a low k2 and a large W_d: ``START_WEIGHTS.with_(w_N=40, k2=3e3, W_d=200)``
gives 0.050 rad, 6.66 V and is stable with the all-pass up to 4.48 ms.
"""
from __future__ import annotations

import numpy as np

from ..evaluation import evaluation_plants, is_stable
from ..robust.hinf import HinfError
from ..robust.weights import DEFAULT_WEIGHTS, HinfWeights, check_weights
from .checks import Feedback
from .grading import call, quiet
from .variant import rng

__all__ = ["EXERCISE", "START_WEIGHTS", "specification", "closed_loop_facts", "check_weights_meet_spec"]

EXERCISE = "ex05_weights"
T_RUN = 3.0
"""Length [s] of the disturbance run."""
START_WEIGHTS = DEFAULT_WEIGHTS.with_(k1=400.0, W_d=30.0, k2=1.2e4, w_N=10.0)
"""Where the student starts: a slow mixed-sensitivity set (k1 400, W_d 30 V, k2 1.2e4 V/rad,
w_N 10 rad/s; the rest as DEFAULT_WEIGHTS), the course's Sect. IV defaults before their retune."""


def specification(student_id: str | None = None) -> dict:
    """The student's specification: ``peak_phi`` [rad], ``peak_u`` [V], ``T_A`` [s], ``d`` [V]."""
    g = rng(student_id, EXERCISE)
    return {"peak_phi": round(float(g.uniform(0.075, 0.10)), 3),
            "peak_u": round(float(g.uniform(8.0, 8.8)), 1),
            "T_A": round(float(g.uniform(0.002, 0.004)), 4),
            "d": 6.0}


def closed_loop_facts(K, spec: dict) -> dict:
    """The facts the grader checks, for a controller u = K y (CONTRACT sign).

    Keys: ``stable_extended``, ``stable_allpass`` (bool), ``survives`` (bool), ``peak_phi`` [rad],
    ``peak_u`` [V] (commanded, controller output plus d).
    """
    from ..robust.analysis import disturbance_metrics
    plants = evaluation_plants()
    with quiet():
        ext = is_stable(K, plants["extended"])
        ap = is_stable(K, plants["extended"].with_(allpass=spec["T_A"]))
        _, m = disturbance_metrics(K, "extended", t_final=T_RUN, d=spec["d"])
    return {"stable_extended": bool(ext), "stable_allpass": bool(ap), "survives": bool(m["survives"]),
            "peak_phi": float(m["peak_phi"]), "peak_u": float(m["peak_u"])}


def check_weights_meet_spec(func, student_id: str | None = None) -> Feedback:
    """``func(spec) -> HinfWeights`` (or a dict of its fields): the weights for this specification.

    Synthesises the course's H-infinity controller with them and checks the specification (module
    docstring); the feedback says which fact failed and which weight moves it.
    """
    from ..robust.design import hinf_design
    fb = Feedback("H-infinity weights meet the specification")
    spec = specification(student_id)
    got, ok = call(fb, func, dict(spec))
    if not ok:
        return fb
    if isinstance(got, dict):
        try:
            got = HinfWeights(**got)
        except TypeError as exc:
            return fb.fail(f"a dict of weights must use HinfWeights' names (k1, w_N1, w_N2, w_Z1, k2, w_N, "
                           f"W_d): {exc}")
    if not isinstance(got, HinfWeights):
        return fb.fail(f"return a HinfWeights (e.g. START_WEIGHTS.with_(W_d=...)), got {type(got).__name__}")
    try:
        check_weights(got)
    except ValueError as exc:
        return fb.fail(str(exc))
    if got == DEFAULT_WEIGHTS:
        return fb.fail("these are the course's own Sect. IV defaults (DEFAULT_WEIGHTS): start from "
                       "START_WEIGHTS and find weights of your own")
    if not got.w_N1 < got.w_Z1 < got.w_N2:
        return fb.fail(f"w1^-1 dips between its poles only if w_N1 < w_Z1 < w_N2 [rad/s]; got w_N1 = "
                       f"{got.w_N1:g}, w_Z1 = {got.w_Z1:g}, w_N2 = {got.w_N2:g}")
    try:
        with quiet():
            K = hinf_design(got).K
    except HinfError as exc:
        return fb.fail(f"no H-infinity controller for these weights ({exc}). A tiny k1 asks |S_o| for more "
                       "than the unstable plant allows (W1's level is 1/k1: gamma grows as 1/k1); a W2 corner "
                       "w_N far above the loop's bandwidth (1e5 rad/s) leaves the design degenerate")
    f = closed_loop_facts(K, spec)
    fb.messages.append(f"your controller: stable on the extended plant {f['stable_extended']}, with the "
                       f"all-pass T_A = {spec['T_A'] * 1e3:.1f} ms {f['stable_allpass']}; under {spec['d']:g} V: "
                       f"survives {f['survives']}, peak |phi - pi| = {f['peak_phi']:.3f} rad (spec <= "
                       f"{spec['peak_phi']}), peak |u| = {f['peak_u']:.2f} V (spec <= {spec['peak_u']})")
    if not f["stable_extended"]:
        return fb.fail("unstable on the extended plant: the controller does not roll off before the IdHFDyn; "
                       "lower the W2 corner w_N or its level k2")
    if not f["survives"]:
        return fb.fail("the pendulum falls under the disturbance: weigh the disturbance path G S_o harder "
                       "(a larger W_d) or tighten S_o (a smaller k1)")
    if f["peak_phi"] > spec["peak_phi"]:
        return fb.fail("the peak angle is above the specification: a larger W_d (the disturbance weight) or a "
                       "smaller k1 (tighter S_o) rejects the disturbance harder")
    if not f["stable_allpass"]:
        return fb.fail(f"unstable with the all-pass (T_A = {spec['T_A'] * 1e3:.1f} ms): the all-pass adds up "
                       f"to 180 degrees of phase lag above 1/T_A = {1 / spec['T_A']:.0f} rad/s. Allow less "
                       "control effort with W2 (a lower level k2) so the loop keeps phase margin there, and "
                       "buy the rejection back with W_d")
    if f["peak_u"] > spec["peak_u"]:
        return fb.fail("the controller commands more than the specified peak voltage: it overshoots "
                       "against the 6 V disturbance; a faster rejection overshoots less: a larger W_d or a "
                       "higher W2 corner w_N")
    fb.messages.append("all facts of your specification hold")
    return fb
