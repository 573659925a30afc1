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

A variant drawn by :func:`rng` is reproducible by anyone who knows the student's id, the student
included: fine for a specification's numbers, not for an answer the student must find (the detective's
hidden effect). :func:`keyed_rng` draws such a hidden truth: with a class secret set
(``$PENDCON_CLASS_SECRET``, or a file named by ``$PENDCON_CLASS_SECRET_FILE``; the instructor's and the
autograder's environment have it, the students' do not) the seed is an HMAC-SHA256 of the id under the
secret, which nobody without the secret can compute; without a secret (self-study) it is :func:`seed`,
and the answer is *not* hidden.
"""
from __future__ import annotations

import hashlib
import hmac
import os

import numpy as np

__all__ = ["student_id", "seed", "rng", "class_secret", "keyed_seed", "keyed_rng", "SECRET_ENV",
           "SECRET_FILE_ENV"]

_DEFAULT_ID = "student"
SECRET_ENV = "PENDCON_CLASS_SECRET"
"""Environment variable holding the class secret (any string; the instructor's and autograder's only)."""
SECRET_FILE_ENV = "PENDCON_CLASS_SECRET_FILE"
"""Environment variable naming a file whose content (stripped) is the class secret."""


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


def class_secret() -> bytes | None:
    """The class secret: ``$PENDCON_CLASS_SECRET``, else the content of the file named by
    ``$PENDCON_CLASS_SECRET_FILE``, else None (self-study). An empty secret counts as none; a named
    file that cannot be read is an error (one line naming it), never a silent fallback."""
    text = os.environ.get(SECRET_ENV, "").strip()
    if not text and os.environ.get(SECRET_FILE_ENV, "").strip():
        path = os.environ[SECRET_FILE_ENV].strip()
        try:
            with open(path, encoding="utf-8") as fh:
                text = fh.read().strip()
        except OSError as exc:
            raise ValueError(f"{path}: the class secret file ({SECRET_FILE_ENV}) cannot be read: "
                             f"{exc.strerror}") from None
    return text.encode() if text else None


def keyed_seed(student: str | None, exercise: str) -> int:
    """A 63-bit seed for a hidden truth: HMAC-SHA256 of (exercise, id) under the class secret, or
    :func:`seed` when no secret is set (then anyone with the id can derive it)."""
    key = class_secret()
    if key is None:
        return seed(student, exercise)
    text = f"pendcon-hidden:{exercise}:{student_id(student)}".encode()
    return int.from_bytes(hmac.new(key, text, hashlib.sha256).digest()[:8], "big") >> 1


def keyed_rng(student: str | None, exercise: str) -> np.random.Generator:
    """A NumPy generator seeded by :func:`keyed_seed`."""
    return np.random.default_rng(keyed_seed(student, exercise))
