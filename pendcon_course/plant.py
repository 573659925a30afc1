"""A plant = physical parameters + configuration + actuator chain: what the simulator and the linear
analysis both take, so the two can never disagree about which model they mean.

Examples
--------
>>> from pendcon_course.plant import Plant
>>> nominal = Plant()                      # double pendulum, limit + PWM lag, friction on
>>> extended = Plant.extended()            # ... plus the paper's IdHFDyn H(s)
>>> extended.linear("up-up").nstates      # 4 mechanical + 1 PWM + 2 resonance states
7
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import control as ct

from .actuator import Actuator, Resonance, series_plant
from .linearize import linear_model
from .parameters import NOMINAL, PlantParameters

__all__ = ["Plant"]


@dataclass(frozen=True)
class Plant:
    """The plant the course simulates and analyses.

    Parameters
    ----------
    params : physical parameters (SI), see :mod:`pendcon_course.parameters`.
    config : ``"double"``, ``"bar"`` or ``"spring"`` (see :mod:`pendcon_course.mechanics`).
    actuator : the chain u -> limit -> PWM -> extensions (see :mod:`pendcon_course.actuator`); default
        (``None``): ``Actuator.nominal(params)``, the rig's own limit and PWM lag (none on a
        torque-input rig).
    friction : Coulomb and viscous friction on (simulation only; linear models are frictionless
        unless ``viscous=True`` is asked of :meth:`linear`).
    """

    params: PlantParameters = NOMINAL
    config: str = "double"
    actuator: Actuator | None = None
    friction: bool = True

    def __post_init__(self):
        if self.actuator is None:
            object.__setattr__(self, "actuator", Actuator.nominal(self.params))

    @classmethod
    def nominal(cls, config: str = "double", params: PlantParameters = NOMINAL) -> "Plant":
        """Euler-Lagrange model with friction and the actuator (limit, PWM lag)."""
        return cls(params, config, Actuator.nominal(params))

    @classmethod
    def extended(cls, config: str = "double", params: PlantParameters = NOMINAL,
                 resonance: Resonance | None = None) -> "Plant":
        """The nominal model plus the identified high-frequency dynamics (the paper's by default)."""
        return cls(params, config, Actuator.extended(params, resonance))

    def with_(self, **changes) -> "Plant":
        """A copy with fields changed; actuator blocks can be given directly (``delay=0.01``)."""
        act = {k: changes.pop(k) for k in list(changes) if hasattr(self.actuator, k)}
        p = replace(self, **changes)
        return replace(p, actuator=p.actuator.with_(**act)) if act else p

    def mechanics_lti(self, equilibrium: str = "up-up", viscous: bool = False) -> ct.StateSpace:
        """The linearised mechanics alone (CONTRACT's plant.json matrices at up-up)."""
        return linear_model(equilibrium, self.params, self.config, viscous)

    def linear(self, equilibrium: str = "up-up", viscous: bool = False,
               pade_order: int = 6) -> ct.StateSpace:
        """The linearised plant with its actuator chain in series (the limit left out)."""
        return series_plant(self.mechanics_lti(equilibrium, viscous), self.actuator, pade_order)
