"""Calibration of a rig's mechanics from its records (the ``calibrate`` command; docs/your-rig.md).

One concept per module: :mod:`.base` (the base parameters and how a profile carries them),
:mod:`.differentiate` (zero-phase differentiation), :mod:`.regressor` (the inverse dynamics, linear
in the base parameters), :mod:`.linear_fit` (global least squares), :mod:`.records` (a record through
the known actuator, its segments), :mod:`.segment_sim` and :mod:`.shooting` (output-error refinement
by multiple shooting, with a cluster-robust covariance), :mod:`.intervals` (95 % intervals,
identifiability), :mod:`.fitting` (``calibrate``: the two steps and the held-out judgement), :mod:`.model_error`
(the model error the fitted profile carries: the diagnosis's tolerance),
:mod:`.command` (the command line) and :mod:`.foreign` (realistic foreign logs from a randomly drawn rig, for tests).

The names below are imported on first use: the command line builds its parser from
:mod:`.command` before the active rig profile is resolved (``parameters`` reads ``$PENDCON_RIG``
when it is first imported, and a bad profile must be reported as one line, not at parser time).
"""
import importlib

__all__ = ["calibrate", "Calibration", "CalibrationError", "BASE", "base_from_named", "named_from_base"]

_WHERE = {"calibrate": ".fitting", "Calibration": ".fitting", "CalibrationError": ".base",
          "BASE": ".base", "base_from_named": ".base", "named_from_base": ".base"}


def __getattr__(name):
    if name in _WHERE:
        value = getattr(importlib.import_module(_WHERE[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
