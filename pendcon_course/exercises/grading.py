"""What the graders of notebooks 05-08 share beyond :mod:`.checks`: quiet numerics around a student's
code and the course's computations, and a student's number read safely.

(A grade cell that writes to stderr gets no points from nbgrader, so the graders silence warnings.)
"""
from __future__ import annotations

import contextlib
import warnings

import numpy as np

from . import checks
from .checks import Feedback

__all__ = ["call", "quiet", "student_float"]


@contextlib.contextmanager
def quiet():
    """No warnings and no floating-point messages while a grader runs."""
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        yield


def call(fb: Feedback, func, *args):
    """``(func(*args), True)``, or ``(None, False)`` with a hint in ``fb`` when the student's code
    fails (:func:`.checks.call`, quietly)."""
    with quiet():
        out, err = checks.call(fb, func, *args)
    return out, err is None


def student_float(fb: Feedback, value, what: str):
    """``value`` as a finite float, or None with a hint naming ``what`` it should be."""
    try:
        f = float(value)
    except (TypeError, ValueError):
        fb.fail(f"return {what} as one number, got {type(value).__name__}")
        return None
    if not np.isfinite(f):
        fb.fail(f"{what} must be finite, got {f}")
        return None
    return f
