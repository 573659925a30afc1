"""The weights of the mixed-sensitivity design of Fig. 4.1, in the paper's parametrisations.

* ``w1`` (on S_o, both outputs):  w1^-1(s) = k1 (s + w_Z1)(s + w_Z2) / ((s + w_N1)(s + w_N2)),
  w_Z2 = w_N1 w_N2 / w_Z1, so |w1^-1| = k1 at s = 0 and s -> inf; with w_N1 < w_Z1 = w_Z2 < w_N2 it
  dips to about k1 w_Z1^2/(w_N1 w_N2)... i.e. |S_o| is forced small between w_N1 and w_N2 (a tiny
  w_N1 acts as the integrator the 6 V constant disturbance needs).
* ``W2`` (on K S_o):  W2^-1(s) = k2 (w_N / w_Zinf)(s + w_Zinf)/(s + w_N), w_Zinf = 100 w_N, so
  |K S_o| <= gamma k2 at low and gamma k2 / 100 at high frequency; the corner w_N sets where the
  controller must start to roll off (this is what keeps the IdHFDyn at 2600 rad/s out of the loop).
* ``W_d`` (on the input disturbance d1, Fig. 4.1): a constant [-]: it makes the transfer function of
  the disturbance G S_o part of the cost, which plain S/KS mixed sensitivity would not weigh.

Units: all corner frequencies in rad/s, k1 and k2 dimensionless (k2 in V/rad: W2 maps a voltage to a
normalised cost and W1 an angle), W_d in V (per unit of the normalised disturbance).

The defaults (:data:`DEFAULT_WEIGHTS`: k1 = 500, W_d = 1000 V, k2 = 4e4 V/rad, w_N = 100 rad/s; the
same set for the H-infinity and the mu design, as in the paper's Fig. 4.1) were retuned on the course
rig so that every Sect. IV claim holds (``docs/designs.md``, "Sect. IV retuned"):

* W_d = 1000 makes the input disturbance the objective. With one input and two outputs, S_o has the
  eigenvalue 1 whatever K is, so ||W1 S_o|| (the output-disturbance channel d -> z1) cannot go below
  about max |w1|; with the earlier W_d = 30 that channel alone set the H-infinity cost and the mu
  robust-performance peak (1.2 against 0.08 for d1 -> z1 at 1 rad/s), i.e. both designs optimised
  a channel the 6 V experiment does not excite. k1 = 500 then scales the cost so that the mu
  controller reaches RP <= 1 (0.76) with a margin.
* w_N = 100 rad/s puts W2's corner (and its zero at 100 w_N = 1e4 rad/s) at the top of the 1e3..1e4
  rad/s band where the T_i roll-off is measured: |K| falls there at about 40 dB/decade and T_i rolls
  off at -76 dB/decade (the paper: -80); with w_N = 10 W2 is flat in that band (-62). k2 = 4e4 V/rad
  still allows the ~10 V peak control the disturbance needs.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import control as ct
import numpy as np

__all__ = ["HinfWeights", "DEFAULT_WEIGHTS", "w1_tf", "w2_tf", "check_weights"]


@dataclass(frozen=True)
class HinfWeights:
    """Parameters of w1, W2 and W_d (see the module docstring).

    Attributes
    ----------
    k1 : level of |w1^-1| at 0 and infinity [-].
    w_N1, w_N2 : poles of w1^-1 [rad/s].
    w_Z1 : first zero of w1^-1 [rad/s] (the second is w_N1 w_N2 / w_Z1).
    k2 : low-frequency level of |W2^-1| [V/rad].
    w_N : corner of W2^-1 [rad/s] (its zero is 100 w_N).
    W_d : constant input-disturbance weight [V].
    """

    k1: float = 500.0
    w_N1: float = 1e-5
    w_N2: float = 100.0
    w_Z1: float = 0.3
    k2: float = 40000.0
    w_N: float = 100.0
    W_d: float = 1000.0

    def with_(self, **changes) -> "HinfWeights":
        """A copy with some parameters changed."""
        return replace(self, **changes)

    def as_dict(self) -> dict:
        """JSON-able settings."""
        return asdict(self)

    @property
    def w_Z2(self) -> float:
        """Second zero of w1^-1 [rad/s]."""
        return self.w_N1 * self.w_N2 / self.w_Z1

    @property
    def w_Zinf(self) -> float:
        """Zero of W2^-1 [rad/s]."""
        return 100.0 * self.w_N


DEFAULT_WEIGHTS = HinfWeights()
"""The course's default weights (see the module docstring for how they were chosen)."""


def check_weights(wt: HinfWeights) -> None:
    """Raise ValueError (one line) for weights that are not positive finite numbers."""
    for k, v in asdict(wt).items():
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"weight {k} must be a positive number, got {v!r}")


def w1_tf(wt: HinfWeights) -> ct.TransferFunction:
    """w1(s), the inverse of the paper's w1^-1 (stable, minimum phase, biproper)."""
    check_weights(wt)
    num = np.polymul([1.0, wt.w_N1], [1.0, wt.w_N2])
    den = wt.k1 * np.polymul([1.0, wt.w_Z1], [1.0, wt.w_Z2])
    return ct.tf(num, den)


def w2_tf(wt: HinfWeights) -> ct.TransferFunction:
    """W2(s), the inverse of the paper's W2^-1 (stable, minimum phase, biproper)."""
    check_weights(wt)
    return ct.tf([1.0, wt.w_N], [wt.k2 * wt.w_N / wt.w_Zinf, wt.k2 * wt.w_N])
