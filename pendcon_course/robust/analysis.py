"""Frequency- and time-domain quantities of Sect. IV for any controller u = K y (CONTRACT sign).

With u = K y + d at the plant input (positive feedback, as in :mod:`pendcon_course.evaluation`),
the loop broken at the plant input is L_i = -K G, S_i = 1/(1 + L_i), T_i = L_i/(1 + L_i), and the
transfer function from the input disturbance d [V] to y = (delta, phi) [rad] is G S_o = G S_i
(2 x 1, its singular value is its Euclidean norm).
"""
from __future__ import annotations

import numpy as np

from ..evaluation import disturbance_response, evaluation_plants, loop_response, lti, ti_rolloff
from ..plant import Plant
from .lft import FreqResp

__all__ = ["gso_ti", "rolloff", "disturbance_metrics", "design_mechanics"]


def design_mechanics() -> object:
    """The plant the T_i roll-off is measured on (mechanics alone, as evaluation.ti_rolloff)."""
    return Plant.nominal().mechanics_lti("up-up")


def gso_ti(K, plant, omega):
    """(|G S_o|, |T_i|) over omega [rad/s] for the controller K on ``plant`` (a Plant or an LTI)."""
    omega = np.asarray(omega, float)
    L = loop_response(K, plant, omega)
    G = lti(plant)
    Gw = FreqResp(G.A, G.B, G.C, G.D)(omega)[:, :, 0]
    gso = np.linalg.norm(Gw, axis=1) / np.abs(1.0 + L)
    return gso, np.abs(L / (1.0 + L))


def rolloff(K, band=(1.0e3, 1.0e4)) -> float:
    """T_i roll-off [dB/decade] on the design mechanics (evaluation.ti_rolloff)."""
    return ti_rolloff(K, design_mechanics(), band)


def disturbance_metrics(K, plant_name: str = "extended", t_final: float = 3.0, d: float = 6.0):
    """Run the 6 V disturbance on an evaluation plant; returns (SimResult, metrics dict)."""
    plant = evaluation_plants()[plant_name]
    r = disturbance_response(K, plant, d=d, t_final=t_final)
    e = np.abs(r.phi - np.pi)
    late = e[r.t >= r.t[-1] - 0.5] if r.t.size else e
    m = {"survives": not r.aborted, "peak_phi": float(np.max(e)), "peak_u": float(np.max(np.abs(r.u))),
         "peak_i": float(np.max(np.abs(r.i))), "final_phi_band": float(np.max(late)),
         "t_final": float(t_final)}
    return r, m
