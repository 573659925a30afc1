"""Exercise 06 · how much all-pass does a controller take? (notebook 06, Sect. IV).

The student writes ``largest_allpass(K)``: the largest all-pass time constant T_A [s] such that the
closed loop u = K y on the extended plant with G_el(s) = (1 - T_A s)/(1 + T_A s) before the amplifier
is stable for every T_A' in (0, T_A] (``numpy.inf`` if it stays stable up to :data:`T_MAX`). The grader
calls it on fresh controllers (the course's H-infinity, mu and H2 designs and an H-infinity design
with the student's own W2 corner) and checks the answer by closed-loop eigenvalues
(:func:`pendcon_course.evaluation.is_stable`): stable at 0.3, 0.7 and 0.97 T_A, unstable at 1.03 T_A.
"""
from __future__ import annotations

import copy
import functools

import numpy as np

from ..evaluation import evaluation_plants, is_stable
from .checks import Feedback
from .grading import call, quiet, student_float
from .variant import rng
from .variant import student_id as student_id_of

__all__ = ["EXERCISE", "controllers", "reference_margin", "check_largest_allpass", "T_MAX", "REL_TOL"]

EXERCISE = "ex06_allpass_margin"
T_MAX = 0.1
"""[s] the largest all-pass time constant looked at."""
REL_TOL = 0.03
"""Relative accuracy [-] the answer must have."""


def _stable(K, T_A) -> bool:
    with quiet():
        return bool(is_stable(K, evaluation_plants()["extended"].with_(allpass=float(T_A))))


def reference_margin(K) -> float:
    """The grader's own answer [s]: a log scan from 1e-5 s, then bisection to 0.1 %."""
    grid = np.logspace(-5, np.log10(T_MAX), 120)
    prev = None
    for T in grid:
        if not _stable(K, T):
            if prev is None:
                return 0.0
            lo, hi = prev, T
            while hi / lo > 1.001:
                mid = np.sqrt(lo * hi)
                lo, hi = (mid, hi) if _stable(K, mid) else (lo, mid)
            return float(np.sqrt(lo * hi))
        prev = T
    return float("inf")


def controllers(student_id: str | None = None) -> dict:
    """The controllers the grader asks about: ``{name: K}``."""
    return dict(_controllers(student_id_of(student_id)))


@functools.lru_cache(maxsize=8)
def _controllers(student_id: str) -> tuple:
    from ..designs import h2
    from ..robust.design import hinf_design, mu_design
    from ..robust.weights import DEFAULT_WEIGHTS
    w_N = round(float(rng(student_id, EXERCISE).uniform(20.0, 100.0)), 1)
    with quiet():
        return (("hinf", hinf_design().K), ("mu", mu_design().K), ("h2", h2().K),
                (f"hinf (w_N = {w_N} rad/s)", hinf_design(DEFAULT_WEIGHTS.with_(w_N=w_N)).K))


def check_largest_allpass(func, student_id: str | None = None) -> Feedback:
    """``func(K) -> T_A [s]`` (see the module docstring)."""
    fb = Feedback("largest all-pass a controller takes")
    done = []
    for name, K in controllers(student_id).items():
        K = copy.deepcopy(K)                     # the student's code must not change the grader's
        got, ok = call(fb, func, K)
        if not ok:
            return fb
        got = student_float(fb, got, "T_A in seconds") if not (isinstance(got, float) and np.isinf(got)) else got
        if got is None:
            return fb
        true = reference_margin(K)
        if np.isinf(true):
            if np.isinf(got) or got >= T_MAX:
                done.append(f"{name}: inf")
                continue
            return fb.fail(f"{name}: stays stable up to T_A = {T_MAX} s; return numpy.inf")
        if got <= 0:
            return fb.fail(f"{name}: T_A must be a positive time constant in seconds, got {got}")
        if abs(got / 1e3 - true) <= REL_TOL * true:
            return fb.fail(f"{name}: {got:g} looks like milliseconds: return T_A in seconds")
        lo_ok = all(_stable(K, f * got) for f in (0.97, 0.7, 0.3)) if got * 0.97 < T_MAX else False
        hi_bad = not _stable(K, 1.03 * got)
        if lo_ok and hi_bad:
            done.append(f"{name}: {got * 1e3:.3g} ms")
            continue
        if not lo_ok:
            return fb.fail(f"{name}: at or below your T_A = {got * 1e3:.4g} ms the loop is already unstable: "
                           "you return a T_A past the first loss of stability (a grid too coarse? scan "
                           "upwards from a small T_A and refine the first unstable step by bisection)")
        return fb.fail(f"{name}: still stable at 1.03 x your T_A = {got * 1e3:.4g} ms: you stop too early "
                       "(refine the step where stability is lost to better than 3 %)")
    fb.messages.append("right within 3 % for " + "; ".join(done))
    return fb
