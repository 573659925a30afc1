"""Grader of exercise 03 "design to a specification": a controller that is stable with the
identified high-frequency dynamics and rejects the 6 V input disturbance within a peak and a settling
time drawn from ``STUDENT_ID``.

The grader closes the loop exactly as the course evaluates every controller
(:mod:`pendcon_course.evaluation`): linear stability from the closed-loop eigenvalues on the nominal
and on the extended plant (with the IdHFDyn), then the nonlinear run of
:func:`~pendcon_course.evaluation.disturbance_response` (extended plant, friction, the +-10 V limit,
d = 6 V from t = 0, 1 ms sampling) for :func:`run_time` seconds, with the course's definitions of
*survives*, *peak* and *settling time*. :func:`judge` is shared with exercise 04.
"""
from __future__ import annotations

import control as ct
import numpy as np

from .. import evaluation as ev
from ..parameters import NOMINAL
from .checks import Feedback, call
from .variant import rng as variant_rng

__all__ = ["EXERCISE", "spec", "run_time", "as_K", "judge", "check_design"]

EXERCISE = "ex03_design_to_spec"
PEAK_RANGE = (0.30, 0.40)
"""[rad] the bound on the peak |phi - pi| a student's spec draws from (uniform, two decimals)."""
SETTLE_RANGE = (2.5, 4.0)
"""[s] the bound on the settling time (uniform, one decimal)."""


def spec(student: str | None = None, exercise: str = EXERCISE) -> dict:
    """The student's specification: ``d`` [V], ``peak_max`` [rad], ``settle_max`` [s]."""
    rng = variant_rng(student, exercise)
    return {"d": NOMINAL.d_step, "peak_max": float(np.round(rng.uniform(*PEAK_RANGE), 2)),
            "settle_max": float(np.round(rng.uniform(*SETTLE_RANGE), 1))}


def run_time(s: dict) -> float:
    """[s] the nonlinear run: the settling bound plus the course's 1 s hold plus 1 s."""
    return float(s["settle_max"]) + 2.0


def as_K(fb: Feedback, K):
    """The student's controller as a StateSpace (u = K y), or None with a hint. ``K`` may be a
    StateSpace, a :class:`~pendcon_course.controller.Design`, or a function returning either."""
    if callable(K) and not isinstance(K, ct.StateSpace):
        K, err = call(fb, K)
        if err is not None:
            return None
    K = getattr(K, "K", K)
    try:
        return ev._check_K(K)  # noqa: SLF001 - the course's one validation of a controller
    except ValueError as exc:
        fb.fail(f"{exc} (a controller u = K y with y = (delta, phi - pi), e.g. pole_placement(...).K)")
        return None


def judge(fb: Feedback, K, s: dict, plants=None) -> Feedback:
    """Stability on the nominal and the extended plant, then the 6 V run against ``s``."""
    plants = plants or ev.evaluation_plants()
    nominal, extended = plants["nominal"], plants["extended"]
    if not ev.is_stable(K, nominal):
        if ev.is_stable(-K, nominal):
            return fb.fail("unstable, and -K would be stable: the course's convention is u = K y + d "
                           "(positive feedback, y = (delta, phi - pi)); a gain designed for "
                           "u = -F x enters with the opposite sign")
        return fb.fail("unstable already on the nominal model (closed-loop eigenvalue with Re = "
                       f"{np.max(ev.closed_loop_poles(K, nominal).real):.3g} 1/s)")
    run = ev.disturbance_response(K, extended, d=s["d"], t_final=run_time(s))
    err = run.phi - np.pi
    peak = float(np.max(np.abs(err)))
    if not ev.is_stable(K, extended):
        re = np.max(ev.closed_loop_poles(K, extended).real)
        msg = ("stable on the nominal model only: with the identified high-frequency dynamics (the "
               f"resonance near 2600 rad/s) the linear loop is unstable (Re = {re:.3g} 1/s). Lower the "
               "controller's gain at high frequency: less bandwidth (smaller lambda) or slower "
               "differentiators (larger gamma)")
        if not run.aborted:
            msg += (". That the nonlinear run stays up is the limit cutting the loop gain (the "
                    "stability boundary of Fig. 3.1): a limit cycle between +-10 V, not a design")
        return fb.fail(msg)
    if run.aborted:
        return fb.fail(f"stable, but the pendulum falls at t = {run.t[-1]:.2f} s under the {s['d']:g} V "
                       f"disturbance (peak |u| = {np.max(np.abs(run.u)):.1f} V against the +-"
                       f"{NOMINAL.u_max:g} V limit): the loop must react faster and harder at low "
                       "frequency (larger lambda, or more integral action) while staying stable with "
                       "the IdHFDyn")
    settle = ev.settling_time(run.t, err)
    ok = True
    if peak > s["peak_max"]:
        ok = False
        fb.fail(f"peak |phi - pi| = {peak:.3f} rad, the spec allows {s['peak_max']:.2f} rad: react "
                "faster to the disturbance (more bandwidth)")
    if settle is None or settle > s["settle_max"]:
        ok = False
        fb.fail(("still outside the 0.05 rad band at the end of the run" if settle is None else
                 f"settles at {settle:.2f} s") + f", the spec asks for {s['settle_max']:.1f} s: more "
                "integral action (the integrator pole) or a faster loop")
    if ok:
        fb.note(f"stable on the nominal and the extended plant; the {s['d']:g} V disturbance: peak "
                f"{peak:.3f} rad (<= {s['peak_max']:.2f}), settled at {settle:.2f} s "
                f"(<= {s['settle_max']:.1f} s), peak |u| {np.max(np.abs(run.u)):.1f} V")
    return fb


def check_design(K, student: str | None = None) -> Feedback:
    """The student's controller (StateSpace, Design or a function returning one) against their spec."""
    fb = Feedback("a controller to your specification")
    s = spec(student)
    K = as_K(fb, K)
    if K is None:
        return fb
    return judge(fb, K, s)
