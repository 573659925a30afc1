"""What the graders of notebooks 05-08 share: calling a student's code, quiet numerics, nbgrader points.

A grade cell of an exercise ends with ``points(feedback, N)``: the cell's value is N when the check
passed and 0 otherwise. nbgrader reads a grade cell's numeric value as its (partial) score, so a
failed check scores 0 *without* a traceback, and the student keeps the feedback printed above it.
(nbgrader gives 0 to a grade cell that writes to stderr, so the graders silence warnings.)
"""
from __future__ import annotations

import contextlib
import warnings

import numpy as np

from .checks import Feedback

__all__ = ["points", "call", "quiet", "student_float"]


def points(feedback: Feedback, n: float) -> float:
    """``n`` if ``feedback`` passed, else 0.0: the value a grade cell returns to nbgrader."""
    return float(n) if feedback.passed else 0.0


@contextlib.contextmanager
def quiet():
    """No warnings and no floating-point messages while a grader runs (nbgrader scores stderr 0)."""
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        yield


def call(fb: Feedback, func, *args):
    """``(func(*args), True)``, or ``(None, False)`` with a hint in ``fb`` when the student's code fails."""
    if not callable(func):
        fb.fail(f"expected a function, got {type(func).__name__}")
        return None, False
    try:
        with quiet():
            return func(*args), True
    except NotImplementedError:
        fb.fail("your function still raises NotImplementedError: write your code where the stub is")
    except Exception as exc:  # noqa: BLE001 - the student's code may fail in any way; say how
        fb.fail(f"your function raised {type(exc).__name__}: {exc}")
    return None, False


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
