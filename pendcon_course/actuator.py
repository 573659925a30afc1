"""The actuator chain: u -> voltage limit -> PWM lag -> [extensions] -> torque k u_eff about D1.

``u`` [V] is the voltage at the PWM amplifier's input (CONTRACT). The chain after the limit is linear;
its blocks, in signal order:

* ``gain``       input gain factor [-] (a gain error of the amplifier or motor constant),
* PWM lag        1 / (T_pwm s + 1), T_pwm = 0.35 ms (paper Sect. II),
* ``lag``        an extra first-order lag 1 / (T s + 1), T [s],
* ``delay``      an input dead time tau [s] (exact in simulation, Pade approximant in linear analysis),
* ``allpass``    the paper's electronic circuit G_el(s) = (1 - T_A s) / (1 + T_A s), T_A [s] (Sect. IV),
* ``resonance``  the identified high-frequency dynamics H(s) of (2.3), (omega [rad/s], damping, k):
                 H(s) = ((1 + k) s^2 + 2 d w s + w^2) / (s^2 + 2 d w s + w^2).

All blocks have unit DC gain except ``gain``. Linear analysis (:func:`chain_lti`) and the simulator use
this same chain, so an extension switched on here is switched on everywhere.

A torque-input rig (``PlantParameters.input == "torque"``) has no amplifier: ``u`` is the torque about
D1 [N m], :meth:`Actuator.nominal` gives it no PWM lag, its limit is ``u_max`` [N m] (or none), and the
torque gain ``k`` is 1 (:attr:`PlantParameters.k`).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, replace

import control as ct
import numpy as np

from .parameters import NOMINAL, PlantParameters

__all__ = ["Resonance", "Actuator", "chain_lti", "chain_matrices", "resonance_tf", "allpass_tf", "PAPER_RESONANCE",
           "series_plant"]


@dataclass(frozen=True)
class Resonance:
    """Parameters of H(s), eq. (2.3): omega [rad/s], damping [-], k [-]."""

    omega: float
    damping: float
    k: float

    def __post_init__(self):
        if not (self.omega > 0 and self.damping > 0 and self.k > -1):
            raise ValueError(f"resonance needs omega > 0, damping > 0, k > -1; got {self}")


PAPER_RESONANCE = Resonance(NOMINAL.omega_I, NOMINAL.d_I, NOMINAL.k_I)
"""The paper's IdHFDyn: omega_I = 2600 rad/s, d_I = 0.04, k_I = 190."""


@dataclass(frozen=True)
class Actuator:
    """One configuration of the actuator chain; ``None`` / 0 / 1 switch a block off.

    Examples
    --------
    >>> from pendcon_course.actuator import Actuator, PAPER_RESONANCE
    >>> a = Actuator(resonance=PAPER_RESONANCE)
    >>> a.u_max, a.T_pwm
    (10.0, 0.00035)
    """

    u_max: float | None = NOMINAL.u_max   # [V]; None = ideal amplifier (--no-limits)
    T_pwm: float = NOMINAL.T_pwm          # [s]
    gain: float = 1.0                     # [-]
    lag: float = 0.0                      # [s] extra first-order lag
    delay: float = 0.0                    # [s] input dead time
    allpass: float = 0.0                  # [s] T_A of G_el; 0 = off
    resonance: Resonance | None = None    # H(s) of (2.3); None = off

    def with_(self, **changes) -> "Actuator":
        """A copy with some blocks changed."""
        return replace(self, **changes)

    @classmethod
    def nominal(cls, p: PlantParameters = NOMINAL) -> "Actuator":
        """The nominal model's actuator: limit and PWM lag only (a torque-input rig: the limit only;
        ``u_max`` None or inf: no limit)."""
        u_max = None if p.u_max is None or not np.isfinite(p.u_max) else float(p.u_max)
        return cls(u_max=u_max, T_pwm=0.0 if p.input == "torque" else p.T_pwm)

    @classmethod
    def extended(cls, p: PlantParameters = NOMINAL, resonance: Resonance | None = None) -> "Actuator":
        """The extended model: nominal plus the IdHFDyn (the paper's values unless given)."""
        return cls.nominal(p).with_(resonance=resonance or Resonance(p.omega_I, p.d_I, p.k_I))


def resonance_tf(r: Resonance) -> ct.TransferFunction:
    """H(s) of eq. (2.3)."""
    w, d, k = r.omega, r.damping, r.k
    return ct.tf([1.0 + k, 2 * d * w, w * w], [1.0, 2 * d * w, w * w])


def allpass_tf(T_A: float) -> ct.TransferFunction:
    """G_el(s) = (1 - T_A s) / (1 + T_A s)."""
    return ct.tf([-T_A, 1.0], [T_A, 1.0])


@functools.lru_cache(maxsize=512)
def chain_matrices(a: Actuator, pade_order: int = 6) -> tuple:
    """(A, B, C, D) of :func:`chain_lti` as read-only arrays, cached per actuator (the simulator sets
    up many runs of the same chain: building the StateSpace costs milliseconds, the lookup nothing)."""
    sys = ct.tf([a.gain], [1.0])
    if a.T_pwm > 0:
        sys = sys * ct.tf([1.0], [a.T_pwm, 1.0])
    if a.lag > 0:
        sys = sys * ct.tf([1.0], [a.lag, 1.0])
    if a.delay > 0:
        num, den = ct.pade(a.delay, pade_order)
        sys = sys * ct.tf(num, den)
    if a.allpass > 0:
        sys = sys * allpass_tf(a.allpass)
    if a.resonance is not None:
        sys = sys * resonance_tf(a.resonance)
    out = ct.ss(sys)
    mats = tuple(np.array(M, dtype=float) for M in (out.A, out.B, out.C, out.D))
    for M in mats:
        M.setflags(write=False)
    return mats


def chain_lti(a: Actuator, pade_order: int = 6) -> ct.StateSpace:
    """The linear part of the chain after the limit: input ``u`` [V] -> output ``u_eff`` [V].

    The torque is k * u_eff [N m]. A delay is replaced by its Pade approximant of ``pade_order``.
    """
    A, B, C, D = chain_matrices(a, pade_order)
    return ct.ss(A.copy(), B.copy(), C.copy(), D.copy(), inputs=["u"], outputs=["u_eff"],
                 name="actuator")


def series_plant(g: ct.StateSpace, a: Actuator, pade_order: int = 6) -> ct.StateSpace:
    """The linear plant u -> (delta, phi): the actuator chain (no limit) in series with ``g``.

    States: those of ``g`` first, then the chain's (named ``act0``, ``act1``, ...). ``g``'s input is the
    torque per volt input of :func:`pendcon_course.linearize.linear_model`.
    """
    c = chain_lti(a, pade_order)
    ng, na = g.nstates, c.nstates
    A = np.block([[g.A, g.B @ c.C], [np.zeros((na, ng)), c.A]])
    B = np.vstack([g.B @ c.D, c.B])
    C = np.hstack([g.C, g.D @ c.C])
    D = g.D @ c.D
    states = list(g.state_labels) + [f"act{i}" for i in range(na)]
    return ct.ss(A, B, C, D, inputs=["u"], outputs=list(g.output_labels), states=states,
                 name=f"{g.name}_with_actuator")
