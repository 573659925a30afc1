"""Calibration of a rig's mechanics from its records (the ``calibrate`` command; docs/your-rig.md).

One concept per module: :mod:`.base` (the base parameters and how a profile carries them),
:mod:`.differentiate` (zero-phase differentiation), :mod:`.regressor` (the inverse dynamics, linear
in the base parameters), :mod:`.linear_fit` (global least squares), :mod:`.records` (a record through
the known actuator, its segments), :mod:`.segment_sim` and :mod:`.shooting` (output-error refinement
by multiple shooting, with a cluster-robust covariance), :mod:`.intervals` (95 % intervals,
identifiability), :mod:`.calibrate` (the two steps and the held-out judgement), :mod:`.command` (the
command line) and :mod:`.foreign` (realistic foreign logs from a randomly drawn rig, for tests).
"""
from .base import BASE, CalibrationError, base_from_named, named_from_base
from .calibrate import Calibration, calibrate

__all__ = ["calibrate", "Calibration", "CalibrationError", "BASE", "base_from_named", "named_from_base"]
