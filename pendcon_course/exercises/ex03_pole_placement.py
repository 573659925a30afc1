"""Grader of exercise 03 (pole placement with repeated poles, Ackermann)."""
from __future__ import annotations

import numpy as np

from .checks import Feedback, call

__all__ = ["check_pole_placement"]


def check_pole_placement(func, seed: int = 0) -> Feedback:
    """``func(A, B, poles) -> K`` (1 x n) with eig(A - B K) = poles for single-input (A, B),
    including repeated poles (the paper's lambda = 1 gives a triple pole)."""
    fb = Feedback("pole placement")
    rng = np.random.default_rng(seed)
    for trial in range(4):
        n = 3 + trial % 3
        A = rng.normal(size=(n, n))
        B = rng.normal(size=(n, 1))
        poles = -rng.uniform(1, 5, n)
        if trial >= 2:
            poles[:3] = poles[0]  # a triple pole
        got, err = call(fb, func, A, B, poles)
        if err is not None:
            if trial >= 2 and "repeated" in " ".join(fb.messages):
                fb.messages.append("hint: scipy's place_poles refuses poles repeated more often than "
                                   "rank(B); Ackermann's formula (or python-control's acker) handles them")
            return fb
        K = np.atleast_2d(np.asarray(got, float))
        if K.shape != (1, n):
            return fb.fail(f"K must be 1 x {n}, got {K.shape}")
        # compare characteristic polynomials (robust for repeated poles)
        want = np.poly(poles)
        have = np.poly(A - B @ K)
        if np.allclose(have, want, rtol=1e-6, atol=1e-6 * np.max(np.abs(want))):
            continue
        if np.allclose(np.poly(A + B @ K), want, rtol=1e-6, atol=1e-6 * np.max(np.abs(want))):
            return fb.fail("sign convention: with u = -K x the closed loop is A - B K; your K places "
                           "the poles of A + B K")
        return fb.fail(f"eig(A - B K) = {np.round(np.sort(np.linalg.eigvals(A - B @ K)), 4)}, "
                       f"requested {np.round(np.sort(poles), 4)}"
                       + (" (a repeated pole: see Ackermann's formula)" if trial >= 2 else ""))
    fb.messages.append("places distinct and repeated poles for four random systems")
    return fb
