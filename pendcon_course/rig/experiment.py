"""What an experiment on a rig is: its description, its input signal and its controller, on the device.

An :class:`Experiment` is what the host sends (``START_EXPERIMENT``); :func:`waveform` is the input the
device generates from it, sample by sample, so the host's timing never enters the signal. A closed
loop carries a discrete-time controller (:func:`discretise`): ``x[k+1] = A x[k] + B e[k]``,
``u[k] = C x[k] + D e[k]``, ``e = (delta, phi) - y0`` [rad], ``u`` [V] (the CONTRACT's u = K y).

Examples
--------
>>> from pendcon_course.rig.experiment import Experiment, waveform
>>> e = Experiment("step", amplitude=1.0, duration=0.01, sample_time=1e-3, t_step=0.005)
>>> e.n_samples, [waveform(e, k) for k in (4, 5)]
(10, [0.0, 1.0])
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import control as ct
import numpy as np

from ..mechanics import EQUILIBRIA

__all__ = ["Experiment", "waveform", "discretise", "DiscreteController", "KINDS"]

KINDS = ("step", "sine", "chirp", "closed_loop", "free", "host_loop")


@dataclass
class DiscreteController:
    """A controller as the device runs it (matrices at ``sample_time`` [s]; inputs (delta, phi)
    minus ``y0`` [rad], output u [V])."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    y0: np.ndarray
    sample_time: float
    name: str = "K"

    @property
    def nstates(self) -> int:
        return int(self.A.shape[0])


def discretise(K, sample_time: float, equilibrium: str = "up-up", name: str | None = None,
               method: str = "tustin") -> DiscreteController:
    """The device form of a controller ``u = K y`` (python-control StateSpace, inputs (delta, phi)).

    A continuous ``K`` is discretised at ``sample_time`` [s] (Tustin by default); a discrete one must
    already have that dt. ``y0`` is the equilibrium's (delta, phi).
    """
    if not isinstance(K, ct.StateSpace):
        try:
            K = ct.ss(K)
        except Exception as exc:  # noqa: BLE001 - one clear line
            raise ValueError(f"controller: cannot convert {type(K).__name__} to a StateSpace ({exc})")
    if K.ninputs != 2 or K.noutputs != 1:
        raise ValueError(f"controller: needs inputs (delta, phi) and output u; got {K.ninputs} inputs, "
                         f"{K.noutputs} outputs")
    if not (np.isfinite(sample_time) and sample_time > 0):
        raise ValueError(f"sample_time must be a positive number of seconds, got {sample_time!r}")
    if K.isctime():
        Kd = ct.c2d(K, sample_time, method=method) if K.nstates else ct.ss([], [], [], K.D, sample_time)
    else:
        if abs(float(K.dt) - sample_time) > 1e-9 * sample_time:
            raise ValueError(f"controller: discrete with dt {K.dt} s, the experiment's sample time is "
                             f"{sample_time} s")
        Kd = K
    n = Kd.nstates
    A = np.asarray(Kd.A, float).reshape(n, n)
    B = np.asarray(Kd.B, float).reshape(n, 2)
    C = np.asarray(Kd.C, float).reshape(1, n)
    D = np.asarray(Kd.D, float).reshape(1, 2)
    if not all(np.all(np.isfinite(M)) for M in (A, B, C, D)):
        raise ValueError("controller: matrices contain NaN or inf")
    if n > 32:
        raise ValueError(f"controller: {n} states; the device takes at most 32")
    if equilibrium not in EQUILIBRIA:
        raise ValueError(f"unknown equilibrium {equilibrium!r}: use one of {', '.join(EQUILIBRIA)}")
    phi_e, delta_e = EQUILIBRIA[equilibrium]
    return DiscreteController(A, B, C, D, np.array([delta_e, phi_e]), float(sample_time),
                              name or (K.name if getattr(K, "name", None) else "K"))


@dataclass
class Experiment:
    """An experiment as the device runs it.

    Parameters
    ----------
    kind : ``step``, ``sine``, ``chirp``, ``closed_loop``, ``free`` (u = 0) or ``host_loop``.
    duration : [s]; the device records ``n_samples = round(duration / sample_time)`` samples.
    sample_time : [s].
    amplitude : [V] step height, sine or chirp amplitude.
    frequency : [rad/s] (sine).
    w0, w1 : [rad/s] start and end of the logarithmic chirp.
    t_step : [s] time of the step.
    disturbance : [V] known input disturbance added to the controller output from ``d_start`` [s]
        (closed loop).
    equilibrium : where the rig sits when the experiment begins.
    controller : a :class:`DiscreteController` (closed loop).
    """

    kind: str
    duration: float
    sample_time: float = 1e-3
    amplitude: float = 0.0
    frequency: float = 0.0
    w0: float = 0.0
    w1: float = 0.0
    t_step: float = 0.0
    disturbance: float = 0.0
    d_start: float = 0.0
    equilibrium: str = "down-down"
    controller: DiscreteController | None = field(default=None, repr=False)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown experiment {self.kind!r}: use one of {', '.join(KINDS)}")
        for name in ("duration", "sample_time"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number of seconds, got {v!r}")
        for name in ("amplitude", "frequency", "w0", "w1", "t_step", "disturbance", "d_start"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"{name} must be a finite number, got {v!r}")
        if self.equilibrium not in EQUILIBRIA:
            raise ValueError(f"unknown equilibrium {self.equilibrium!r}: use one of "
                             f"{', '.join(EQUILIBRIA)}")
        if self.kind == "sine" and self.frequency <= 0:
            raise ValueError(f"a sine needs frequency > 0 rad/s, got {self.frequency!r}")
        if self.kind == "chirp" and not (0 < self.w0 < self.w1):
            raise ValueError(f"a chirp needs 0 < w0 < w1 [rad/s], got w0={self.w0!r}, w1={self.w1!r}")
        if self.kind == "closed_loop":
            if self.controller is None:
                raise ValueError("a closed_loop experiment needs a controller")
            if abs(self.controller.sample_time - self.sample_time) > 1e-9 * self.sample_time:
                raise ValueError("the controller's sample time differs from the experiment's")
        if self.n_samples < 2:
            raise ValueError(f"duration {self.duration} s at sample_time {self.sample_time} s gives "
                             f"fewer than 2 samples")

    @property
    def n_samples(self) -> int:
        return int(round(self.duration / self.sample_time))

    @property
    def csv_experiment(self) -> str:
        """The CONTRACT's experiment name (a host loop is a closed loop)."""
        return "closed_loop" if self.kind == "host_loop" else self.kind

    def metadata(self) -> dict:
        """The CONTRACT metadata for the recording."""
        m = {"experiment": self.csv_experiment, "equilibrium": self.equilibrium,
             "sample_time": float(self.sample_time)}
        if self.kind in ("step", "sine", "chirp"):
            m["amplitude"] = float(self.amplitude)
        if self.kind == "step":
            m["t_step"] = float(self.t_step)
        if self.kind == "sine":
            m["frequency"] = float(self.frequency)
        if self.kind == "chirp":
            m["w0"], m["w1"] = float(self.w0), float(self.w1)
        if self.kind in ("closed_loop", "host_loop"):
            m["disturbance"] = float(self.disturbance)
            m["d_start"] = float(self.d_start)
        return m


def waveform(e: Experiment, k: int) -> float:
    """The open-loop input u [V] at sample ``k`` (step, sine, chirp; 0 otherwise)."""
    t = k * e.sample_time
    if e.kind == "step":
        return float(e.amplitude) if t >= e.t_step - 1e-12 else 0.0
    if e.kind == "sine":
        return float(e.amplitude * math.sin(e.frequency * t))
    if e.kind == "chirp":
        c = math.log(e.w1 / e.w0) / e.duration
        return float(e.amplitude * math.sin(e.w0 * (math.exp(c * t) - 1.0) / c))
    return 0.0


def disturbance(e: Experiment, k: int) -> float:
    """The injected input disturbance d [V] at sample ``k`` (closed loops)."""
    if e.kind in ("closed_loop", "host_loop") and k * e.sample_time >= e.d_start - 1e-12:
        return float(e.disturbance)
    return 0.0
