"""Exercises: one source of truth (``solutions/``), student versions generated from it (``exercises/``),
and graders that test a student's *function*, experiment or controller against properties, with
feedback a student can use.

* :mod:`.build` turns every ``solutions/*.ipynb`` into ``exercises/*.ipynb`` (nbgrader's solution
  markers; ``python -m pendcon_course.exercises build``; ``check`` verifies the committed exercises
  are up to date).
* :mod:`.checks` holds :class:`Feedback` and the helpers shared by the graders; :mod:`.variant` the
  personal variants (``STUDENT_ID``).
* one grader module per exercise, ``exNN_topic`` (NN = the course notebook).

Exercises of notebooks 01-04 and 09 and what their graders check (every number a student draws comes from
``STUDENT_ID``; data come from the course's reference rig, i.e. they are synthesized):

====================== =============================================================================
ex01_linearization     ``linearize(p) -> (A, B)`` at up-up against finite differences of the
                       nonlinear model, for the nominal rig, the student's drawn rig and another
ex01_pole_zero         ``pole_zero(p)`` -> omega_1, omega_2, omega_z1, omega_z2 [rad/s] of the
                       student's drawn rig and two others against the state-space poles and zeros
ex02_nrmse_fit         ``fit(y, yhat)``: MATLAB compare's NRMSE fit on made-up signal pairs
ex02_detective         ``ratio_table(records)`` (own lock-in) on fresh sines of rigs with a known
                       lag, gain and delay; the verdict ``{"cause", "parameters"}`` on the student's
                       mystery rig against its hidden effect, within tolerances derived from the
                       course's diagnosis (:data:`.ex02_detective.TOLERANCE`)
ex02_delay_vs_lag      the student's experiment, recorded on a 5 ms delay rig and a 5 ms lag rig
                       within a drawn budget: the two hypotheses' best fits far enough apart for
                       the noise and the rig's deviations, and right on the student's records
ex03_pole_placement    ``place(A, B, poles)`` (Ackermann) on random systems, repeated poles included
ex03_design_to_spec    a controller: stable on the nominal and extended plant, the 6 V disturbance
                       on the nonlinear extended plant with the limit within a drawn peak and
                       settling time
ex04_lq_weights        ``lq_feedback(p, r, q_e)``: stabilising and optimal (r F + B^T P = 0 with P of
                       the student's own closed loop) for the student's rig and fresh weights
ex04_h2_to_spec        a controller: as ex03 plus stable with the all-pass and a T_i roll-off of at
                       least -50 dB/decade, with tighter drawn bounds
ex09_import_calibrate  the ``import`` map of a personal foreign log (format drawn from the id) on a
                       fresh log against the rig's truth; ``calibrate_log(path)`` on another fresh
                       log: the judged base parameters within their intervals
ex09_identifiability   ``same_records(rig, m2)``: a twin rig with another m2, equal base parameters
                       and equal simulated records (the student's rig and two fresh ones)
====================== =============================================================================

Exercises of notebooks 05-08: ``docs/teaching.md`` lists them all with what they check.

The exercises of notebooks 01-04 and 09 and ``ex06_dk_history`` also have a free-text question (an
nbgrader answer cell whose rubric only the instructor's version shows); the other exercises of 05-08
are graded automatically only.
"""
from .checks import Feedback, NotYet
from .ex01_linearization import check_linearization
from .ex02_nrmse_fit import check_nrmse
from .ex03_pole_placement import check_pole_placement

__all__ = ["Feedback", "NotYet", "check_linearization", "check_nrmse", "check_pole_placement"]
