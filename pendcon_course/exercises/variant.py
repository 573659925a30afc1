"""Personal exercise variants: one student id seeds every number a student's exercise draws.

A student writes ``STUDENT_ID = "..."`` in the first cell of an exercise notebook (on a JupyterHub the
hub user name is used when the cell leaves it empty). The exercise and its grader call
:func:`rng` with the same id and the exercise's name, so the grader re-derives exactly the variant
the student worked on, and two students (or two exercises of one student) get different numbers.

>>> a = rng("alice", "ex02_detective").uniform()
>>> a == rng("alice", "ex02_detective").uniform()
True
>>> a == rng("bob", "ex02_detective").uniform()
False
"""
from __future__ import annotations

import hashlib
import os

import numpy as np

__all__ = ["student_id", "seed", "rng"]

_DEFAULT_ID = "student"


def student_id(given: str | None = None) -> str:
    """The id that seeds a variant: ``given`` if non-empty, else ``$JUPYTERHUB_USER``, else ``"student"``.

    Leading and trailing white space is ignored and the id is case-insensitive, so ``" Alice"`` and
    ``"alice"`` are the same student.
    """
    for candidate in (given, os.environ.get("JUPYTERHUB_USER")):
        if candidate is not None and str(candidate).strip():
            return str(candidate).strip().lower()
    return _DEFAULT_ID


def seed(student: str | None, exercise: str) -> int:
    """A 63-bit seed from (student id, exercise name): sha256, so it is the same on every machine."""
    text = f"pendcon-exercise:{exercise}:{student_id(student)}".encode()
    return int.from_bytes(hashlib.sha256(text).digest()[:8], "big") >> 1


def rng(student: str | None, exercise: str) -> np.random.Generator:
    """A NumPy generator for this student's variant of ``exercise`` (same id and name: same numbers)."""
    return np.random.default_rng(seed(student, exercise))
