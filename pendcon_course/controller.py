"""What every design of the course returns: a controller and the settings that made it.

Sign convention (CONTRACT): ``u = K y`` with ``y = (delta, phi - pi)`` [rad] at up-up and ``u`` the
amplifier input [V]; the reference phi0 = 0. ``K`` is a python-control StateSpace with inputs
``delta``, ``phi`` and output ``u``, continuous time.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import control as ct
import numpy as np

__all__ = ["Design", "as_controller"]


def as_controller(K, name: str = "K") -> ct.StateSpace:
    """K as a StateSpace with the course's signal names (inputs delta, phi; output u)."""
    K = ct.ss(K)
    if K.ninputs != 2 or K.noutputs != 1:
        raise ValueError(f"{name}: a controller maps (delta, phi) to u; got {K.ninputs} inputs and "
                         f"{K.noutputs} outputs")
    return ct.ss(K.A, K.B, K.C, K.D, inputs=["delta", "phi"], outputs=["u"], name=name,
                 states=[f"{name}_x{i}" for i in range(K.nstates)])


@dataclass
class Design:
    """A designed controller: ``K`` (u = K y), its ``name``, the ``settings`` that made it (JSON-able)
    and ``info`` (anything else a notebook may show: gamma, poles, iteration history...)."""

    name: str
    K: ct.StateSpace
    settings: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        self.K = as_controller(self.K, self.name)
        if not (np.all(np.isfinite(self.K.A)) and np.all(np.isfinite(self.K.B))
                and np.all(np.isfinite(self.K.C)) and np.all(np.isfinite(self.K.D))):
            raise ValueError(f"{self.name}: controller matrices contain NaN or inf")
