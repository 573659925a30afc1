"""Exercise 07 · the spring mode measured from a run (notebook 07, Sect. V).

The student writes ``spring_mode_from_run(t, z)``: from a deflection run (the spring released from
:data:`Z0` = 2 mm, the pendulum upright under a controller; no friction, so the spring oscillates freely), the
frequency [rad/s] and the damping ratio zeta [-] of the closed-loop spring mode (negative when the
oscillation grows). The grader makes fresh runs (:func:`pendcon_course.oscillatory.deflection_run`) on
the student's spring (stiffness drawn from the id) with three controllers (H2, whose spring mode grows;
pole placement; H-infinity with the notch) and compares with the eigenvalue of the linearised loop
(:func:`pendcon_course.oscillatory.spring_mode`): frequency within 2 %, zeta within 0.005 + 10 %.
"""
from __future__ import annotations

import functools

import numpy as np

from ..parameters import NOMINAL, PlantParameters
from .checks import Feedback
from .grading import call, quiet, student_float
from .variant import rng
from .variant import student_id as student_id_of

__all__ = ["EXERCISE", "spring_parameters", "runs", "check_spring_mode", "T_RUN", "Z0"]

EXERCISE = "ex07_spring_mode"
T_RUN = 6.0
"""Length [s] of each run."""
Z0 = 0.002
"""Spring deflection [m] at the release: small, so every loop stays linear (from the 5 cm end stop the
course's 0.11 kg mass drives the H2 loop into the voltage limit and it falls before its mode shows)."""


def spring_parameters(student_id: str | None = None) -> PlantParameters:
    """The course's parameters with the student's spring (sqrt(c/m0) in 10..18 rad/s)."""
    w = float(rng(student_id, EXERCISE).uniform(10.0, 18.0))
    return NOMINAL.with_(c=round(NOMINAL.m0 * w * w, 3))


def runs(student_id: str | None = None):
    """``[(name, SimResult, SpringMode)]``: the grader's runs and the linear truth for each."""
    return list(_runs(student_id_of(student_id)))


@functools.lru_cache(maxsize=8)
def _runs(student_id: str) -> tuple:
    from ..oscillatory import deflection_run, h2_bar, hinf_notch, pole_placement_bar, spring_frequency
    from ..oscillatory.criteria import spring_mode
    p = spring_parameters(student_id)
    out = []
    with quiet():
        for name, K in (("h2_bar", h2_bar(params=p).K), ("pole_placement_bar", pole_placement_bar(params=p).K),
                        ("hinf_notch", hinf_notch(w_s=spring_frequency(p), params=p).K)):
            out.append((name, deflection_run(K, p, z0=Z0, t_final=T_RUN, friction=False), spring_mode(K, p)))
    return tuple(out)


def check_spring_mode(func, student_id: str | None = None) -> Feedback:
    """``func(t [s], z [m]) -> (frequency [rad/s], zeta [-])`` (module docstring)."""
    fb = Feedback("spring mode from a run")
    done = []
    for name, run, mode in runs(student_id):
        got, ok = call(fb, func, run.t.copy(), run.z.copy())
        if not ok:
            return fb
        try:
            w, zeta = got
        except (TypeError, ValueError):
            return fb.fail("return two numbers: (frequency [rad/s], damping ratio zeta [-])")
        w, zeta = student_float(fb, w, "the frequency"), student_float(fb, zeta, "the damping ratio")
        if w is None or zeta is None:
            return fb
        w_ok = abs(w / mode.frequency - 1) <= 0.02
        z_ok = abs(zeta - mode.damping) <= 0.005 + 0.1 * abs(mode.damping)
        if w_ok and z_ok:
            done.append(f"{name} ({mode.frequency:.2f} rad/s, zeta {mode.damping:+.3f})")
            continue
        where = f"{name} (true: {mode.frequency:.2f} rad/s, zeta {mode.damping:+.4f})"
        if not w_ok:
            if abs(w * 2 * np.pi / mode.frequency - 1) <= 0.02:
                return fb.fail(f"{where}: your frequency {w:.3g} is in Hz: give rad/s")
            if abs(2 * np.pi / w / mode.frequency - 1) <= 0.02:
                return fb.fail(f"{where}: your {w:.3g} is the period in seconds: give the frequency in rad/s")
            return fb.fail(f"{where}: your frequency {w:.4g} rad/s is more than 2 % off")
        if abs(zeta + mode.damping) <= 0.005 + 0.1 * abs(mode.damping):
            return fb.fail(f"{where}: zeta has the wrong sign: a decaying oscillation has zeta > 0, a growing "
                           "one zeta < 0")
        if abs(abs(zeta) - abs(mode.decay)) <= 0.1 * abs(mode.decay):
            return fb.fail(f"{where}: {zeta:.4g} is the decay rate sigma [1/s] of the envelope exp(sigma t); "
                           "the damping ratio is zeta = -sigma / sqrt(sigma^2 + omega^2)")
        return fb.fail(f"{where}: your zeta {zeta:.4g} is off (fit the log of the envelope over whole "
                       "periods; the first periods after the release still carry the pendulum's transient)")
    fb.messages.append("frequency within 2 % and zeta within 0.005 + 10 % for " + "; ".join(done))
    return fb
