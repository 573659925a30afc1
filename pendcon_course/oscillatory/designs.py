"""The four Sect. V controllers, all designed on the bar plant (both masses fixed on the bar).

* ``pole_placement_bar``: :func:`pendcon_course.designs.pole_placement` with ``config="bar"`` at its
  defaults (lambda = 0.5, gamma = 0.05);
* ``h2_bar``: :func:`pendcon_course.designs.h2` with ``config="bar"`` at its defaults;
* ``hinf_bar``: the Sect. IV H-infinity mixed sensitivity (:func:`pendcon_course.robust.design.hinf_design`,
  Fig. 4.1, constant W_d) on the extended bar plant (mechanics, PWM lag, identified H(s)), with
  :data:`BAR_WEIGHTS`, a complete weight set of Sect. V's own (the Sect. IV defaults may change
  without changing Sect. V). Its W2 corner w_N = 0.16 rad/s penalises the control from far below the
  spring's 17.3 rad/s on: the paper's "W_2 chosen such that |T_i| is not too large in a vicinity of
  the eigenfrequency of the spring"; its W1 (k1 = 36, w_Z1 = 48.8, w_N2 = 4466 rad/s) asks for a
  small S_o from 1e-3 to about 50 rad/s;
* ``hinf_notch``: W1, W2 of :data:`NOTCH_WEIGHTS` with the constant W_d replaced by the notch-like
  W_d(s) = w_d (s^2 + 2 w_s s + w_s^2)/(s^2 + 2 d_N w_s s + w_s^2) of Sect. V
  (:mod:`pendcon_course.oscillatory.notch`), defaults :data:`NOTCH_DEFAULTS`.

The weights were found by the seeded search :mod:`pendcon_course.oscillatory.spring_search` together
with the spring attachment in :mod:`pendcon_course.parameters` (``docs/designs.md`` gives the command,
the seed and what holds).

Every function returns a :class:`pendcon_course.controller.Design` (u = K y, y = (delta, phi - pi)
[rad], u [V], continuous time) whose ``settings`` say ``config = "bar"``.
"""
from __future__ import annotations

import time

import control as ct

from ..controller import Design
from ..designs import h2, pole_placement
from ..parameters import NOMINAL, PlantParameters
from ..robust.design import hinf_design
from ..robust.hinf import hinf_synthesis
from ..robust.weights import HinfWeights
from .notch import check_notch, notch_generalized_plant, notch_weight
from .plants import bar_plant

__all__ = ["pole_placement_bar", "h2_bar", "hinf_bar", "hinf_notch", "sect5_designs", "BAR_WEIGHTS",
           "NOTCH_WEIGHTS", "NOTCH_DEFAULTS", "H2_BAR_DEFAULTS", "bar_design_plant", "SECT5_NAMES"]

BAR_WEIGHTS = HinfWeights(k1=36.408, w_N1=1e-5, w_N2=4465.8, w_Z1=48.784, k2=383.99, w_N=0.16165, W_d=104.76)
"""Weights of ``hinf_bar`` (see :class:`~pendcon_course.robust.weights.HinfWeights`): k1 [-], w_N1, w_N2,
w_Z1, w_N [rad/s], k2 [V/rad], W_d [V]; from the Sect. V search (seed 4) refined for criterion 1 by
``spring_search --refine-bar --seed 12 --steps 400 --max-friction 0.15`` (docs/designs.md)."""
NOTCH_WEIGHTS = HinfWeights(k1=877.3, w_N1=1e-5, w_N2=100.0, w_Z1=0.3, k2=1015.0, w_N=43.172, W_d=29.79)
"""W1 and W2 of ``hinf_notch`` (its W_d is the notch; ``W_d`` here is unused); from the same search."""
NOTCH_DEFAULTS = {"w_s": 16.9015, "d_N": 0.166, "w_d": 185.2}
"""Notch weight of ``hinf_notch``: w_s [rad/s] (0.976 sqrt(c/m0) = 0.976 x 17.32; the paper: "close to
the eigenfrequency of the spring-mass system"), d_N [-] (the paper's example 0.3; "relatively small"),
w_d [V] (peak |W_d(j w_s)| = w_d / d_N = 1116 V); from the same search."""
H2_BAR_DEFAULTS = {"r": 1.0e-3}
"""Sect. V's H2 on the bar: r [m^2/V^2] (sigma_w, q_e as Sect. III's H2). The paper does not say which
large r its Sect. V H2 has; the Sect. V search (spring attachment, weights) was run with 1e-3, the
course's Sect. III r until 2026-12-16, and it is kept: with it the spring mode's damping is -0.023 and
the pendulum falls (Fig. 5.2; 1.9 s after a release from z_max); with Sect. III's r = 1e-2 it is -0.005 and the growing
spring oscillation has not felled it after 12 s (docs/designs.md)."""
SECT5_NAMES = ("pole_placement_bar", "h2_bar", "hinf_bar", "hinf_notch")
"""CONTRACT names of the Sect. V controllers, in the paper's order."""


def bar_design_plant(params: PlantParameters = NOMINAL) -> ct.StateSpace:
    """The H-infinity design model on the bar: mechanics at up-up, PWM lag, identified H(s)."""
    G = bar_plant(params).linear("up-up")
    return ct.ss(G.A, G.B, G.C, G.D, inputs=["up"], outputs=["delta", "phi"], name="G_bar")


def _rename(d: Design, name: str, extra: dict | None = None) -> Design:
    return Design(name, d.K, {**d.settings, "config": "bar", **(extra or {})}, d.info)


def pole_placement_bar(lam: float = 0.5, gamma: float = 0.05,
                       params: PlantParameters = NOMINAL) -> Design:
    """Pole placement (Sect. III) designed on the bar plant; ``lam``, ``gamma`` as there."""
    return _rename(pole_placement(lam, gamma, config="bar", params=params), "pole_placement_bar")


def h2_bar(params: PlantParameters = NOMINAL, **kw) -> Design:
    """H2 (Sect. III, LQ + Kalman filter) designed on the bar plant; keywords as
    :func:`pendcon_course.designs.h2` (sigma_w, r, q_e, sample_time), r defaulting to
    :data:`H2_BAR_DEFAULTS`."""
    return _rename(h2(config="bar", params=params, **{**H2_BAR_DEFAULTS, **kw}), "h2_bar")


def hinf_bar(weights: HinfWeights = BAR_WEIGHTS, params: PlantParameters = NOMINAL) -> Design:
    """H-infinity mixed sensitivity with a constant W_d on the bar plant (weights :data:`BAR_WEIGHTS`)."""
    d = hinf_design(weights, G=bar_design_plant(params), name="hinf_bar")
    d.settings["design_plant"] = "up_up_bar mechanics + PWM lag + identified H(s)"
    return _rename(d, "hinf_bar")


def hinf_notch(w_s: float = NOTCH_DEFAULTS["w_s"], d_N: float = NOTCH_DEFAULTS["d_N"],
               w_d: float = NOTCH_DEFAULTS["w_d"], weights: HinfWeights = NOTCH_WEIGHTS,
               params: PlantParameters = NOMINAL, suboptimal: float = 0.03) -> Design:
    """H-infinity with the notch-like dynamic weight W_d(s) on the bar plant (Sect. V).

    Parameters
    ----------
    w_s : peak frequency of W_d [rad/s], near the spring's closed-loop eigenfrequency.
    d_N : damping of W_d's denominator [-], 0 < d_N < 1 (the paper: 0.3).
    w_d : level of W_d away from w_s [V]; the peak is w_d / d_N.
    weights : w1 and W2 (``weights.W_d`` is ignored).
    suboptimal : the controller is computed at (1 + suboptimal) gamma_opt.

    Returns
    -------
    Design
        ``hinf_notch``; info: gamma, gamma_opt, norm_sweep, seconds (synthesis wall time [s]), P.

    Raises
    ------
    ValueError
        bad weight parameters, or (:class:`pendcon_course.robust.HinfError`) no controller exists.
    """
    w_s, d_N, w_d = check_notch(w_s, d_N, w_d)
    t0 = time.perf_counter()
    P = notch_generalized_plant(weights, notch_weight(w_s, d_N, w_d), bar_design_plant(params))
    r = hinf_synthesis(P, 2, 1, suboptimal=suboptimal)
    settings = {"method": "H-infinity mixed sensitivity (Fig. 4.1) with the notch-like W_d(s) of "
                          "Sect. V, SLICOT SB10AD",
                "weights": {k: v for k, v in weights.as_dict().items() if k != "W_d"},
                "W_d": {"w_s": w_s, "d_N": d_N, "w_d": w_d,
                        "form": "w_d (s^2 + 2 w_s s + w_s^2)/(s^2 + 2 d_N w_s s + w_s^2)"},
                "suboptimal": suboptimal, "config": "bar",
                "design_plant": "up_up_bar mechanics + PWM lag + identified H(s)"}
    info = {"gamma": r.gamma, "gamma_opt": r.gamma_opt, "norm_sweep": r.norm,
            "peak_frequency": r.peak_frequency, "seconds": time.perf_counter() - t0, "P": P}
    return Design("hinf_notch", r.K, settings, info)


def sect5_designs(params: PlantParameters = NOMINAL) -> dict:
    """The four Sect. V controllers at their defaults, by CONTRACT name."""
    return {"pole_placement_bar": pole_placement_bar(params=params), "h2_bar": h2_bar(params=params),
            "hinf_bar": hinf_bar(params=params), "hinf_notch": hinf_notch(params=params)}
