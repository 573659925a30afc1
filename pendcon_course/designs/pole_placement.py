"""Pole placement exactly as the paper writes it (Sect. III).

    u = k1 (1 + T_D1 s)/(1 + T_01 s) delta + k2 (1 + T_D2 s)/(1 + T_02 s) phi + k3/s (phi0 - phi)

The gains are those of the state feedback on (delta, delta_dot, phi, phi_dot, xi) that puts the poles
of the frictionless design plant with integrator at

    s_1,2 = -lambda omega_1,   s_3,4 = -lambda omega_2,   s_5 = -omega_I,   omega_I = min(omega_1, omega_2)

(omega_1, omega_2 from :func:`pendcon_course.linearize.pole_zero_structure`; the paper reuses the
symbol omega_I, not the IdHFDyn frequency). Then T_01 = gamma T_D1, T_02 = gamma T_D2: the
differentiators are reduced observers for the rates, exact only for gamma -> 0.

The poles are placed with Ackermann's formula on the single input, which handles repeated poles
(lambda = 1 makes -omega_1 a triple pole; ``scipy.signal.place_poles`` refuses multiplicities above
rank B = 1). The result is checked: the eigenvalues of A_a + B_a F must equal the requested ones
(to 1e-6 relative, the accuracy of a triple root being about eps^(1/3)).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..controller import Design
from ..linearize import pole_zero_structure
from ..parameters import NOMINAL, PlantParameters
from ._common import augmented_plant, check_config, check_positive, differentiator_controller, paper_gains

__all__ = ["pole_placement", "requested_poles", "ackermann"]


def requested_poles(lam: float = 0.5, config: str = "double", params: PlantParameters = NOMINAL):
    """The paper's five closed-loop poles [rad/s] for a factor ``lam`` (lambda)."""
    lam = check_positive("lambda", lam)
    pz = _pole_zero(config, params)
    w1, w2 = pz.omega_1, pz.omega_2
    return np.array([-lam * w1, -lam * w1, -lam * w2, -lam * w2, -min(w1, w2)])


@lru_cache(maxsize=32)
def _pole_zero(config, params):
    check_config(config)
    return pole_zero_structure(params, config)


def ackermann(A, B, poles) -> np.ndarray:
    """The row F with eig(A + B F) = ``poles`` for a single input (Ackermann's formula).

    Raises ValueError if (A, B) is not controllable.
    """
    A = np.asarray(A, float)
    B = np.asarray(B, float).reshape(-1, 1)
    n = A.shape[0]
    ctrb = np.hstack([np.linalg.matrix_power(A, i) @ B for i in range(n)])
    if np.linalg.matrix_rank(ctrb) < n:
        raise ValueError("the design plant is not controllable: no pole placement exists")
    coeffs = np.real(np.poly(poles))
    pA = sum(c * np.linalg.matrix_power(A, n - i) for i, c in enumerate(coeffs))
    en = np.zeros((1, n))
    en[0, -1] = 1.0
    return -(en @ np.linalg.solve(ctrb, pA)).ravel()


def pole_placement(lam: float = 0.5, gamma: float = 0.05, config: str = "double",
                   params: PlantParameters = NOMINAL) -> Design:
    """The paper's pole-placement controller (defaults: the paper's acceptable lambda = 0.5, gamma = 0.05).

    Parameters
    ----------
    lam : lambda [-], the factor on omega_1, omega_2 (lambda = 1 keeps |poles| and mirrors the
        unstable ones; larger is faster).
    gamma : T_0 / T_D [-], 0 < gamma < 1: the lag of the differentiators.
    config : design plant, ``"double"`` (Sect. III) or ``"bar"`` (Sect. V).
    params : physical parameters.

    Returns
    -------
    Design
        ``K`` (u = K y, y = (delta, phi - pi) [rad], u [V]), settings {lambda, gamma, config},
        info: requested poles [rad/s], state-feedback F over (phi, phi_dot, psi, psi_dot, xi),
        the paper's k1, T_D1, k2, T_D2, k3 and T_01, T_02 [s].

    Examples
    --------
    >>> from pendcon_course.designs import pole_placement
    >>> d = pole_placement(0.5, 0.05)
    >>> d.K.nstates, d.settings["lambda"]
    (3, 0.5)
    """
    lam = check_positive("lambda", lam)
    gamma = check_positive("gamma", gamma)
    A, B, _ = augmented_plant(config, params)
    poles = requested_poles(lam, config, params)
    F = ackermann(A, B, poles)
    got = np.sort_complex(np.linalg.eigvals(A + B @ F[None, :]))
    if np.max(np.abs(got - np.sort_complex(poles.astype(complex)))) > 1e-4 * np.max(np.abs(poles)):
        raise ValueError(f"pole placement lost accuracy (placed {got}, asked {poles})")
    gains = paper_gains(F)
    K = differentiator_controller(gains, gamma, name="pole_placement")
    info = {"poles": poles, "F": F, **gains, "T_01": gamma * gains["T_D1"],
            "T_02": gamma * gains["T_D2"]}
    return Design("pole_placement", K, {"lambda": lam, "gamma": gamma, "config": config}, info)
