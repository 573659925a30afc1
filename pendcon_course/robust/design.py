"""The course's H-infinity and mu controllers (Sect. IV) as :class:`pendcon_course.controller.Design`.

* :func:`hinf_design`: mixed sensitivity on the generalized plant of Fig. 4.1 (design model: the
  mechanics at up-up, the PWM lag and the identified H(s)), weights :data:`DEFAULT_WEIGHTS`;
* :func:`mu_design`: D-K iteration on the same plant with the input-multiplicative uncertainty
  G (1 + W_Delta Delta) that covers the all-pass G_el (T_A = 4 ms), structure [(1, 1), (3, 3)];
* :func:`robustness`: RS, NP and RP mu curves of any controller against that uncertainty set.

The controllers follow the CONTRACT: u = K y, y = (delta, phi - pi) [rad], u [V], continuous time.
"""
from __future__ import annotations

import numpy as np

from ..controller import Design
from .dk import default_omega, musyn
from .genplant import MU_BLOCKS, design_plant, generalized_plant
from .hinf import hinf_synthesis
from .lft import lower_lft
from .mu import mu_sweep
from .uncertainty import W_INF, K_LF, w_delta
from .weights import DEFAULT_WEIGHTS, HinfWeights

__all__ = ["hinf_design", "mu_design", "robustness", "MU_WEIGHTS", "analysis_omega"]

MU_WEIGHTS = DEFAULT_WEIGHTS
"""Performance weights of the mu design: the H-infinity design's (Fig. 4.1 "with the robustness
weight W_Delta"), so the two are compared on one cost; the retune that made these weights serve both
is in :mod:`.weights`."""


def analysis_omega(n_per_decade: int = 20) -> np.ndarray:
    """Frequency grid for the mu plots [rad/s]: 1e-2 .. 1e5."""
    return np.logspace(-2, 5, 7 * n_per_decade + 1)


def hinf_design(weights: HinfWeights = DEFAULT_WEIGHTS, G=None, suboptimal: float = 0.03,
                name: str = "hinf") -> Design:
    """The H-infinity mixed-sensitivity controller of Sect. IV (Fig. 4.1 without the uncertainty).

    ``G`` defaults to :func:`pendcon_course.robust.genplant.design_plant` (the extended plant).
    ``info`` holds gamma, gamma_opt, the sweep-verified norm, the synthesis time [s].
    """
    G = design_plant() if G is None else G
    P = generalized_plant(weights, G)
    r = hinf_synthesis(P, 2, 1, suboptimal=suboptimal)
    settings = {"method": "H-infinity mixed sensitivity (Fig. 4.1), SLICOT SB10AD",
                "weights": weights.as_dict(), "suboptimal": suboptimal,
                "design_plant": "up_up mechanics + PWM lag + identified H(s)"}
    info = {"gamma": r.gamma, "gamma_opt": r.gamma_opt, "norm_sweep": r.norm,
            "peak_frequency": r.peak_frequency, "seconds": r.seconds, "calls": r.calls, "P": P}
    return Design(name, r.K, settings, info)


def mu_design(weights: HinfWeights = MU_WEIGHTS, T_A: float = 0.004, G=None, omega=None,
              callback=None, name: str = "mu", **kw) -> Design:
    """The mu controller of Sect. IV: D-K iteration for robust performance against the all-pass.

    ``T_A`` [s] sets W_Delta (see :mod:`pendcon_course.robust.uncertainty`); ``callback`` gets each
    D-K iteration's record; other keywords go to :func:`pendcon_course.robust.musyn`.
    """
    G = design_plant() if G is None else G
    WD = w_delta(T_A)
    P = generalized_plant(weights, G, w_delta=WD)
    omega = default_omega(P) if omega is None else omega
    K, info = musyn(P, 2, 1, MU_BLOCKS, omega, callback=callback, **kw)
    settings = {"method": "mu synthesis by D-K iteration (Fig. 4.1 with W_Delta)",
                "weights": weights.as_dict(), "T_A": T_A,
                "W_Delta": {"W_inf": W_INF, "k": K_LF, "omega_star": 1.0 / T_A},
                "blocks": [list(b) for b in MU_BLOCKS]}
    info = dict(info)
    info["P"] = P
    return Design(name, K, settings, info)


def robustness(K, weights: HinfWeights = DEFAULT_WEIGHTS, T_A: float = 0.004, omega=None,
               G=None, lower: bool = False, method: str = "ab13md") -> dict:
    """mu analysis of K against the all-pass uncertainty set: RS, NP and RP over frequency.

    Returns a dict with ``omega`` [rad/s] and, for ``RS`` (the uncertainty block alone), ``NP``
    (sigma_max of the performance channel) and ``RP`` (the full structure): the upper bound per
    frequency, its ``peak`` and ``peak_frequency``; ``stable`` (closed-loop stability of the nominal
    generalized plant, without which the curves mean nothing). ``method`` as for
    :func:`pendcon_course.robust.mu.mu_sweep` ("golden": the same bound, all frequencies at once).
    """
    G = design_plant() if G is None else G
    P = generalized_plant(weights, G, w_delta=w_delta(T_A))
    omega = analysis_omega() if omega is None else np.asarray(omega, float)
    Kss = K if hasattr(K, "A") else K.K
    N = lower_lft(P, Kss, 2, 1)
    stable = bool(np.all(np.linalg.eigvals(N.A).real < 0))
    out = {"omega": omega, "stable": stable}
    parts = {"RS": (N[0, 0], [(1, 1)]), "NP": (N[1:, 1:], [(3, 3)]), "RP": (N, MU_BLOCKS)}
    for key, (sub, bl) in parts.items():
        sw = mu_sweep(sub, bl, omega, lower=lower, method=method)
        out[key] = {"mu": sw.upper, "peak": sw.peak, "peak_frequency": sw.peak_frequency}
        if lower:
            out[key]["lower"] = sw.lower
    return out
