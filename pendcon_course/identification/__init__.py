"""Identification and diagnosis (Sect. II of the paper): what the nominal simulation gets wrong in the
recorded data, which cause explains it, the fitted model extension and the gain.

>>> from pendcon_course.identification import diagnose   # diagnose(records) -> Diagnosis

Modules: :mod:`.comparison` (NRMSE fit), :mod:`.frequency` (lock-in, Welch), :mod:`.residuals`
(correlation tests), :mod:`.candidates` (output-error fits of the causes of
:mod:`pendcon_course.causes`), :mod:`.mechanics_fit` (the ``parameters`` cause), :mod:`.selection`
(error floor, held-out misfit, AIC, significance), :mod:`.intervals` (95 % profile intervals),
:mod:`.diagnosis` (the whole procedure), :mod:`.report_part`
(its part of ``report``), :mod:`.regenerate` (rewrites ``data/`` and the identified extension).
"""
from .diagnosis import Diagnosis, diagnose

__all__ = ["Diagnosis", "diagnose"]
