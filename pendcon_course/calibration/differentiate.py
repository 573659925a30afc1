"""Zero-phase differentiation of sampled angles: a Savitzky-Golay filter (a local polynomial fit).

A Savitzky-Golay filter fits a polynomial of degree ``order`` to the ``window`` samples centred on
each sample and evaluates it (or its derivatives) there. Its impulse response is symmetric (or
antisymmetric for odd derivatives) about the centre, so it delays nothing: the smoothed angle, its rate
and its acceleration are aligned with the measured torque, which the inverse dynamics need. The
record's ends are fitted with the polynomial of the first/last window (``mode="interp"``); calibration
drops half a window at each end anyway.
"""
from __future__ import annotations

import numpy as np
from scipy.signal import savgol_filter

__all__ = ["WINDOW_S", "ORDER", "window_samples", "smooth_derivatives", "smooth"]

WINDOW_S = 0.05
"""Window length [s]: 50 ms passes the pendulum's motion (a few Hz) and averages the encoder's
quantisation over some 10-20 samples at 200-400 Hz."""

ORDER = 4
"""Degree of the local polynomial (4 keeps a cubic acceleration unbiased inside the window)."""


def window_samples(sample_time: float, window_s: float = WINDOW_S, order: int = ORDER) -> int:
    """The odd number of samples closest to ``window_s`` [s], at least ``order + 3``."""
    n = int(round(window_s / sample_time))
    n = max(n, order + 3)
    return n + 1 if n % 2 == 0 else n


def smooth_derivatives(y, sample_time: float, window_s: float = WINDOW_S, order: int = ORDER):
    """Smoothed ``y``, dy/dt and d2y/dt2 (units of y, per s, per s^2), zero phase."""
    y = np.asarray(y, dtype=float)
    w = window_samples(sample_time, window_s, order)
    if y.size < w:
        raise ValueError(f"record too short to differentiate: {y.size} samples, the window needs {w}")
    kw = dict(window_length=w, polyorder=order, delta=sample_time, mode="interp")
    return (savgol_filter(y, deriv=0, **kw), savgol_filter(y, deriv=1, **kw),
            savgol_filter(y, deriv=2, **kw))


def smooth(y, sample_time: float, window_s: float = WINDOW_S, order: int = ORDER):
    """The same zero-phase smoothing without differentiation (for the torques, so both sides of the
    inverse dynamics pass through the same filter)."""
    w = window_samples(sample_time, window_s, order)
    return savgol_filter(np.asarray(y, dtype=float), w, order, deriv=0, mode="interp")
