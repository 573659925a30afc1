"""Shared helpers of the graders: :class:`Feedback` (the result a student sees), :func:`call` (runs a
student's function and turns its failure into a hint) and :class:`NotYet`.

The graders themselves live in one module per exercise (``ex01_linearization`` ...); they call a
student's function on fresh inputs and check properties, not variables, and say what is likely wrong.

In a notebook a grade cell ends with ``check_...(...).require()``: a passed check prints its
report; a failed one raises :class:`NotYet`, which Jupyter shows as the report alone (no
traceback) and nbgrader's autograde counts as a failed grade cell (zero points).
"""
from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Feedback", "NotYet", "call"]


class NotYet(AssertionError):
    """A failed check raised by :meth:`Feedback.require`; IPython renders only the feedback."""

    def __init__(self, feedback: "Feedback"):
        super().__init__(str(feedback))
        self.feedback = feedback

    def _render_traceback_(self):  # IPython's hook: these lines instead of a traceback
        return str(self.feedback).splitlines()


@dataclass
class Feedback:
    """The result of a check: passed, and messages for the student (hints on failure)."""

    name: str
    passed: bool = True
    messages: list = field(default_factory=list)

    def fail(self, msg: str) -> "Feedback":
        self.passed = False
        self.messages.append(msg)
        return self

    def note(self, msg: str) -> "Feedback":
        """Add a message without changing ``passed``."""
        self.messages.append(msg)
        return self

    def require(self) -> None:
        """Print the report if passed, else raise :class:`NotYet` (for nbgrader's grade cells).

        It returns nothing: a grade cell's displayed value (an ``execute_result``) is what nbgrader
        reads as *partial credit*, so a passed check is printed (a stream output, full points)."""
        if not self.passed:
            raise NotYet(self)
        print(self)

    def __str__(self):
        head = f"{self.name}: {'PASSED' if self.passed else 'NOT YET'}"
        return "\n".join([head] + [f"  - {m}" for m in self.messages])

    __repr__ = __str__

    def __bool__(self):
        return self.passed


def call(fb: Feedback, func, *args, **kwargs):
    """``(func(*args, **kwargs), None)``, or ``(None, fb)`` with a hint when the call fails (a stub
    still raising NotImplementedError, or any exception of the student's code)."""
    if not callable(func):
        return None, fb.fail(f"expected a function, got {type(func).__name__}")
    try:
        return func(*args, **kwargs), None
    except NotImplementedError:
        return None, fb.fail("your function still raises NotImplementedError: write your code where "
                             "the stub is")
    except Exception as exc:  # noqa: BLE001 - the student's code may fail in any way; say how
        return None, fb.fail(f"your function raised {type(exc).__name__}: {exc}")
