"""Grader of exercise 04 "an H2 controller to your specification": stable with the IdHFDyn and with
the all-pass of Sect. IV, a steep high-frequency roll-off, and the 6 V disturbance rejected within a
peak and a settling time drawn from ``STUDENT_ID``.

On top of exercise 03's checks (:func:`.ex03_design_to_spec.judge`: stability on the nominal and
extended plant, the nonlinear 6 V run on the extended plant with the limit) it asks for stability on
the ``allpass`` evaluation plant (G_el with T_A = 4 ms) and a T_i roll-off of at most
:data:`ROLLOFF_MAX` dB/decade over 1e3..1e4 rad/s (:func:`pendcon_course.evaluation.ti_rolloff`,
the course's definition): the property that makes the H2 controller insensitive to the IdHFDyn
(paper Sect. IV: H2 60 dB/decade, pole placement 40).

The hints name the H2 design's knobs (:data:`H2_HINTS`), each direction measured on the course rig
with ``h2(sigma_w, r)`` over sigma_w 1e-9..1e-5 N^2 m^2 s and r 1e-4..1e-2 m^2/V^2: a filter slower than
sigma_w = 1e-8 lets the pendulum fall, one of 1e-5 or faster is unstable with the IdHFDyn; the peak
has its minimum at an intermediate sigma_w whose place depends on r (r = 1e-2: 1e-7, 0.058 rad;
r = 1e-3: 2e-7, 0.053 rad); a smaller r shrinks the friction limit cycle after the rejection. The
course's default H2 (sigma_w = 3e-8, r = 1e-2: peak 0.220 rad, settled only after 7.4 s) does not
meet any spec drawn here; h2(sigma_w=2e-7, r=1e-3) (0.053 rad, settled at 1.11 s) meets every one.
"""
from __future__ import annotations

import numpy as np

from .. import evaluation as ev
from ..parameters import NOMINAL
from ..plant import Plant
from .checks import Feedback
from .ex03_design_to_spec import as_K, judge
from .variant import rng as variant_rng

__all__ = ["EXERCISE", "ROLLOFF_MAX", "H2_HINTS", "spec", "check_h2_design"]

EXERCISE = "ex04_h2_to_spec"
ROLLOFF_MAX = -50.0
"""[dB/decade] the T_i roll-off must be at least this steep (between pole placement's -40 and H2's -60)."""
PEAK_RANGE = (0.10, 0.16)
"""[rad] the bound on the peak |phi - pi| (uniform, two decimals)."""
SETTLE_RANGE = (1.5, 2.5)
"""[s] the bound on the settling time (uniform, one decimal)."""
H2_HINTS = {
    "idhfdyn": "a slower Kalman filter (smaller sigma_w)",
    "falls": "a faster Kalman filter (larger sigma_w) sees the disturbance sooner",
    "peak": "the peak is smallest at an intermediate sigma_w whose place depends on r: scan sigma_w "
            "(about 1e-8 to 1e-6) for your r",
    "hunting": "a smaller r (a stiffer LQ part) shrinks it",
    "slow": "a smaller r (the LQ part works harder) or a faster filter (larger sigma_w)",
}
"""What moves each failure of an H2 design ``h2(sigma_w, r)``, as measured on the course rig."""


def spec(student: str | None = None) -> dict:
    """The student's specification: ``d`` [V], ``peak_max`` [rad], ``settle_max`` [s], ``rolloff_max``."""
    rng = variant_rng(student, EXERCISE)
    return {"d": NOMINAL.d_step, "peak_max": float(np.round(rng.uniform(*PEAK_RANGE), 2)),
            "settle_max": float(np.round(rng.uniform(*SETTLE_RANGE), 1)), "rolloff_max": ROLLOFF_MAX}


def check_h2_design(K, student: str | None = None) -> Feedback:
    """The student's controller (StateSpace, Design or a function returning one) against their spec."""
    fb = Feedback("an H2 controller to your specification")
    s = spec(student)
    K = as_K(fb, K)
    if K is None:
        return fb
    plants = ev.evaluation_plants()
    ro = ev.ti_rolloff(K, Plant.nominal().mechanics_lti("up-up"))
    if ro > s["rolloff_max"]:
        return fb.fail(f"T_i rolls off with {ro:.0f} dB/decade over 1e3..1e4 rad/s; the spec asks for "
                       f"{s['rolloff_max']:.0f} or steeper. Differentiators (pole placement, LQ) give "
                       "about -40; the Kalman filter of an H2 design gives -60 if its poles lie below "
                       "the band: a fast filter (large sigma_w) keeps its gain up to there, choose a "
                       "smaller sigma_w")
    judge(fb, K, s, plants, hints=H2_HINTS)
    if not fb.passed:
        return fb
    if not ev.is_stable(K, plants["allpass"]):
        return fb.fail("unstable with the all-pass G_el (T_A = 4 ms, Sect. IV) at the amplifier input: "
                       "too little phase margin at the crossover; a slower LQ part (larger r) helps, "
                       "and with a small r a faster filter (larger sigma_w) too")
    fb.note(f"T_i roll-off {ro:.0f} dB/decade; stable with the all-pass too")
    return fb
