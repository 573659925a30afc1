"""Exercises: one source of truth (``solutions/``), student versions generated from it (``exercises/``),
and graders that test a student's *function*, experiment or controller against properties, with
feedback a student can use.

* :mod:`.build` turns every ``solutions/*.ipynb`` into ``exercises/*.ipynb`` (nbgrader's solution
  markers; ``python -m pendcon_course.exercises build``; ``check`` verifies the committed exercises
  are up to date).
* :mod:`.checks` holds :class:`Feedback` and the helpers shared by the graders; :mod:`.variant` the
  personal variants (``STUDENT_ID``).
* one grader module per exercise, ``exNN_topic`` (NN = the course notebook).
"""
from .checks import Feedback, NotYet
from .ex01_linearization import check_linearization
from .ex02_nrmse_fit import check_nrmse
from .ex03_pole_placement import check_pole_placement

__all__ = ["Feedback", "NotYet", "check_linearization", "check_nrmse", "check_pole_placement"]
