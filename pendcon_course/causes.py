"""The causes the diagnosis can name (CONTRACT ``diagnose``), each described once.

A :class:`Cause` says everything the course knows about one cause: its parameters (name, unit, the
bounds the fit searches, how the reference rig draws them, the tolerance a hidden-effect test allows),
how it changes the plant, its input response E(j omega) where it has one, which records carry its
information, and how the evidence names it. :data:`CAUSES` is the registry, in the order the diagnosis
tries them; :func:`extension.with_extension`, :mod:`.refrig`, :mod:`.identification` and the tests all
read it, so adding a cause is one entry here.

=============== ====================================== =============================================
cause           parameters (CONTRACT names, SI)        in the plant
=============== ====================================== =============================================
``none``        -                                      nothing: the rig's model explains the data
``resonance``   omega [rad/s], damping [-], k [-]      H(s) of eq. (2.3) in series at the plant input
``delay``       tau [s]                                input dead time
``actuator_lag`` T [s]                                 an extra first-order lag 1/(T s + 1)
``gain``        factor [-]                             the input multiplied by ``factor``
``friction``    r_c [N m], r_v [N m s/rad]             Coulomb and viscous friction of joint 1
``parameters``  J1, J2, b [kg m^2], a1, a2 [N m],      the mechanics themselves (base parameters,
                r_phi_c, r_psi_c [N m],                see :mod:`.identification.mechanics_fit`)
                r_phi_v, r_psi_v [N m s/rad]
``unexplained`` -                                      no cause of the catalogue explains the data
=============== ====================================== =============================================

Draws (:meth:`Cause.draw`, seeded by the caller): a resonance log-uniform over 300-20000 rad/s with
damping log-uniform over 0.01-0.5 and k log-uniform over 30-300; a delay or lag uniform over 5-30 ms; a
gain uniform over 0.7-1.3; friction of joint 1 scaled by a factor uniform over 0.5-3; ``parameters``:
masses and lengths x(0.7-1.3), inertias x(0.7-1.3), friction of both joints x(0.3-3), all uniform
(the "randomly drawn rig" of the hidden-truth tests).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

__all__ = ["Param", "Cause", "CAUSES", "CAUSE_NAMES", "FITTED", "get", "MECHANICS", "BASE_NAMES",
           "RIG_DRAW"]


@dataclass(frozen=True)
class Param:
    """One parameter of a cause.

    ``lower``/``upper``: the search bounds of the fit (SI); ``log``: the fit works in log(value) (a
    positive scale parameter: a relative step means the same everywhere); ``draw``: how the reference
    rig draws it, ``("uniform" | "loguniform", low, high)`` or None; ``tolerance``: relative error a
    hidden-effect test allows on the point estimate (None: not tested, e.g. not pinned by the protocol).
    """

    name: str
    unit: str
    lower: float
    upper: float
    log: bool = True
    draw: tuple | None = None
    tolerance: float | None = None
    scale: float | None = None        # unit of the linear coordinate (None: the cause's ``unit``)

    def sample(self, rng: np.random.Generator) -> float:
        kind, lo, hi = self.draw
        if kind == "loguniform":
            return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
        return float(rng.uniform(lo, hi))


@dataclass(frozen=True)
class Cause:
    """One cause of the catalogue (see the module docstring for the table).

    ``kind``: ``"input"`` (an extension E(s) of the actuator chain: ``response`` gives E(j omega)),
    ``"friction"``, ``"mechanics"`` (the ``parameters`` cause) or ``"verdict"`` (``none`` and
    ``unexplained``: no model change). ``records``: which records carry its information (``"all"``,
    ``"fast"``: sampled at 100 us or faster, ``"slow"``). ``diff_step``/``unit``: the output-error fit's
    relative difference step and the unit of linear coordinates. ``words``: how the evidence names it.
    """

    name: str
    kind: str
    words: str
    params: tuple = ()
    change: Callable | None = None        # (plant, p) -> plant
    response: Callable | None = None      # (p, s = j omega array) -> E(s)
    records: str = "all"
    diff_step: float = 1e-3
    unit: float = 1.0
    text: Callable | None = None          # p -> short parameter text for the evidence
    draw_fn: Callable | None = None       # (rng, PlantParameters) -> parameters (default: each Param)
    guess: Callable | None = None         # (omega, R, weight, PlantParameters) -> initial parameters
    neutral: dict = field(default_factory=dict)   # initial parameters without frequency information
    experiment: Callable | None = None    # (p, intervals) -> the CONTRACT's next_experiment

    @property
    def cause(self) -> str:
        """The name (as the diagnosis's JSON calls it)."""
        return self.name

    @property
    def names(self) -> tuple:
        return tuple(q.name for q in self.params)

    @property
    def lower(self) -> tuple:
        return tuple(q.lower for q in self.params)

    @property
    def upper(self) -> tuple:
        return tuple(q.upper for q in self.params)

    @property
    def log(self) -> tuple:
        return tuple(q.log for q in self.params)

    @property
    def tolerance(self) -> dict:
        """Relative tolerance per parameter a hidden-effect test allows (only those with one)."""
        return {q.name: q.tolerance for q in self.params if q.tolerance is not None}

    @property
    def fitted(self) -> bool:
        """Whether the diagnosis fits this cause (not ``none`` / ``unexplained``)."""
        return self.kind != "verdict"

    def _u(self, q):
        return q.scale if q.scale is not None else self.unit

    def to_x(self, p: dict) -> np.ndarray:
        """Parameters -> scaled coordinates (log for log parameters, else value / unit)."""
        return np.array([np.log(p[q.name]) if q.log else p[q.name] / self._u(q) for q in self.params])

    def from_x(self, x) -> dict:
        return {q.name: float(np.exp(v) if q.log else v * self._u(q)) for q, v in zip(self.params, x)}

    def bounds_x(self):
        lo = [np.log(q.lower) if q.log else q.lower / self._u(q) for q in self.params]
        hi = [np.log(q.upper) if q.log else q.upper / self._u(q) for q in self.params]
        return np.array(lo), np.array(hi)

    def combined(self, other: "Cause", plant_for_self=None) -> "Cause":
        """This cause and ``other`` at once (their parameters side by side; ``other`` applied on top):
        the mechanics refitted together with an input cause."""
        from dataclasses import replace
        params = self.params + tuple(replace(q, scale=other._u(q)) for q in other.params)
        mine, theirs = self.names, other.names
        return replace(self, name=self.name, params=params,
                       change=lambda plant, p: other.apply(self.apply(plant, {k: p[k] for k in mine}),
                                                           {k: p[k] for k in theirs}),
                       diff_step=max(self.diff_step, other.diff_step))

    def apply(self, plant, p: dict):
        """``plant`` (a :class:`~pendcon_course.plant.Plant`) with this cause, parameters ``p``."""
        return plant if self.change is None else self.change(plant, p)

    def describe(self, p: dict) -> str:
        """The parameters as a short text for the evidence."""
        if self.text is not None:
            return self.text(p)
        return ", ".join(f"{k} = {v:.4g}" for k, v in p.items())

    def draw(self, rng: np.random.Generator, params=None) -> dict:
        """Parameters as the reference rig draws them (``params``: the rig's PlantParameters)."""
        if self.draw_fn is not None:
            return self.draw_fn(rng, params)
        return {q.name: q.sample(rng) for q in self.params}


# ----- the experiment that pins each cause (CONTRACT next_experiment) --------------------------------

def _sine(amplitude, omega, why, samples_per_period=20, periods=200, min_duration=0.1):
    """A sine experiment: ``samples_per_period`` samples per period (sample time rounded down to
    whole microseconds, at most 1 ms), ``periods`` periods and at least ``min_duration`` [s]."""
    ts = min(1e-3, 2 * np.pi / omega / samples_per_period)
    ts = max(1e-6, np.floor(ts * 1e6) / 1e6)
    dur = max(min_duration, periods * 2 * np.pi / omega)
    return {"experiment": "sine", "amplitude": float(amplitude), "frequency": float(round(omega, 1)),
            "sample_time": float(ts), "duration": float(round(dur, 3)), "why": why}


def _resonance_experiment(p, iv):
    lo, hi = iv.get("omega", (p["omega"], p["omega"]))
    w = float(np.sqrt(lo * hi)) if np.isfinite(hi) else p["omega"]
    return _sine(5.0, w, f"a sine at {w:.0f} rad/s, inside the resonance's interval "
                         f"({lo:.0f}-{hi:.0f} rad/s), shows its peak and phase directly: omega, damping "
                         f"and k separate there, whereas far below it only k / omega^2 is seen; sample "
                         f"at least 20 times per period")


def _dead_time_experiment(name):
    def exp(p, iv):
        v = p[name]
        w = 1.0 / max(v, 1e-4)
        return _sine(2.0, w, f"a sine at 1/{name} = {w:.0f} rad/s, sampled at a tenth of {name}: there a "
                             f"dead time turns the phase by "
                             f"1 rad at full amplitude while a first-order lag turns it by 0.8 rad and "
                             f"halves the power, so the two (and their time constants) separate",
                     samples_per_period=63, periods=30, min_duration=1.0)
    return exp


def _gain_experiment(p, iv):
    return {"experiment": "step", "amplitude": 2.0, "frequency": None, "sample_time": 1e-3,
            "duration": 3.0, "why": "a long step swings the pendulum by hundreds of counts: the gain "
                                   "scales the whole response"}


def _friction_experiment(p, iv):
    return _sine(1.0, 5.0, "a slow, small sine (5 rad/s, 1 V) moves joint 1 slowly through zero "
                           "velocity many times: Coulomb friction shows at every reversal, viscous "
                           "friction in the amplitude", samples_per_period=1000, periods=15)


def _mechanics_experiment(p, iv):
    return {"experiment": "step", "amplitude": 2.0, "frequency": None, "sample_time": 1e-3,
            "duration": 5.0, "why": "run calibrate on long, large swings (steps and slow sines at 1 ms): "
                                   "they pin the inertia, gravity and friction terms"}


# ----- how each cause changes the plant -------------------------------------------------------------

def _resonance(plant, p):
    from .actuator import Resonance
    return plant.with_(resonance=Resonance(p["omega"], p["damping"], p["k"]))


def _resonance_response(p, s):
    w, d, k = p["omega"], p["damping"], p["k"]
    return ((1 + k) * s ** 2 + 2 * d * w * s + w * w) / (s ** 2 + 2 * d * w * s + w * w)


def _grid_guess(name, grid):
    """An initial value by a grid search of |R - E(j omega)|^2 over one parameter."""
    def guess(w, R, wt, params):
        c = CAUSES[name]
        cost = [float(np.sum(wt * np.abs(R - c.response({c.names[0]: g}, 1j * w)) ** 2)) for g in grid]
        return {c.names[0]: float(grid[int(np.argmin(cost))])}
    return guess


def _resonance_guess(w, R, wt, params):
    """H = 1 + k G(s), G = s^2 / (s^2 + 2 d w s + w^2), is linear in k for given (omega, d): a grid over
    (omega, d) with k solved in closed form."""
    s = 1j * w
    wi = np.geomspace(150.0, 40000.0, 500)[:, None, None]
    d = np.geomspace(0.005, 0.8, 30)[None, :, None]
    Gs = s ** 2 / (s ** 2 + 2 * d * wi * s + wi * wi)                     # (n_omega, n_d, n_points)
    k = np.sum(wt * (np.conj(Gs) * (R - 1)).real, axis=2) / np.maximum(np.sum(wt * np.abs(Gs) ** 2, axis=2),
                                                                        1e-300)
    k = np.clip(k, 0.6, 2900.0)
    cost = np.sum(wt * np.abs(R - 1 - k[:, :, None] * Gs) ** 2, axis=2)
    i, j = np.unravel_index(int(np.argmin(cost)), cost.shape)
    return {"omega": float(wi[i, 0, 0]), "damping": float(d[0, j, 0]), "k": float(k[i, j])}


def _gain_guess(w, R, wt, params):
    return {"factor": float(np.clip(np.sum(wt * R.real) / np.sum(wt), 0.06, 19.0))}


def _friction_guess(w, R, wt, params):
    return {"r_c": params.r_phi_c, "r_v": params.r_phi_v}


def _friction(plant, p):
    return plant.with_(params=plant.params.with_(r_phi_c=p["r_c"], r_phi_v=p["r_v"]))


def _friction_draw(rng, params):
    from .parameters import NOMINAL
    params = params or NOMINAL
    s = float(rng.uniform(0.5, 3.0))
    return {"r_c": params.r_phi_c * s, "r_v": params.r_phi_v * s}


BASE_NAMES = ("J1", "J2", "b", "a1", "a2", "r_phi_c", "r_phi_v", "r_psi_c", "r_psi_v")
"""The base parameters of the ``parameters`` cause: the combinations the mechanics are linear in
(J1 [kg m^2] link 1 about D1, J2 [kg m^2] link 2 about D2, b = m2 l2 L [kg m^2] the coupling term,
a1 = (m1 l1 + m2 L) g and a2 = m2 l2 g [N m] the gravity terms) and the friction coefficients of both
joints (PlantParameters' names)."""

RIG_DRAW = {"m1": 0.3, "l1": 0.3, "J1S": 0.3, "L": 0.3, "m2": 0.3, "l2": 0.3, "J2S": 0.3,
            "r_phi_c": (0.3, 3.0), "r_phi_v": (0.3, 3.0), "r_psi_c": (0.3, 3.0), "r_psi_v": (0.3, 3.0)}
"""How a randomly drawn rig deviates from the one it is drawn around: masses, lengths and inertias by
a factor uniform in 1 +- 0.3; the friction coefficients of both joints by a factor uniform in
0.3-3."""


def _mechanics(plant, p):
    from .identification.mechanics_fit import with_base
    return plant.with_(params=with_base(plant.params, p))


def _mechanics_draw(rng, params):
    """Physical parameters of a randomly drawn rig (:data:`RIG_DRAW`): PlantParameters field values."""
    from .parameters import NOMINAL
    params = params or NOMINAL
    out = {}
    for name, r in RIG_DRAW.items():
        f = rng.uniform(1 - r, 1 + r) if isinstance(r, float) else rng.uniform(*r)
        out[name] = float(getattr(params, name) * f)
    return out


def _mechanics_text(p):
    return ", ".join(f"{k} = {v:.4g}" for k, v in p.items())


_B = 1e3   # unit of the delay's linear coordinate: the fit sees tau in ms

CAUSES = {c.name: c for c in (
    Cause("none", "verdict", "no effect: the rig's model explains the data"),
    Cause("resonance", "input", "a lightly damped resonance H(s) at the plant input",
          (Param("omega", "rad/s", 100.0, 50000.0, True, ("loguniform", 300.0, 20000.0), 0.03),
           Param("damping", "-", 0.003, 1.0, True, ("loguniform", 0.01, 0.5), 0.30),
           Param("k", "-", 0.5, 3000.0, True, ("loguniform", 30.0, 300.0), 0.25)),
          _resonance, _resonance_response, records="fast", diff_step=1e-3, guess=_resonance_guess,
          experiment=_resonance_experiment,
          neutral={"omega": 3000.0, "damping": 0.05, "k": 1.0},
          text=lambda p: f"omega = {p['omega']:.0f} rad/s, d = {p['damping']:.3f}, k = {p['k']:.0f}"),
    # the simulated dead time moves in steps of half an integration step: a 0.1 ms difference step
    # (x in ms) sees the slope, not the staircase
    Cause("delay", "input", "an input delay",
          (Param("tau", "s", 0.0, 0.2, False, ("uniform", 0.005, 0.030), 0.25, 1.0 / _B),),
          lambda plant, p: plant.with_(delay=p["tau"]), lambda p, s: np.exp(-s * p["tau"]),
          diff_step=0.1, unit=1.0 / _B, text=lambda p: f"tau = {1e3 * p['tau']:.2f} ms",
          guess=_grid_guess("delay", np.linspace(0.0, 0.1, 2001)), neutral={"tau": 1e-3},
          experiment=_dead_time_experiment("tau")),
    Cause("actuator_lag", "input", "an extra first-order lag in the actuator",
          (Param("T", "s", 1e-5, 0.5, True, ("uniform", 0.005, 0.030), 0.25),),
          lambda plant, p: plant.with_(lag=p["T"]), lambda p, s: 1.0 / (1.0 + s * p["T"]),
          diff_step=2e-3, text=lambda p: f"T = {1e3 * p['T']:.2f} ms",
          guess=_grid_guess("actuator_lag", np.geomspace(2e-5, 0.3, 600)), neutral={"T": 1e-3},
          experiment=_dead_time_experiment("T")),
    Cause("gain", "input", "an input gain error",
          (Param("factor", "-", 0.05, 20.0, True, ("uniform", 0.7, 1.3), 0.03),),
          lambda plant, p: plant.with_(gain=p["factor"]),
          lambda p, s: np.full(np.shape(s), p["factor"], dtype=complex),
          text=lambda p: f"factor = {p['factor']:.3f}", guess=_gain_guess, neutral={"factor": 1.0},
          experiment=_gain_experiment),
    Cause("friction", "friction", "different friction on joint 1",
          (Param("r_c", "N m", 1e-5, 0.5, True, None, None),
           Param("r_v", "N m s/rad", 1e-6, 0.1, True, None, None)),
          _friction, records="slow", diff_step=2e-3, draw_fn=_friction_draw, guess=_friction_guess,
          experiment=_friction_experiment,
          text=lambda p: f"r_c = {p['r_c']:.4g} N m, r_v = {p['r_v']:.4g} N m s/rad"),
    Cause("parameters", "mechanics", "mechanics that differ from the rig's model",
          tuple(Param(n, u, 0.0, np.inf, False) for n, u in zip(
              BASE_NAMES, ("kg m^2", "kg m^2", "kg m^2", "N m", "N m", "N m", "N m s/rad", "N m",
                           "N m s/rad"))),
          _mechanics, records="slow", draw_fn=_mechanics_draw, text=_mechanics_text,
          experiment=_mechanics_experiment),
    Cause("unexplained", "verdict", "something outside the catalogue"),
)}
"""The registry, in the order the diagnosis tries the causes."""

CAUSE_NAMES = tuple(CAUSES)
"""Every name ``diagnose`` can answer (CONTRACT)."""

FITTED = tuple(c for c in CAUSES.values() if c.fitted)
"""The causes the diagnosis fits (all but ``none`` and ``unexplained``)."""

MECHANICS = "parameters"
"""The cause that says the mechanics themselves are off (run ``calibrate``)."""


def get(name: str) -> Cause:
    """The :class:`Cause` named ``name``; a clear ValueError for an unknown name."""
    try:
        return CAUSES[name]
    except KeyError:
        raise ValueError(f"unknown cause {name!r}: use one of {', '.join(CAUSE_NAMES)}") from None
