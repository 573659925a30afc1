"""What the three Sect. III designs share: the design plant with the integrator, the state-feedback
law u = F x_a, and its realisation with the paper's differentiators.

Coordinates. The design plant is the frictionless linearised mechanics at up-up
(:func:`pendcon_course.linearize.up_up`, no PWM lag, no IdHFDyn: what the paper designs on), states
``x = (phi, phi_dot, psi, psi_dot)`` (deviations, rad and rad/s), input ``u`` [V], measured
``y = (delta, phi)``. The integrator of the paper's ``k3/s (phi0 - phi)`` is the state
``xi`` with ``xi_dot = phi0 - phi = -phi`` (phi0 = 0) [rad s]. Together ``x_a = (x, xi)``.

A state-feedback law ``u = F x_a`` (F a row of 5 gains) is the same as the paper's

    u = k1 (delta + T_D1 delta_dot) + k2 (phi + T_D2 phi_dot) + k3 xi

with ``k1 = F_psi``, ``k1 T_D1 = F_psi_dot``, ``k2 = F_phi + F_psi``, ``k2 T_D2 = F_phi_dot + F_psi_dot``
(because ``psi = delta + phi``). The rates are not measured; the paper gets them from the
differentiators ``(1 + T_D s) / (1 + T_0 s)`` with ``T_0 = gamma T_D`` (reduced observers), which is
what :func:`differentiator_controller` builds.
"""
from __future__ import annotations

from functools import lru_cache

import control as ct
import numpy as np

from ..linearize import up_up
from ..mechanics import CONFIGURATIONS
from ..parameters import NOMINAL, PlantParameters

__all__ = ["augmented_plant", "paper_gains", "differentiator_controller", "check_config",
           "check_positive", "DESIGN_CONFIGS"]

DESIGN_CONFIGS = ("double", "bar")
"""Configurations a controller is designed for (the spring is never a design plant, Sect. V)."""


def check_config(config: str) -> None:
    """Raise a one-line ValueError unless ``config`` is a design configuration."""
    if config not in DESIGN_CONFIGS:
        if config in CONFIGURATIONS:
            raise ValueError(f"config {config!r}: designs use 'double' or 'bar' (the spring is only met, "
                             "never designed for, Sect. V)")
        raise ValueError(f"unknown config {config!r}: use 'double' or 'bar'")


def check_positive(name: str, value, allow_zero: bool = False) -> float:
    """``value`` as a float, or a one-line ValueError if it is not a finite positive number."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ValueError(f"{name} must be a finite {'non-negative' if allow_zero else 'positive'} "
                         f"number, got {value!r}")
    return v


@lru_cache(maxsize=32)
def _design_plant(config: str, params: PlantParameters) -> ct.StateSpace:
    return up_up(params, config)


def augmented_plant(config: str = "double", params: PlantParameters = NOMINAL):
    """(A_a, B_a, G): the design plant with the integrator state ``xi`` appended.

    ``A_a`` is 5x5 over (phi, phi_dot, psi, psi_dot, xi), ``B_a`` 5x1; ``G`` the mechanics StateSpace
    (cached per configuration and parameter set: both are immutable).
    """
    check_config(config)
    g = _design_plant(config, params)
    A = np.zeros((5, 5))
    A[:4, :4] = g.A
    A[4, 0] = -1.0                     # xi_dot = phi0 - phi with phi0 = 0
    B = np.vstack([np.asarray(g.B), [[0.0]]])
    return A, B, g


def paper_gains(F) -> dict:
    """The paper's k1, T_D1, k2, T_D2, k3 [V/rad, s, V/rad, s, V/(rad s)] of a law u = F x_a."""
    F = np.asarray(F, dtype=float).ravel()
    if F.shape != (5,):
        raise ValueError(f"F must hold 5 gains over (phi, phi_dot, psi, psi_dot, xi), got {F.shape}")
    k1, k1td1 = F[2], F[3]
    k2, k2td2 = F[0] + F[2], F[1] + F[3]
    if k1 == 0 or k2 == 0:
        raise ValueError("state feedback has k1 = 0 or k2 = 0: no differentiator realisation exists")
    return {"k1": float(k1), "T_D1": float(k1td1 / k1), "k2": float(k2), "T_D2": float(k2td2 / k2),
            "k3": float(F[4])}


def differentiator_controller(gains: dict, gamma: float, name: str = "K") -> ct.StateSpace:
    """The paper's controller from its gains: u = k1 D1(s) delta + k2 D2(s) phi + k3/s (0 - phi).

    ``D_i(s) = (1 + T_Di s) / (1 + gamma T_Di s)``; states: the two lag filters and the integrator.
    Each ``D_i`` is realised as ``1/gamma + (1 - 1/gamma) / (1 + T_0i s)``, so it needs
    ``T_0i = gamma T_Di > 0``: a design that yields ``T_Di <= 0`` has no stable differentiator and is
    refused with a ValueError.
    """
    gamma = check_positive("gamma", gamma)
    if gamma >= 1:
        raise ValueError(f"gamma must be below 1 (T_0 = gamma T_D is the differentiator's lag), got {gamma}")
    k1, td1, k2, td2, k3 = (gains[k] for k in ("k1", "T_D1", "k2", "T_D2", "k3"))
    for lbl, td in (("T_D1", td1), ("T_D2", td2)):
        if not (np.isfinite(td) and td > 0):
            raise ValueError(f"the design gives {lbl} = {td:.4g} s <= 0: the differentiator "
                             "(1 + T_D s)/(1 + gamma T_D s) would be unstable")
    t01, t02 = gamma * td1, gamma * td2
    # states: f1 (lag of delta), f2 (lag of phi), xi (integrator of -phi); inputs (delta, phi)
    A = np.diag([-1.0 / t01, -1.0 / t02, 0.0])
    B = np.array([[1.0 / t01, 0.0], [0.0, 1.0 / t02], [0.0, -1.0]])
    C = np.array([[k1 * (1.0 - 1.0 / gamma), k2 * (1.0 - 1.0 / gamma), k3]])
    D = np.array([[k1 / gamma, k2 / gamma]])
    return ct.ss(A, B, C, D, inputs=["delta", "phi"], outputs=["u"],
                 states=[f"{name}_lag_delta", f"{name}_lag_phi", f"{name}_xi"], name=name)
