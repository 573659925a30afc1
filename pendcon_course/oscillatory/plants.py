"""The two plants of Sect. V and the linearised coupling between spring and pendulum.

* the *design plant* (``bar``): the horizontal bar with both masses m0 fixed on it. J1 grows by
  2 m0 L0^2 + J_bar; nothing else changes. Every Sect. V controller is designed on it;
* the *plant met* (``spring``): one mass on its spring (stiffness c, state z [m]). Linearised at up-up
  (paper Sect. V, with phi and z deviations)::

      m2 l2 L psi'' + J1 phi'' - (m1 l1 + m2 L) g phi = m0 L0 z'' + M_a
      m0 L0 phi'' + m0 z'' + c z = 0

  The first equation sees ``m0 L0 z''`` as an oscillatory disturbance torque [N m]; the second is
  driven by phi''. That is the coupling: the spring's open-loop poles +-j sqrt(c/m0) (without the
  pendulum) move into either half plane once the loop is closed.

Both plants are the *extended* ones (mechanics with friction, PWM lag, voltage limit, the IdHFDyn H(s)
identified from ``data/``), the same as :func:`pendcon_course.evaluation.evaluation_plants` uses, so
the numbers here and in ``summary.json`` agree.
"""
from __future__ import annotations

import numpy as np

from ..evaluation import evaluation_plants
from ..parameters import NOMINAL, PlantParameters
from ..plant import Plant

__all__ = ["bar_plant", "spring_plant", "spring_frequency", "coupling_equations"]


def bar_plant(params: PlantParameters = NOMINAL) -> Plant:
    """The Sect. V design plant: bar with both masses fixed, extended actuator chain."""
    return evaluation_plants("bar", params)["extended"]


def spring_plant(params: PlantParameters = NOMINAL) -> Plant:
    """The plant Sect. V's controllers meet: one mass on its spring, extended actuator chain."""
    return evaluation_plants("bar", params)["spring"]


def spring_frequency(params: PlantParameters = NOMINAL) -> float:
    """sqrt(c / m0) [rad/s]: the spring-mass eigenfrequency with the pendulum held still."""
    if params.m0 <= 0 or params.c <= 0:
        raise ValueError(f"spring needs m0 > 0 and c > 0, got m0 = {params.m0}, c = {params.c}")
    return float(np.sqrt(params.c / params.m0))


def coupling_equations(params: PlantParameters = NOMINAL) -> dict:
    """The coefficients of the two linearised Sect. V equations (see the module docstring), SI.

    Returns ``{"m2_l2_L": [kg m^2], "J1": [kg m^2], "gravity": (m1 l1 + m2 L) g [N m],
    "m0_L0": [kg m], "m0": [kg], "c": [N/m], "omega_spring": sqrt(c/m0) [rad/s],
    "torque_per_z": m0 L0 c / m0 = L0 c [N m / m]}``; the last is the amplitude of the disturbance
    torque m0 L0 z'' per metre of spring oscillation at the spring's own frequency (z'' = -c/m0 z).
    """
    p = params
    return {"m2_l2_L": p.b, "J1": p.J1("spring"), "gravity": p.a1, "m0_L0": p.m0 * p.L0, "m0": p.m0,
            "c": p.c, "omega_spring": spring_frequency(p), "torque_per_z": p.L0 * p.c}
