"""Exercise 06 · a W_Delta that covers the all-pass, and a D-K history explained (notebook 06, Sect. IV).

Graded part: the student writes ``w_delta_for(T_A)`` returning a stable SISO weight that covers the
all-pass uncertainty, |W_Delta(j w)| >= |G_el(j w) - 1| with G_el(s) = (1 - T_A s)/(1 + T_A s), at
every frequency, without being needlessly large (at most :data:`MAX_EXCESS` times |G_el - 1| for
w >= 0.1/T_A, where |G_el - 1| is 0.2 and more; below, any small gain-error level is fine). The
grader checks it for the student's T_A (drawn from the id) and for two fresh ones, on a dense grid
(the course's :func:`pendcon_course.robust.uncertainty.cover_margin`).

Free-text part (not auto-graded): the D-K iteration run with the student's weight, its history
explained; the rubric is in the solution notebook (the instructor's version).
"""
from __future__ import annotations

import control as ct
import numpy as np

from ..robust.uncertainty import allpass, cover_margin
from .checks import Feedback
from .grading import call, quiet
from .variant import rng

__all__ = ["EXERCISE", "allpass_time_constant", "excess", "check_w_delta_cover", "MAX_EXCESS"]

EXERCISE = "ex06_dk_history"
MAX_EXCESS = 2.5
"""Largest |W_Delta| / |G_el - 1| [-] allowed above 0.1/T_A (a cover that large makes mu needlessly big)."""
GRID = np.logspace(-3, 7, 3000)
"""Frequencies [rad/s] of the cover check."""


def allpass_time_constant(student_id: str | None = None) -> float:
    """The student's all-pass time constant T_A [s], 1.5 .. 6 ms."""
    return round(float(rng(student_id, EXERCISE).uniform(0.0015, 0.006)), 4)


def excess(W, T_A: float) -> float:
    """max over w >= 0.1/T_A of |W(j w)| / |G_el(j w) - 1| [-]."""
    w = GRID[GRID >= 0.1 / T_A]
    gw = np.abs(ct.frequency_response(W, w).complex).ravel()
    ge = np.abs(ct.frequency_response(allpass(T_A), w).complex.ravel() - 1.0)
    return float(np.max(gw / ge))


def _lti(fb, W):
    try:
        W = ct.ss(W)
    except Exception:  # noqa: BLE001 - any non-LTI
        fb.fail(f"return a python-control LTI (ct.tf(...)), got {type(W).__name__}")
        return None
    if W.ninputs != 1 or W.noutputs != 1:
        fb.fail(f"W_Delta is a scalar weight (1 input, 1 output); got {W.noutputs}x{W.ninputs}")
        return None
    if W.nstates and np.max(np.linalg.eigvals(W.A).real) >= 0:
        fb.fail("W_Delta must be stable (every pole in the open left half plane)")
        return None
    return W


def check_w_delta_cover(func, student_id: str | None = None) -> Feedback:
    """``func(T_A) -> LTI``: a cover W_Delta of G_el - 1 for the all-pass time constant T_A [s]."""
    fb = Feedback("W_Delta covers the all-pass")
    own = allpass_time_constant(student_id)
    g = np.random.default_rng(int(own * 1e7))
    for i, T_A in enumerate([own, round(float(g.uniform(0.001, 0.0015)), 5), round(float(g.uniform(0.006, 0.02)), 4)]):
        W, ok = call(fb, func, T_A)
        if not ok:
            return fb
        W = _lti(fb, W)
        if W is None:
            return fb
        with quiet():
            margin = cover_margin(T_A, W, GRID)
            big = excess(W, T_A)
            w_hi = abs(complex(ct.frequency_response(W, [1e3 / T_A]).complex.ravel()[0]))
        label = f"T_A = {T_A * 1e3:g} ms" + (" (yours)" if i == 0 else " (a fresh one)")
        if margin >= 1.0 and big <= MAX_EXCESS:
            continue
        if i > 0 and fb.passed:
            fb.fail(f"right for your T_A but not for {label}: is the corner hard-coded instead of computed "
                    "from T_A?")
        if margin < 1.0:
            with quiet():
                ms = cover_margin(T_A * 1e-3, W, GRID)
            if ms >= 1.0:
                return fb.fail(f"{label}: your weight covers the all-pass of {T_A:g} *milliseconds*: T_A is "
                               "given in seconds, the corner 1/T_A in rad/s")
            if w_hi < 2.0:
                return fb.fail(f"{label}: at high frequency |W_Delta| = {w_hi:.3g}, but |G_el - 1| tends to 2 "
                               "(the all-pass inverts the sign there): the high-frequency level must be >= 2")
            return fb.fail(f"{label}: |W_Delta| falls below |G_el - 1| (worst ratio {margin:.3f}): the corner "
                           f"of a cover of the slope 2 T_A w must sit at or below 1/T_A = {1 / T_A:.0f} rad/s")
        return fb.fail(f"{label}: the weight covers, but is up to {big:.1f} times |G_el - 1| above 0.1/T_A: such "
                       "a cover makes mu (and the mu controller) needlessly conservative"
                       + (" (T_A read as milliseconds? T_A is in seconds)" if excess(W, T_A * 1e3) <= MAX_EXCESS
                          else ""))
    fb.messages.append(f"covers |G_el - 1| at every frequency for your T_A = {own * 1e3:g} ms and two fresh "
                       f"ones, at most {MAX_EXCESS} times it above 0.1/T_A")
    return fb
