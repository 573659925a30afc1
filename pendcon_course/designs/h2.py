"""The H2 controller of Sect. III: the LQ state feedback with a Kalman filter in place of the
differentiators.

The Kalman filter's model is the design plant (frictionless mechanics at up-up) with

* *sensor noise* on both encoders exactly as the encoders make it: quantisation to ``res`` =
  2 pi / 8192 rad gives a uniform error of variance ``res^2 / 12`` per sample, independent from
  sample to sample. Held over the controller's sample time ``T_s`` it is (below the Nyquist frequency
  pi / T_s) white noise of two-sided spectral density ``V = res^2 / 12 * T_s`` [rad^2 s]. *Assumption:*
  the controller runs at ``T_s = 1 ms`` (the sample time of the course's closed-loop runs and
  recordings); it is the ``sample_time`` setting.
* *artificial plant noise* (paper: "there is no physically existing source"): white torques about
  both revolution points, on the generalised coordinates psi and phi, of equal spectral density
  ``sigma_w`` [N^2 m^2 s]: ``x_dot = A x + B u + B_w w`` with ``B_w`` the columns of M^-1 (the mass
  matrix at up-up) in the rate rows. ``sigma_w`` is the only design parameter of the filter.

The integrator state ``xi`` (xi_dot = -phi) is computed from the measured phi, not estimated. The
controller, u = K y with y = (delta, phi), is

    xh_dot = (A - L C_y + B F_x) xh + B k3 xi + L y,     xi_dot = -phi,     u = F_x xh + k3 xi

(F = (F_x, k3) the LQ gain of :func:`pendcon_course.designs.lq.lq_gain`, L the Kalman gain). By the
separation principle the closed loop on the design plant has exactly the LQ poles and the filter
poles eig(A - L C_y).
"""
from __future__ import annotations

import control as ct
import numpy as np
from scipy.linalg import solve_continuous_are

from ..controller import Design
from ..mechanics import equilibrium_state, mass_matrix
from ..parameters import NOMINAL, PlantParameters
from ._common import augmented_plant, check_positive
from .lq import LQ_DEFAULTS, lq_gain

__all__ = ["h2", "kalman_gain", "sensor_noise_density", "noise_input_matrix", "H2_DEFAULTS"]

H2_DEFAULTS = {"sigma_w": 3.0e-8, "r": LQ_DEFAULTS["r"], "q_e": LQ_DEFAULTS["q_e"], "sample_time": 1.0e-3}
"""The course's documented H2 defaults: sigma_w [N^2 m^2 s], r, q_e (the LQ's), sample_time [s]."""


def sensor_noise_density(params: PlantParameters = NOMINAL, sample_time: float = 1.0e-3) -> float:
    """Two-sided spectral density [rad^2 s] of the encoder quantisation noise: res^2 / 12 * T_s."""
    ts = check_positive("sample_time", sample_time)
    return params.encoder_resolution ** 2 / 12.0 * ts


def noise_input_matrix(config: str = "double", params: PlantParameters = NOMINAL) -> np.ndarray:
    """B_w (4 x 2): the state derivative per unit torque [N m] about psi (column 0) and phi (column 1)."""
    x0 = equilibrium_state("up-up", config)
    m = mass_matrix(np.array([x0[2], x0[0], 0.0]), params, config)[:2, :2]  # over (psi, phi)
    minv = np.linalg.inv(m)
    bw = np.zeros((4, 2))
    bw[3, :] = minv[0, :]   # psi_dot row
    bw[1, :] = minv[1, :]   # phi_dot row
    return bw


def kalman_gain(sigma_w: float = H2_DEFAULTS["sigma_w"], config: str = "double",
                params: PlantParameters = NOMINAL, sample_time: float = H2_DEFAULTS["sample_time"]):
    """(L, filter poles, P): the stationary Kalman gain (4 x 2) of the design plant.

    Plant noise: W = sigma_w I_2 [N^2 m^2 s] on B_w; sensor noise: V = res^2/12 T_s I_2 [rad^2 s].
    """
    sigma_w = check_positive("sigma_w", sigma_w)
    _, _, g = augmented_plant(config, params)
    A, Cy = np.asarray(g.A), np.asarray(g.C)
    bw = noise_input_matrix(config, params)
    v = sensor_noise_density(params, sample_time)
    Q = sigma_w * bw @ bw.T
    Q = 0.5 * (Q + Q.T)
    try:
        # filter Riccati equation A P + P A' - P C' V^-1 C P + B_w W B_w' = 0 (the dual of LQ)
        P = solve_continuous_are(A.T, Cy.T, Q, v * np.eye(2))
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ValueError(f"Kalman filter design failed for sigma_w = {sigma_w:g}: "
                         f"{str(exc).splitlines()[0]}") from None
    L = P @ Cy.T / v
    poles = np.linalg.eigvals(A - L @ Cy)
    if not np.all(np.isfinite(L)) or np.max(poles.real) >= 0:
        raise ValueError(f"Kalman filter design failed for sigma_w = {sigma_w:g}: no stabilising solution")
    return L, poles, P


def h2(sigma_w: float = H2_DEFAULTS["sigma_w"], r: float = H2_DEFAULTS["r"], q_e: float = H2_DEFAULTS["q_e"],
       config: str = "double", params: PlantParameters = NOMINAL,
       sample_time: float = H2_DEFAULTS["sample_time"]) -> Design:
    """The H2 controller = LQ gain + Kalman filter.

    Parameters
    ----------
    sigma_w : spectral density [N^2 m^2 s] of the artificial torque noise at both joints (large:
        fast filter, LQ-like, sensitive to the IdHFDyn; small: slow filter, insensitive, worse Nyquist).
    r, q_e : the LQ weights (see :func:`pendcon_course.designs.lq.lq`).
    config : ``"double"`` or ``"bar"``.
    params : physical parameters.
    sample_time : controller sample time [s] that converts the quantisation variance to a density.

    Returns
    -------
    Design
        ``K`` (5 states: the estimate of (phi, phi_dot, psi, psi_dot) and xi), settings
        {sigma_w, r, q_e, sample_time, config}, info: F, L, LQ poles, filter poles [rad/s], V.
    """
    F, lq_poles = lq_gain(r, q_e, config, params)
    L, kf_poles, _ = kalman_gain(sigma_w, config, params, sample_time)
    _, _, g = augmented_plant(config, params)
    A, B, Cy = np.asarray(g.A), np.asarray(g.B), np.asarray(g.C)
    Fx, k3 = F[:4][None, :], F[4]
    AK = np.zeros((5, 5))
    AK[:4, :4] = A - L @ Cy + B @ Fx
    AK[:4, 4] = B[:, 0] * k3
    BK = np.zeros((5, 2))
    BK[:4, :] = L
    BK[4, 1] = -1.0
    CK = np.hstack([Fx, [[k3]]])
    K = ct.ss(AK, BK, CK, np.zeros((1, 2)), inputs=["delta", "phi"], outputs=["u"],
              states=["h2_phi", "h2_phi_dot", "h2_psi", "h2_psi_dot", "h2_xi"], name="h2")
    settings = {"sigma_w": float(sigma_w), "r": float(r), "q_e": float(q_e),
                "sample_time": float(sample_time), "config": config}
    info = {"F": F, "L": L, "lq_poles": lq_poles, "filter_poles": kf_poles,
            "V": sensor_noise_density(params, sample_time)}
    return Design("h2", K, settings, info)
