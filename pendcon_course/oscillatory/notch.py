"""The notch-like dynamic disturbance weight of Sect. V and the generalized plant that carries it.

    W_d(s) = w_d (s^2 + 2 w_s s + w_s^2) / (s^2 + 2 d_N w_s s + w_s^2)

Its numerator has damping 1, its denominator damping d_N < 1, so |W_d| = w_d at s = 0 and s -> inf
and peaks at s = j w_s with the closed form |W_d(j w_s)| = w_d / d_N (the real parts of both
polynomials vanish there; the ratio of the imaginary parts is 2 w_s^2 / (2 d_N w_s^2)). In the cost
z = ... W1 S_o G W_d d1, W2 T_i W_d d1 (Fig. 4.1) it asks for strong rejection of input
disturbances near w_s: a weight that "works like a notch filter" on G S_o. Put w_s near the
closed-loop eigenfrequency of the spring mass (about 12.5 rad/s here); the paper's d_N = 0.3.

The generalized plant is the robust room's Fig. 4.1 plant
(:func:`pendcon_course.robust.genplant.generalized_plant`) built with a unit constant W_d and the
dynamic W_d(s) put in series with its ``d1`` input; nothing else of the weighting changes.
"""
from __future__ import annotations

import control as ct
import numpy as np

from ..robust.genplant import generalized_plant
from ..robust.weights import HinfWeights

__all__ = ["notch_weight", "notch_peak", "notch_generalized_plant", "check_notch"]


def check_notch(w_s: float, d_N: float, w_d: float) -> tuple[float, float, float]:
    """The three notch parameters as floats, or a one-line ValueError."""
    out = []
    for name, v in (("w_s", w_s), ("d_N", d_N), ("w_d", w_d)):
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"notch weight: {name} must be a number, got {v!r}") from None
        if not (np.isfinite(f) and f > 0):
            raise ValueError(f"notch weight: {name} must be a positive finite number, got {v!r}")
        out.append(f)
    if out[1] >= 1.0:
        raise ValueError(f"notch weight: d_N must be below 1 (else W_d has no peak), got {d_N!r}")
    return tuple(out)


def notch_weight(w_s: float, d_N: float = 0.3, w_d: float = 30.0) -> ct.TransferFunction:
    """W_d(s) [V per unit disturbance]: w_s [rad/s] the peak frequency, d_N [-] its damping, w_d [V]
    the level away from w_s (the constant W_d of Sect. IV)."""
    w_s, d_N, w_d = check_notch(w_s, d_N, w_d)
    return ct.tf(w_d * np.array([1.0, 2.0 * w_s, w_s ** 2]), [1.0, 2.0 * d_N * w_s, w_s ** 2])


def notch_peak(w_s: float, d_N: float = 0.3, w_d: float = 30.0) -> float:
    """|W_d(j w_s)| by the closed form w_d / d_N [V]."""
    w_s, d_N, w_d = check_notch(w_s, d_N, w_d)
    return w_d / d_N


def notch_generalized_plant(weights: HinfWeights, W_d, G: ct.StateSpace) -> ct.StateSpace:
    """The Fig. 4.1 plant P with the dynamic weight ``W_d`` (SISO LTI) on the input disturbance d1.

    ``weights.W_d`` is ignored (the constant is replaced by ``W_d``); inputs and outputs as in
    :func:`pendcon_course.robust.genplant.generalized_plant`: (d_delta, d_phi, d1, u) ->
    (z1_delta, z1_phi, z2, y_delta, y_phi).
    """
    Wd = ct.ss(W_d)
    if Wd.ninputs != 1 or Wd.noutputs != 1:
        raise ValueError("W_d must be a SISO transfer function")
    if Wd.nstates and np.max(np.linalg.eigvals(Wd.A).real) >= 0:
        raise ValueError("W_d must be stable (its poles in the open left half plane)")
    P = generalized_plant(weights.with_(W_d=1.0), G)
    one = ct.ss([], [], [], [[1.0]])
    pre = ct.append(one, one, Wd, one)
    Pn = ct.series(pre, P)
    return ct.ss(Pn.A, Pn.B, Pn.C, Pn.D, inputs=list(P.input_labels), outputs=list(P.output_labels),
                 name="P_notch", states=[f"P_x{i}" for i in range(Pn.nstates)])
