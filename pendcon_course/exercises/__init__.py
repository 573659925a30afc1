"""Exercises: one source of truth (``solutions/``), student versions generated from it (``exercises/``),
and checkers that test a student's *function* against properties, with feedback a student can use.

* :mod:`.build` turns every ``solutions/*.ipynb`` into ``exercises/*.ipynb`` by replacing the code
  between ``# BEGIN SOLUTION`` and ``# END SOLUTION`` with a stub (``python -m pendcon_course.exercises
  build``; ``check`` verifies the committed exercises are up to date).
* :mod:`.checks` holds the graders (``check_linearization``, ``check_nrmse``, ``check_pole_placement``).
"""
from .checks import Feedback, check_linearization, check_nrmse, check_pole_placement

__all__ = ["Feedback", "check_linearization", "check_nrmse", "check_pole_placement"]
