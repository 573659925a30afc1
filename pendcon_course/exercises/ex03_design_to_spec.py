"""Grader of exercise 03 "design to a specification": a controller that is stable with the
identified high-frequency dynamics and rejects the 6 V input disturbance within a peak and a settling
time drawn from ``STUDENT_ID``.

The grader closes the loop exactly as the course evaluates every controller
(:mod:`pendcon_course.evaluation`): linear stability from the closed-loop eigenvalues on the nominal
and on the extended plant (with the IdHFDyn), then the nonlinear run of
:func:`~pendcon_course.evaluation.disturbance_response` (extended plant, friction, the +-10 V limit,
d = 6 V from t = 0, 1 ms sampling) for :func:`run_time` seconds, with the course's definitions of
*survives*, *peak* and *settling time*. :func:`judge` is shared with exercise 04; the hints it
gives name the knobs of the method the exercise uses (:data:`POLE_PLACEMENT_HINTS`, or exercise 04's
H2 hints), each direction measured on the course rig.

A run that does not settle is told why: either the error is still converging at the end (too slow),
or it hunts around up-up (it changes sign within the last second and does not decay) with an
amplitude above the 0.05 rad band. The second is the limit cycle that Coulomb friction in the two joints
keeps up against the integrator (with the Coulomb terms set to zero in the same run it dies out;
the paper's "permanent oscillations due to Coulomb friction", Sect. V). On the course rig its
amplitude is 0.043-0.064 rad for the pole-placement settings that survive (lambda 0.85-1.2, gamma
0.07-0.12); it grows with gamma (slower differentiators) and shrinks with lambda, so only a narrow
strip of settings just above the IdHFDyn's stability edge settles.
"""
from __future__ import annotations

import control as ct
import numpy as np

from .. import evaluation as ev
from ..parameters import NOMINAL
from .checks import Feedback, call
from .variant import rng as variant_rng

__all__ = ["EXERCISE", "POLE_PLACEMENT_HINTS", "spec", "run_time", "as_K", "judge", "check_design"]

EXERCISE = "ex03_design_to_spec"
PEAK_RANGE = (0.30, 0.40)
"""[rad] the bound on the peak |phi - pi| a student's spec draws from (uniform, two decimals)."""
SETTLE_RANGE = (2.5, 4.0)
"""[s] the bound on the settling time (uniform, one decimal). On the course rig lambda = 1.0,
gamma = 0.09 (peak 0.219 rad, settled at 1.67 s) and lambda = 0.9, gamma = 0.08 (0.280 rad, 1.88 s)
meet the tightest corner of both ranges; most settings of the grid 0.7-1.2 x 0.05-0.2 do not."""
POLE_PLACEMENT_HINTS = {
    "idhfdyn": "less bandwidth (smaller lambda) or slower differentiators (larger gamma)",
    "falls": "more bandwidth (larger lambda)",
    "peak": "react faster to the disturbance (larger lambda, or a smaller gamma where the IdHFDyn "
            "allow it)",
    "hunting": "faster differentiators (smaller gamma) damp it, a larger lambda shrinks it; stay "
               "stable with the IdHFDyn",
    "slow": "a faster loop (larger lambda)",
}
"""What moves each failure of a pole-placement design (lambda, gamma of Sect. III), as measured on
the course rig."""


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


SUSTAINED = 0.8
"""An oscillation about up-up counts as sustained (a limit cycle) when its largest |phi - pi| in the
last second is at least this fraction of the second before (a decaying one is merely slow)."""


def _settle_problem(t, err, hold: float = 1.0) -> tuple[str, float]:
    """Why a run does not settle: ``("hunting", amplitude [rad])`` if the error changes sign within
    the last ``hold`` s and does not decay (:data:`SUSTAINED`), else ``("slow", largest |error| in
    the last ``hold`` s [rad])``."""
    t, err = np.asarray(t), np.asarray(err)
    last = err[t >= t[-1] - hold]
    before = err[(t >= t[-1] - 2 * hold) & (t < t[-1] - hold)]
    size = float(np.max(np.abs(last)))
    if last.min() < 0.0 < last.max() and (before.size == 0 or size >= SUSTAINED * np.max(np.abs(before))):
        return "hunting", size
    return "slow", size


def judge(fb: Feedback, K, s: dict, plants=None, hints: dict = POLE_PLACEMENT_HINTS) -> Feedback:
    """Stability on the nominal and the extended plant, then the 6 V run against ``s``; ``hints``
    names what moves each failure (keys of :data:`POLE_PLACEMENT_HINTS`)."""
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
               f"controller's gain at high frequency: {hints['idhfdyn']}")
        if not run.aborted:
            msg += (". That the nonlinear run stays up is the limit cutting the loop gain (the "
                    "stability boundary of Fig. 3.1): a limit cycle between +-10 V, not a design")
        return fb.fail(msg)
    if run.aborted:
        return fb.fail(f"stable, but the pendulum falls at t = {run.t[-1]:.2f} s under the {s['d']:g} V "
                       f"disturbance (peak |u| = {np.max(np.abs(run.u)):.1f} V against the +-"
                       f"{NOMINAL.u_max:g} V limit): the loop must react faster and harder at low "
                       f"frequency ({hints['falls']}) while staying stable with the IdHFDyn")
    settle = ev.settling_time(run.t, err)
    ok = True
    if peak > s["peak_max"]:
        ok = False
        fb.fail(f"peak |phi - pi| = {peak:.3f} rad, the spec allows {s['peak_max']:.2f} rad: "
                f"{hints['peak']}")
    if settle is None:
        ok = False
        kind, size = _settle_problem(run.t, err)
        if kind == "hunting":
            fb.fail(f"it does not settle: in the last second of the run it oscillates about up-up with "
                    f"|phi - pi| up to {size:.3f} rad, outside the {ev.SETTLE_BAND:g} rad band (a limit "
                    "cycle that Coulomb friction in the joints keeps up against the integrator): "
                    f"{hints['hunting']}")
        else:
            fb.fail(f"still outside the {ev.SETTLE_BAND:g} rad band at the end of the run (|phi - pi| "
                    f"up to {size:.3f} rad in its last second, still converging), the spec asks for "
                    f"{s['settle_max']:.1f} s: {hints['slow']}")
    elif settle > s["settle_max"]:
        ok = False
        fb.fail(f"settles at {settle:.2f} s, the spec asks for {s['settle_max']:.1f} s: {hints['slow']}")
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
