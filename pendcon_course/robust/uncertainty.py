"""The deliberate uncertainty of Sect. IV: the all-pass G_el before the amplifier and its cover.

G_el(s) = (1 - T_A s)/(1 + T_A s) (T_A = 4 ms in the paper) sits at the input of the PWM amplifier,
so with it the plant is G_p = G (1 + (G_el - 1)) = G (1 + W_Delta Delta) for some |Delta| <= 1 if

    |W_Delta(j w)| >= |G_el(j w) - 1| = 2 T_A w / sqrt(1 + (T_A w)^2)     for every w.

The paper writes W_Delta(s) = W_inf (s + w* k)/(s + w* W_inf) with k = 0.001, w* = 300, W_inf = 1; as
printed these constants do not cover G_el - 1: |G_el - 1| tends to 2 at high frequency (the all-pass
inverts the sign there), so a high-frequency level of 1 leaves the set too small, and the corner of
a cover of the slope 2 T_A w must sit at or below 1/T_A = 250 rad/s (300 is above it). We read the
parametrisation as W_Delta(s) = W_inf (s + k w*)/(s + w*) and choose

    W_inf = 2.1 (5 % above the limit 2),  w* = 1/T_A (250 rad/s for T_A = 4 ms),  k = 0.001,

which covers |G_el - 1| with at least 5 % margin at every frequency (``tests/test_robust_uncertainty.py``
checks it on a dense grid) and keeps a small low-frequency uncertainty k W_inf = 0.2 % (a gain error),
so the weight has no zero on the imaginary axis.
"""
from __future__ import annotations

import control as ct
import numpy as np

__all__ = ["allpass", "w_delta", "W_INF", "K_LF", "cover_margin"]

W_INF = 2.1
"""High-frequency level of W_Delta [-] (|G_el - 1| -> 2)."""
K_LF = 0.001
"""Low-frequency level of W_Delta relative to W_INF [-]."""


def _check_TA(T_A):
    if not (np.isfinite(T_A) and T_A > 0):
        raise ValueError(f"T_A must be a positive time constant in seconds, got {T_A!r}")


def allpass(T_A: float = 0.004) -> ct.TransferFunction:
    """G_el(s) = (1 - T_A s)/(1 + T_A s), T_A in s."""
    _check_TA(T_A)
    return ct.tf([-T_A, 1.0], [T_A, 1.0])


def w_delta(T_A: float = 0.004, W_inf: float = W_INF, k: float = K_LF) -> ct.TransferFunction:
    """W_Delta(s) = W_inf (s + k w*)/(s + w*) with w* = 1/T_A [rad/s]; covers G_el - 1 if W_inf >= 2."""
    _check_TA(T_A)
    ws = 1.0 / T_A
    return ct.tf([W_inf, W_inf * k * ws], [1.0, ws])


def cover_margin(T_A: float = 0.004, W=None, omega=None) -> float:
    """min over omega of |W_Delta| / |G_el - 1| (> 1 means W_Delta covers the all-pass)."""
    W = w_delta(T_A) if W is None else W
    omega = np.logspace(-3, 6, 4000) if omega is None else np.asarray(omega, float)
    gw = np.abs(ct.frequency_response(W, omega).complex).ravel()
    ge = np.abs(ct.frequency_response(allpass(T_A), omega).complex.ravel() - 1.0)
    return float(np.min(gw / np.maximum(ge, 1e-300)))
