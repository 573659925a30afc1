"""The reference rig: the stand-in for the real pendulum that synthesises the course's "recorded" data.

There is no real rig here. Every file in ``data/`` and every run of the simulated rig comes from this
module: the nonlinear model of :mod:`pendcon_course.mechanics` with

* a *hidden effect* in the actuator or the friction (by default the paper's IdHFDyn, eq. (2.3)),
* small, documented deviations of the physical parameters from nominal (:data:`DEFAULT_DEVIATIONS`:
  a real rig never matches its model exactly),
* encoder quantisation (2 pi / 8192 rad) with a little analogue jitter before it (``noise_counts``).

Everything is seeded and reproducible: the same seed gives the same file, bit for bit.

Examples
--------
>>> from pendcon_course.refrig import ReferenceRig
>>> rig = ReferenceRig(seed=1)
>>> rec = rig.step(amplitude=1.0, sample_time=1e-3, duration=0.5)
>>> rec.experiment, len(rec)
('step', 500)
"""
from __future__ import annotations

import zlib
from dataclasses import dataclass, field

import numpy as np

from .actuator import PAPER_RESONANCE
from .dataio import Record
from .causes import FITTED, get as get_cause
from .extension import EXTENSION_CAUSES, with_extension
from .parameters import NOMINAL, PlantParameters
from .plant import Plant
from .simulate import Simulator

__all__ = ["Effect", "ReferenceRig", "CAUSES", "EFFECT_RANGES", "draw_effect", "cause_rng", "draw_rig",
           "DEFAULT_DEVIATIONS",
           "SECTION_II_PLAN", "section_ii_experiments",
           "PAPER_EFFECT"]

CAUSES = EXTENSION_CAUSES

EFFECT_RANGES = {c.name: {q.name: q.draw[1:] for q in c.params if q.draw} for c in FITTED
                 if any(q.draw for q in c.params)}
"""The ranges the parametric draws come from (read from :data:`pendcon_course.causes.CAUSES`, where
each :class:`~pendcon_course.causes.Param` says whether uniform or log-uniform); friction and
``parameters`` draw scale factors (:meth:`pendcon_course.causes.Cause.draw`)."""


@dataclass(frozen=True)
class Effect:
    """A hidden effect: ``cause`` (one of :data:`CAUSES`) and its CONTRACT parameters.

    The parameters of each cause are :data:`pendcon_course.causes.CAUSES`'s (``parameters``: any
    PlantParameters field or base parameter).
    """

    cause: str
    parameters: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.cause not in CAUSES:
            raise ValueError(f"unknown cause {self.cause!r}: use one of {', '.join(CAUSES)}")

    def apply(self, plant: Plant) -> Plant:
        """The plant with this effect built in."""
        return with_extension(plant, self.cause, self.parameters)


PAPER_EFFECT = Effect("resonance", {"omega": PAPER_RESONANCE.omega, "damping": PAPER_RESONANCE.damping,
                                    "k": PAPER_RESONANCE.k})
"""The effect the bundled data contain: the paper's IdHFDyn."""


def draw_effect(cause: str, rng: np.random.Generator, p: PlantParameters = NOMINAL) -> Effect:
    """An effect of ``cause`` drawn as :meth:`pendcon_course.causes.Cause.draw` says (``p``: the rig's
    parameters, for draws relative to them)."""
    c = get_cause(cause)
    if c.name not in CAUSES:
        raise ValueError(f"unknown cause {cause!r}: use one of {', '.join(CAUSES)}")
    return Effect(c.name, c.draw(rng, p))


def cause_rng(cause: str, seed: int) -> np.random.Generator:
    """A generator seeded by (cause, seed): different causes get different draws for the same seed
    (the cause's name enters as its crc32)."""
    return np.random.default_rng([zlib.crc32(cause.encode()), int(seed)])


def draw_rig(rng: np.random.Generator, p: PlantParameters = NOMINAL) -> PlantParameters:
    """A randomly drawn rig around ``p``: masses, lengths, inertias x(0.7-1.3), friction of both joints
    x(0.3-3) (:data:`pendcon_course.causes.RIG_DRAW`)."""
    return p.with_(**get_cause("parameters").draw(rng, p))


DEFAULT_DEVIATIONS = {"m2": 1.01, "l2": 0.995, "J1S": 1.02, "r_psi_c": 1.10, "r_psi_v": 0.9}
"""Multiplicative deviations of the true rig from the nominal parameters (1-10 %, as a real rig's would
be). They are not invisible: on the long step they leave about 1.5 encoder counts RMS of misfit
against 0.4 counts of noise, which the diagnosis must not mistake for an effect when it has the whole
Sect. II data set. ``data/README.md`` lists them."""


class ReferenceRig:
    """The synthetic rig. ``effect=None`` means the paper's IdHFDyn; ``Effect("none")`` none at all.

    Parameters
    ----------
    seed : seeds the encoder jitter (and nothing else: the effect is given, not drawn).
    effect : the hidden effect (:class:`Effect`).
    deviations : multiplicative parameter deviations (``{}`` for a rig exactly at nominal).
    noise_counts : standard deviation of the analogue jitter before quantisation, in encoder counts.
    config : mechanical configuration (``double``, ``bar``, ``spring``).
    """

    def __init__(self, seed: int = 0, effect: Effect | None = None, deviations: dict | None = None,
                 noise_counts: float = 0.3, config: str = "double", params: PlantParameters = NOMINAL):
        self.seed = seed
        self.effect = PAPER_EFFECT if effect is None else effect
        self.deviations = dict(DEFAULT_DEVIATIONS if deviations is None else deviations)
        true = params.with_(**{k: getattr(params, k) * f for k, f in self.deviations.items()})
        self.nominal_params = params
        self.plant = self.effect.apply(Plant.nominal(config, true))
        self.noise_counts = float(noise_counts)
        self.rng = np.random.default_rng(seed)

    @property
    def resolution(self) -> float:
        """Encoder resolution [rad/count]."""
        return self.nominal_params.encoder_resolution

    def measure(self, angle: np.ndarray) -> np.ndarray:
        """What an encoder reads: jitter, then quantisation to whole counts [rad]."""
        res = self.resolution
        jitter = self.rng.normal(0.0, self.noise_counts * res, np.shape(angle)) if self.noise_counts else 0
        return res * np.floor((np.asarray(angle) + jitter) / res + 0.5)

    def _meta(self, experiment, equilibrium, sample_time, **extra):
        meta = {"experiment": experiment, "equilibrium": equilibrium, "sample_time": float(sample_time)}
        meta.update({k: v for k, v in extra.items() if v is not None})
        meta.setdefault("description", "synthesized by pendcon_course.refrig.ReferenceRig "
                                       f"(seed {self.seed}); not a real measurement")
        return meta

    def simulator(self, sample_time: float, controller=None, equilibrium: str = "down-down",
                  **kw) -> Simulator:
        """A stateful simulator of the true rig (the simulated rig of :mod:`pendcon_course.rig`)."""
        noise = self.noise_counts * self.resolution
        return Simulator(self.plant, sample_time, controller, equilibrium=equilibrium,
                         quantize=controller is not None, noise_std=noise if controller is not None else 0,
                         seed=self.rng.integers(2 ** 31), **kw)

    def open_loop(self, u, sample_time: float, experiment: str, equilibrium: str = "down-down",
                  **meta) -> Record:
        """Apply the input sequence ``u`` [V] (ZOH) from rest and record what the encoders read
        (true angles + the rig's encoder offsets ``offset_phi``, ``offset_delta``, as in
        :meth:`closed_loop`; zero on the course's rig)."""
        u = np.asarray(u, dtype=float)
        res = self.simulator(sample_time, equilibrium=equilibrium).run(u.size, u=u)
        cols = {"t": res.t, "u": u, "phi": self.measure(res.phi_meas), "delta": self.measure(res.delta_meas)}
        return Record(self._meta(experiment, equilibrium, sample_time, **meta), cols)

    def step(self, amplitude: float, sample_time: float, duration: float, t_step: float = 0.0,
             equilibrium: str = "down-down", **meta) -> Record:
        """A voltage step of ``amplitude`` [V] at ``t_step`` [s]."""
        n = int(round(duration / sample_time))
        u = np.where(np.arange(n) * sample_time >= t_step - 1e-12, amplitude, 0.0)
        return self.open_loop(u, sample_time, "step", equilibrium, amplitude=float(amplitude), **meta)

    def sine(self, amplitude: float, frequency: float, sample_time: float, duration: float,
             equilibrium: str = "down-down", **meta) -> Record:
        """u = amplitude sin(frequency t) [V], frequency in rad/s."""
        n = int(round(duration / sample_time))
        u = amplitude * np.sin(frequency * np.arange(n) * sample_time)
        return self.open_loop(u, sample_time, "sine", equilibrium, amplitude=float(amplitude),
                              frequency=float(frequency), **meta)

    def chirp(self, amplitude: float, w0: float, w1: float, sample_time: float, duration: float,
              equilibrium: str = "down-down", **meta) -> Record:
        """A logarithmic chirp from w0 to w1 [rad/s] over ``duration`` [s]."""
        n = int(round(duration / sample_time))
        t = np.arange(n) * sample_time
        k = np.log(w1 / w0) / duration
        u = amplitude * np.sin(w0 * (np.exp(k * t) - 1.0) / k)
        return self.open_loop(u, sample_time, "chirp", equilibrium, amplitude=float(amplitude),
                              w0=float(w0), w1=float(w1), **meta)

    def closed_loop(self, controller, controller_name: str, t_final: float, sample_time: float = 1e-3,
                    disturbance=0.0, x0=None, abort_angle: float | None = 1.0, **meta) -> Record:
        """Run a controller (u = K y) at up-up with an input disturbance [V] and record it.

        The record's ``u`` is the commanded amplifier input (controller output plus ``d``), ``d`` the
        known disturbance, ``i`` the motor current; ``phi``/``delta`` are what the encoders read (the
        controller saw the same). The run ends early when |phi - pi| > ``abort_angle`` (fallen).
        """
        sim = self.simulator(sample_time, controller, equilibrium="up-up", x0=x0,
                             abort_angle=abort_angle)
        n = int(round(t_final / sample_time))
        res = sim.run(n, d=disturbance)
        cols = {"t": res.t, "u": res.u, "phi": res.y_meas[:, 1], "delta": res.y_meas[:, 0],
                "i": res.i, "d": res.d}
        extra = {"controller": controller_name}
        if res.aborted:
            extra["fell_at"] = float(res.t[-1])
        return Record(self._meta("closed_loop", "up-up", sample_time, **extra, **meta), cols)


SECTION_II_PLAN = (
    # (file stem, kind, keyword arguments): the open-loop experiments of Sect. II at down-down
    ("step_long", "step", {"amplitude": 2.0, "sample_time": 1e-3, "duration": 3.0, "t_step": 0.1}),
    ("step_fast", "step", {"amplitude": 8.0, "sample_time": 2e-5, "duration": 0.04, "t_step": 0.002}),
    ("sine_50", "sine", {"amplitude": 2.0, "frequency": 50.0, "sample_time": 1e-3, "duration": 1.5}),
    ("sine_300", "sine", {"amplitude": 5.0, "frequency": 300.0, "sample_time": 1e-4, "duration": 0.2}),
    ("sine_1500", "sine", {"amplitude": 5.0, "frequency": 1500.0, "sample_time": 5e-5, "duration": 0.1}),
    ("sine_2000", "sine", {"amplitude": 5.0, "frequency": 2000.0, "sample_time": 5e-5, "duration": 0.1}),
    ("sine_2470", "sine", {"amplitude": 5.0, "frequency": 2470.0, "sample_time": 5e-5, "duration": 0.2}),
    ("sine_3000", "sine", {"amplitude": 5.0, "frequency": 3000.0, "sample_time": 5e-5, "duration": 0.1}),
    ("sine_4000", "sine", {"amplitude": 5.0, "frequency": 4000.0, "sample_time": 5e-5, "duration": 0.1}),
    ("chirp", "chirp", {"amplitude": 5.0, "w0": 200.0, "w1": 6000.0, "sample_time": 5e-5,
                        "duration": 0.5}),
)
"""The course's open-loop protocol (Sect. II), the same for ``data/`` and for the hidden-effect tests.

Amplitudes are chosen as an experimenter would: the long step swings the hanging pendulum by some
hundred encoder counts; the 8 V fast step is the largest step that stays inside the 10 V limit, so the
ringing of the IdHFDyn (a fraction of a count per volt) shows as a few counts; the 5 V sines give a
response of several counts at 2470 rad/s with the IdHFDyn and about 0.01 count without it."""


def section_ii_experiments(rig: "ReferenceRig", plan=SECTION_II_PLAN) -> dict:
    """Run the open-loop protocol on ``rig``: ``{file stem: Record}`` (at down-down, in plan order)."""
    out = {}
    for stem, kind, kw in plan:
        out[stem] = getattr(rig, kind)(**kw, description=(
            f"synthesized by pendcon_course.refrig.ReferenceRig (seed {rig.seed}); not a real "
            f"measurement; protocol pendcon_course.refrig.SECTION_II_PLAN['{stem}']"))
        out[stem].path = f"{stem}.csv"
    return out
