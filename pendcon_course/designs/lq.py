"""The LQ controller of Sect. III.

The performance output is ``(C x_a, sqrt(r) u)`` with the paper's ``C = (L 0 l_2 0 q_e)`` over
(phi, phi_dot, psi, psi_dot, xi): ``L phi + l_2 psi`` [m] is (to first order) the horizontal
displacement of S2 plus the length l_2 swung by phi, and ``q_e xi`` weighs the integral of the
angle error. The cost is ``int (C x_a)^2 + r u^2 dt``; the optimal law ``u = F x_a`` comes from the
continuous Riccati equation (``control.lqr``). ``q_e`` must be non-zero: otherwise the integrator's
pole at 0 is unobservable in the cost and no stabilising solution exists.

How the rates are obtained. LQ is a *state* feedback, but only delta and phi are measured. As in the
paper's pole placement, the rates come from the differentiators (1 + T_D s)/(1 + gamma T_D s): the LQ
gains are written as k1, T_D1, k2, T_D2, k3 and realised by
:func:`~pendcon_course.designs._common.differentiator_controller`. (With a Kalman filter in place of
the differentiators the same gains give the H2 controller, :mod:`pendcon_course.designs.h2`.)

Large r: the closed-loop poles tend to the stable poles of the plant and the mirrored unstable ones
(-omega_1 twice, -omega_2 twice) plus an integrator pole that moves towards 0, i.e. the pole placement
with lambda = 1 (paper Sect. III).
"""
from __future__ import annotations

import control as ct
import numpy as np

from ..controller import Design
from ..parameters import NOMINAL, PlantParameters
from ._common import augmented_plant, check_positive, differentiator_controller, paper_gains

__all__ = ["lq", "lq_gain", "LQ_DEFAULTS"]

LQ_DEFAULTS = {"r": 1.0e-2, "q_e": 0.5, "gamma": 0.3}
"""The course's documented LQ defaults: r [m^2/V^2], q_e [m/(rad s)], gamma [-].

r = 1e-2 is the paper's "large r" (its LQ poles are the plant's stable and mirrored poles, III.4) and
gamma = 0.3 its "suitable number gamma < 1" for the differentiators; both were found with the course's
rig by the Sect. III search (``facts/search_sect3.py``, docs/designs.md): with them the LQ holds the
pendulum but its input runs into the 10 V limit under the 6 V disturbance and it falls (III.5), while
the H2 of the same r brings it back, slowly (III.6). (Until 2026-12-16: r = 1e-3, gamma = 0.1.)"""


def lq_gain(r: float = LQ_DEFAULTS["r"], q_e: float = LQ_DEFAULTS["q_e"], config: str = "double",
            params: PlantParameters = NOMINAL):
    """(F, closed-loop poles) of the LQ state feedback u = F x_a, x_a = (phi, phi_dot, psi, psi_dot, xi).

    ``r`` [m^2/V^2] weighs u^2 against (L phi + l_2 psi + q_e xi)^2 [m^2].
    """
    r = check_positive("r", r)
    q_e = float(q_e)
    if not np.isfinite(q_e) or q_e == 0:
        raise ValueError(f"q_e must be a non-zero number (it makes the integrator observable), got {q_e!r}")
    A, B, _ = augmented_plant(config, params)
    C = np.array([[params.L, 0.0, params.l2, 0.0, q_e]])
    try:
        Kx, _, poles = ct.lqr(A, B, C.T @ C, np.array([[r]]))
    except Exception as exc:  # noqa: BLE001 - slycot/scipy errors become one line
        raise ValueError(f"LQ design failed for r = {r:g}, q_e = {q_e:g}: {str(exc).splitlines()[0]}") from None
    F = -np.asarray(Kx).ravel()
    return F, np.asarray(poles)


def lq(r: float = LQ_DEFAULTS["r"], q_e: float = LQ_DEFAULTS["q_e"], config: str = "double",
       params: PlantParameters = NOMINAL, gamma: float = LQ_DEFAULTS["gamma"]) -> Design:
    """The LQ controller, its rates from the paper's differentiators.

    Parameters
    ----------
    r : weight [m^2/V^2] of u^2 in the cost (large r: slow, cheap control, mirrored poles).
    q_e : weight [m/(rad s)] of the integrator state in C = (L 0 l_2 0 q_e).
    config : ``"double"`` or ``"bar"``.
    params : physical parameters.
    gamma : T_0 / T_D [-] of the differentiators that supply the rates (default 0.1: with the
        pole placement's 0.05 the LQ, as stiff as lambda = 1, is unstable with the IdHFDyn).

    Returns
    -------
    Design
        ``K`` (u = K y), settings {r, q_e, gamma, config}, info: F, the state-feedback poles
        [rad/s], k1, T_D1, k2, T_D2, k3.
    """
    gamma = check_positive("gamma", gamma)
    F, poles = lq_gain(r, q_e, config, params)
    gains = paper_gains(F)
    K = differentiator_controller(gains, gamma, name="lq")
    return Design("lq", K, {"r": float(r), "q_e": float(q_e), "gamma": gamma, "config": config},
                  {"F": F, "poles": poles, **gains})
