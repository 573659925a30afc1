"""Grader of exercise 02 (MATLAB compare's NRMSE fit)."""
from __future__ import annotations

import numpy as np

from .checks import Feedback, call

__all__ = ["check_nrmse"]


def _nrmse_ref(y, yhat):
    y, yhat = np.asarray(y, float), np.asarray(yhat, float)
    return 100.0 * (1.0 - np.linalg.norm(y - yhat) / np.linalg.norm(y - np.mean(y)))


def check_nrmse(func, seed: int = 0) -> Feedback:
    """``func(y, yhat) -> fit [%]``: MATLAB ``compare``'s NRMSE fit 100 (1 - |y - yhat| / |y - mean(y)|)."""
    fb = Feedback("NRMSE fit")
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, 500)
    cases = [(np.sin(9 * t) + 0.3, np.sin(9 * t) + 0.3 + 0.1 * rng.normal(size=t.size)),
             (rng.normal(size=300) + 5, rng.normal(size=300)),
             (np.cos(4 * t), np.cos(4 * t))]
    for y, yhat in cases:
        got, err = call(fb, func, y, yhat)
        if err is not None:
            return fb
        want = _nrmse_ref(y, yhat)
        try:
            got = float(got)
        except (TypeError, ValueError):
            return fb.fail("return one number (the fit in percent)")
        if abs(got - want) <= 1e-9 * max(1, abs(want)):
            continue
        if abs(got - want / 100) <= 1e-9:
            return fb.fail("the fit is in percent: multiply by 100")
        alt = 100 * (1 - np.linalg.norm(y - yhat) / np.linalg.norm(y))
        if abs(got - alt) <= 1e-9 * max(1, abs(alt)):
            return fb.fail("normalise by |y - mean(y)|, not |y|: a constant offset must not help the fit")
        alt = 100 * (1 - np.linalg.norm(y - yhat) / np.linalg.norm(yhat - np.mean(yhat)))
        if abs(got - alt) <= 1e-9 * max(1, abs(alt)):
            return fb.fail("normalise by the *measured* signal y, not the model output yhat")
        alt = 100 * (1 - np.sum((y - yhat) ** 2) / np.sum((y - np.mean(y)) ** 2))
        if abs(got - alt) <= 1e-9 * max(1, abs(alt)):
            return fb.fail("use norms (square roots), not sums of squares: that would be R^2")
        return fb.fail(f"expected {want:.4f} %, got {got:.4f} % (y = the measurement, yhat = the model)")
    fb.messages.append("matches 100 (1 - |y - yhat| / |y - mean(y)|) on three signal pairs, "
                       "including a perfect fit (100 %) and one worse than the mean (negative)")
    return fb


