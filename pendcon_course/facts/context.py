"""What the claims of one parameter set share: the plants, the designs and the runs, each made once.

:class:`FactsContext` is built for one :class:`~pendcon_course.parameters.PlantParameters` and one
:class:`Tuning` (the Sect. IV-V design settings, which :mod:`pendcon_course.facts.search` may retune per
candidate rig). Every design and every nonlinear run is cached by its arguments, so the claims that
look at the same controller (e.g. the H2 in III.5, IV.1 and IV.2) build and simulate it once per run
of ``facts``.

Conventions as everywhere in the course: u = K y, y = (delta, phi - pi) [rad], u [V]; phi from the
hanging position (pi = upright), delta = psi - phi.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from functools import cached_property

import numpy as np

from ..designs.h2 import H2_DEFAULTS, h2
from ..designs.lq import LQ_DEFAULTS, lq
from ..designs.motor_strength import torque_equivalent_r
from ..designs.pole_placement import pole_placement
from ..evaluation import (T_FINAL, closed_loop_poles, disturbance_response,
                          evaluation_plants, settling_time, ti_rolloff)
from ..extension import identified_resonance
from ..oscillatory.designs import BAR_WEIGHTS, NOTCH_DEFAULTS, NOTCH_WEIGHTS, hinf_bar, hinf_notch
from ..oscillatory.designs import h2_bar, pole_placement_bar
from ..parameters import PlantParameters
from ..plant import Plant
from ..robust.design import MU_WEIGHTS, hinf_design, mu_design, robustness
from ..robust.genplant import design_plant
from ..robust.weights import DEFAULT_WEIGHTS, HinfWeights

__all__ = ["Tuning", "COURSE_TUNING", "FactsContext", "run_metrics", "drift", "course_parameters"]


def course_parameters() -> PlantParameters:
    """The course's built-in parameter set ``parameters.COURSE`` (``NOMINAL`` is the *active* rig): the
    reference of the torque-equivalent r."""
    from .. import parameters
    return parameters.COURSE


@dataclass(frozen=True)
class Tuning:
    """The design settings of Sect. III-V that a rig may need retuned (defaults: the course's).

    Attributes
    ----------
    hinf : weights of the Sect. IV H-infinity design.
    mu : performance weights of the mu design; ``mu_options`` keywords of :func:`musyn`
        (as ``((name, value), ...)``, hashable).
    bar : weights of ``hinf_bar``; ``notch_weights`` W1, W2 of ``hinf_notch``; ``notch`` its
        W_d (w_s [rad/s], d_N [-], w_d [V]) as ``((name, value), ...)``.
    lq_r : the "large r" values [m^2/V^2, nominal-motor terms, scaled by (k / k_course)^2] tried for
        the Sect. III LQ/H2 pair; ``lq_gammas`` the LQ differentiator ratios tried.
    """

    hinf: HinfWeights = DEFAULT_WEIGHTS
    mu: HinfWeights = MU_WEIGHTS
    mu_options: tuple = ()
    bar: HinfWeights = BAR_WEIGHTS
    notch_weights: HinfWeights = NOTCH_WEIGHTS
    notch: tuple = tuple(NOTCH_DEFAULTS.items())
    lq_r: tuple = (LQ_DEFAULTS["r"], 1e-3, 1e-1)
    lq_gammas: tuple = (LQ_DEFAULTS["gamma"], 0.1, 0.15)

    def with_(self, **changes) -> "Tuning":
        """A copy with some settings changed."""
        return replace(self, **changes)

    def as_dict(self) -> dict:
        """JSON-able settings."""
        d = asdict(self)
        d["mu_options"] = dict(self.mu_options)
        d["notch"] = dict(self.notch)
        d["lq_r"], d["lq_gammas"] = list(self.lq_r), list(self.lq_gammas)
        return d


COURSE_TUNING = Tuning()
"""The course's own Sect. III-V defaults."""


def run_metrics(run, t_final: float = T_FINAL) -> dict:
    """Numbers of one 6 V disturbance run (JSON-able): survives, fell_at [s], peak |phi - pi| [rad],
    settling time [s] (evaluation's 0.05 rad band; None if it does not settle), IAE = integral of
    |phi - pi| dt over the run [rad s], drift [rad] (see :func:`drift`), peak |u| [V]."""
    e = np.abs(run.phi - np.pi)
    survives = not run.aborted
    ts = settling_time(run.t, run.phi - np.pi) if survives else None
    dt = float(run.t[1] - run.t[0]) if run.t.size > 1 else 0.0
    return {"survives": survives, "fell_at": None if survives else float(run.t[-1]),
            "peak_phi": float(np.max(e)), "settling_time": ts,
            "iae": float(np.sum(e) * dt) if survives else None,
            "drift": drift(run.t, run.phi - np.pi, ts) if ts is not None else None,
            "peak_u": float(np.max(np.abs(run.u)))}


def drift(t, err, t_settle: float, window: float = 1.0) -> float | None:
    """Slow wandering of the error after settling [rad]: the range (max - min) of the 1 s moving
    average of phi - pi from ``t_settle`` + 1 s to the end (the moving average removes the Coulomb
    limit cycle of a few rad/s; what is left is the slow motion that poles near the origin cause).
    None when less than 2 s remain."""
    t, err = np.asarray(t, float), np.asarray(err, float)
    dt = t[1] - t[0]
    n = max(int(round(window / dt)), 1)
    m = t >= t_settle + window
    if np.count_nonzero(m) < 2 * n:
        return None
    x = err[m]
    avg = np.convolve(x, np.ones(n) / n, mode="valid")
    return float(avg.max() - avg.min())


@dataclass
class FactsContext:
    """Plants, designs and runs of one parameter set, each computed once (see the module docstring)."""

    params: PlantParameters
    tuning: Tuning = COURSE_TUNING
    _cache: dict = field(default_factory=dict, repr=False)

    def memo(self, key, fn):
        """``fn()`` the first time ``key`` is asked for, the cached value after; an exception is cached
        too and raised again (a design that cannot be made stays so within the run)."""
        if key not in self._cache:
            try:
                self._cache[key] = (True, fn())
            except Exception as exc:  # noqa: BLE001 - re-raised on every use
                self._cache[key] = (False, exc)
        ok, v = self._cache[key]
        if not ok:
            raise v
        return v

    # ----- plants -----
    @cached_property
    def plants(self) -> dict:
        """evaluation's double-pendulum plants of this rig: nominal, extended, allpass, spring."""
        return evaluation_plants("double", self.params)

    @cached_property
    def resonance(self):
        """The IdHFDyn H(s) as identified from the course's data (``extension.identified_resonance``)."""
        return identified_resonance()[0]

    @cached_property
    def mechanics(self):
        """The linearised mechanics alone at up-up (where T_i roll-off is measured)."""
        return Plant.nominal("double", self.params).mechanics_lti("up-up")

    @cached_property
    def design_plant(self):
        """The Sect. IV design model of this rig (mechanics, PWM lag, identified H(s))."""
        return design_plant(params=self.params)

    # ----- designs -----
    def pole_placement(self, lam: float = 0.5, gamma: float = 0.05):
        return self.memo(("pp", lam, gamma), lambda: pole_placement(lam, gamma, params=self.params))

    def r_equivalent(self, r_base: float) -> float:
        """``r_base`` (course-motor terms) made torque-equivalent on this rig's motor."""
        return torque_equivalent_r(r_base, self.params, reference=course_parameters())

    def lq(self, r_base: float = LQ_DEFAULTS["r"], gamma: float = LQ_DEFAULTS["gamma"]):
        return self.memo(("lq", r_base, gamma),
                         lambda: lq(r=self.r_equivalent(r_base), q_e=LQ_DEFAULTS["q_e"], params=self.params,
                                    gamma=gamma))

    def h2(self, r_base: float = LQ_DEFAULTS["r"], sigma_w: float = H2_DEFAULTS["sigma_w"]):
        return self.memo(("h2", r_base, sigma_w),
                         lambda: h2(sigma_w=sigma_w, r=self.r_equivalent(r_base), q_e=LQ_DEFAULTS["q_e"],
                                    params=self.params))

    def hinf(self):
        return self.memo("hinf", lambda: hinf_design(self.tuning.hinf, G=self.design_plant))

    def mu(self):
        return self.memo("mu", lambda: mu_design(self.tuning.mu, G=self.design_plant,
                                                 **dict(self.tuning.mu_options)))

    def robustness(self, name: str):
        """RS, NP, RP mu curves of the design ``name`` ("hinf" or "mu") against the all-pass set,
        with the mu design's performance weights."""
        return self.memo(("rob", name), lambda: robustness(getattr(self, name)().K, self.tuning.mu,
                                                           G=self.design_plant))

    def sect5(self, name: str):
        """The Sect. V bar design ``name`` (pole_placement_bar, h2_bar, hinf_bar, hinf_notch)."""
        p, t = self.params, self.tuning
        makers = {"pole_placement_bar": lambda: pole_placement_bar(params=p),
                  "h2_bar": lambda: h2_bar(params=p),
                  "hinf_bar": lambda: hinf_bar(t.bar, params=p),
                  "hinf_notch": lambda: hinf_notch(weights=t.notch_weights, params=p, **dict(t.notch))}
        return self.memo(("sect5", name), makers[name])

    def criteria(self, name: str) -> dict:
        """The three Sect. V criteria of the bar design ``name`` on this rig."""
        from ..oscillatory.criteria import criteria
        return self.memo(("criteria", name), lambda: criteria(self.sect5(name).K, self.params))

    # ----- linear and nonlinear facts -----
    def max_real(self, K, plant: str) -> float:
        """Largest real part [1/s] of the closed-loop poles with K on the evaluation plant ``plant``."""
        return float(np.max(closed_loop_poles(K, self.plants[plant]).real))

    def rolloff(self, K) -> float:
        """T_i roll-off [dB/decade] over 1e3..1e4 rad/s on the mechanics alone (evaluation's)."""
        return ti_rolloff(K, self.mechanics)

    def disturbance(self, key, K, plant: str = "extended", t_final: float = T_FINAL) -> dict:
        """:func:`run_metrics` of the 6 V run of K on ``plant``, cached under ``(key, plant)``."""
        return self.memo(("dist", key, plant, t_final),
                         lambda: run_metrics(disturbance_response(K, self.plants[plant], d=self.params.d_step,
                                                                  t_final=t_final), t_final))

    def tilted(self, key, K, plant: str = "extended", t_final: float = 5.0) -> bool:
        """True when K holds the pendulum up for ``t_final`` s from a 0.01 rad tilt (no disturbance)."""
        from ..designs.experiments import tilted_run
        return self.memo(("tilt", key, plant, t_final),
                         lambda: not tilted_run(K, self.plants[plant], t_final=t_final).aborted)


