"""Grader of exercise 02 "delay or lag": design the one experiment that separates a 5 ms input delay
from a 5 ms actuator lag.

The student returns an experiment (a dict, :func:`check_experiment`). The grader records it on two
reference rigs (:class:`pendcon_course.refrig.ReferenceRig`: synthesized data) that differ only in the
hidden effect, a delay ``tau`` = :data:`TAU` or a lag ``T`` = :data:`TAU`, each with the student's own
small parameter deviations and noise seed. The student's budget (largest amplitude, longest record) is
drawn from ``STUDENT_ID`` (:func:`budget`).

How it judges (:func:`assess`, a second or two): both effects sit at the plant's input, so for the
(locally linear) hanging pendulum the response with an effect E is E applied to the nominal model's
response y_nom to the same input (E G u = G E u). Each hypothesis, a delay of any tau or a lag of any T
in [0, 30 ms], times a gain c within +-:data:`GAIN_FREEDOM` of 1 (what the nominal model's parameters
may be off by, so that a few per cent of amplitude cannot decide), is fitted to a record by least squares
on y_nom filtered. The experiment passes when

1. **physics**: the noise-free response of the 5 ms delay is at least :data:`MIN_SEPARATION` noise
   standard deviations (sqrt of the chi^2 difference, encoder quantisation and jitter) away from the
   best-fitting lag, and the 5 ms lag as far from the best-fitting delay; and that separation is at least
   :data:`FLOOR_FACTOR` times what the rig's own parameter deviations (:data:`DEVIATION_SPREAD`, the
   extreme corners) change in the response beyond a gain. This depends on the design alone, so the same
   design gets the same verdict for every student;
2. **the records**: on the student's two noisy records the better-fitting hypothesis is the right one
   (a check that the design does what the physics says, on the student's own rigs);
3. a sine's response is at least :data:`MIN_COUNTS` encoder count.

A sine is compared by its lock-in amplitudes at its frequency (cos, sin and a cubic drift over the
record after its first 30 %), everything else on the record high-passed below its excitation (a
zero-phase Butterworth filter at half the chirp's start frequency, 20 rad/s for a step): the hanging
pendulum's slow start-up swing depends on the friction, not on the effect.

Why it is hard: at low frequency exp(-s tau) = 1 - s tau + ... and 1 / (1 + s T) = 1 - s T + ...
agree to first order; they differ by (omega tau)^2 / 2 in amplitude, so the experiment must put energy
where omega tau is near 1 (about 200 rad/s), while the hanging pendulum's response to a sine falls like
1 / omega^2 and must stay well above one encoder count. (The course's full diagnosis,
:func:`pendcon_course.identification.diagnose`, can be run on the records with :func:`diagnosed_causes`
to compare; it takes 10-60 s and is not what grades.)
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from scipy.signal import butter, lfilter, sosfiltfilt

from ..identification.comparison import measured, simulate_record
from ..identification.frequency import lockin
from ..parameters import NOMINAL
from ..plant import Plant
from ..refrig import Effect, ReferenceRig
from .checks import Feedback, call
from .variant import rng as variant_rng

__all__ = ["EXERCISE", "TAU", "budget", "record_on", "assess", "diagnosed_causes", "check_experiment", "KINDS",
           "GAIN_FREEDOM", "MIN_SEPARATION", "FLOOR_FACTOR"]

EXERCISE = "ex02_delay_vs_lag"
TAU = 0.005
"""[s] the delay tau and the lag T the experiment must separate."""
KINDS = {"sine": ("amplitude", "frequency", "sample_time", "duration"),
         "step": ("amplitude", "sample_time", "duration"),
         "chirp": ("amplitude", "w0", "w1", "sample_time", "duration")}
"""The experiments the rig runs and the keys each needs (SI: V, rad/s, s)."""
MAX_SAMPLES = 20_000
"""Largest record the grader accepts (the diagnosis of two records must stay fast)."""
MIN_SAMPLE_TIME = 1e-5
DEVIATION_SPREAD = {"m2": 0.01, "l2": 0.005, "J1S": 0.02, "r_psi_c": 0.10, "r_psi_v": 0.10}
GAIN_FREEDOM = 0.03
"""Relative gain each hypothesis may add (the nominal model's amplitude error on a rig whose parameters
deviate by :data:`DEVIATION_SPREAD`, about 1-2 %, with a margin)."""
MIN_SEPARATION = 10.0
"""Noise standard deviations the two hypotheses' best fits must lie apart (a chi^2 difference of 100)."""
FLOOR_FACTOR = 3.0
"""How many times larger than the rig deviations' effect the separation must be."""
MIN_COUNTS = 1.0
"""Smallest response (a sine's amplitude, encoder counts) the grader accepts: below one count only the
reference rig's analogue jitter dithers the quantiser, which a real encoder need not do."""
THETA_GRID = np.linspace(0.0, 0.030, 31)
"""[s] the delays and lag time constants each hypothesis is fitted over (1 ms steps, then refined to
0.1 ms around the best)."""
SKIP = 0.3
"""Fraction of a record skipped at its start for the fit (the start-up swing of the hanging pendulum)."""


def budget(student: str | None = None) -> dict:
    """The student's lab budget and rig: ``amplitude_max`` [V], ``duration_max`` [s], the rig's
    parameter deviations and noise seed."""
    rng = variant_rng(student, EXERCISE)
    return {"amplitude_max": float(np.round(rng.uniform(7.0, 10.0), 1)),
            "duration_max": float(np.round(rng.uniform(1.0, 2.0), 1)),
            "deviations": {k: float(1.0 + rng.uniform(-s, s)) for k, s in DEVIATION_SPREAD.items()},
            "seed": int(rng.integers(2 ** 31))}


def record_on(experiment: dict, effect: Effect, student: str | None = None):
    """Record ``experiment`` on the student's rig hiding ``effect`` (a Record, at down-down)."""
    b = budget(student)
    rig = ReferenceRig(seed=b["seed"], effect=effect, deviations=b["deviations"])
    kw = {k: float(experiment[k]) for k in KINDS[experiment["experiment"]]}
    return getattr(rig, experiment["experiment"])(**kw)


@lru_cache(maxsize=16)
def _diagnosed(items: tuple, student: str | None):
    from ..identification import diagnose
    exp = dict(items)
    out = {}
    for eff in (Effect("delay", {"tau": TAU}), Effect("actuator_lag", {"T": TAU})):
        rec = record_on(exp, eff, student)
        out[eff.cause] = (diagnose([rec]).cause, rec)
    return out


def diagnosed_causes(experiment: dict, student: str | None = None) -> dict:
    """``{"delay": cause, "actuator_lag": cause}``: what the course's diagnosis names the record of
    ``experiment`` on the student's delay rig and on their lag rig (cached: the rigs and their noise
    are the student's, so the same experiment gives the same answer; a student may try designs with
    it before handing one in)."""
    b = budget(student)
    fb = Feedback("experiment")
    if _validate(fb, experiment, b) is not None:
        raise ValueError("; ".join(fb.messages))
    key = tuple(sorted((k, experiment[k] if k == "experiment" else float(experiment[k]))
                       for k in ("experiment", *KINDS[experiment["experiment"]])))
    return {k: v[0] for k, v in _diagnosed(key, student).items()}


def _validate(fb, exp, b):
    if not isinstance(exp, dict) or exp.get("experiment") not in KINDS:
        return fb.fail('return a dict {"experiment": "sine" | "step" | "chirp", ...}; for a sine: '
                       '"amplitude" [V], "frequency" [rad/s], "sample_time" [s], "duration" [s]')
    kind = exp["experiment"]
    missing = [k for k in KINDS[kind] if k not in exp]
    if missing:
        return fb.fail(f"a {kind} needs {', '.join(KINDS[kind])}; missing {', '.join(missing)}")
    try:
        v = {k: float(exp[k]) for k in KINDS[kind]}
    except (TypeError, ValueError):
        return fb.fail("every value must be a number (SI units: V, rad/s, s)")
    if not all(np.isfinite(list(v.values()))) or min(v.values()) <= 0:
        return fb.fail("every value must be positive and finite")
    if v["amplitude"] > b["amplitude_max"]:
        return fb.fail(f"amplitude {v['amplitude']:g} V is above your budget of {b['amplitude_max']:g} V")
    if v["duration"] > b["duration_max"] + 1e-12:
        return fb.fail(f"duration {v['duration']:g} s is above your budget of {b['duration_max']:g} s")
    if v["sample_time"] < MIN_SAMPLE_TIME:
        return fb.fail(f"the rig samples at most every {MIN_SAMPLE_TIME:g} s")
    n = int(round(v["duration"] / v["sample_time"]))
    if n > MAX_SAMPLES:
        return fb.fail(f"{n} samples: at most {MAX_SAMPLES} (choose a longer sample time)")
    if n < 200:
        return fb.fail(f"{n} samples are too few to tell anything (the diagnosis holds part of them out)")
    w_top = v.get("frequency", v.get("w1", 0.0))
    if w_top * v["sample_time"] > np.pi / 5:
        return fb.fail(f"{w_top:g} rad/s sampled every {v['sample_time']:g} s is fewer than 10 samples "
                       "per period: is the frequency in rad/s and the sample time in s?")
    return None


def _apply(kind: str, theta: float, y: np.ndarray, ts: float) -> np.ndarray:
    """E applied to a response ``y`` ((N, 2), from rest) sampled every ``ts`` [s]: a delay by ``theta``
    (linear interpolation) or a lag 1/(1 + s theta) (Tustin)."""
    y0 = y[0]
    x = y - y0
    if theta <= 0:
        return y.copy()
    if kind == "delay":
        t = np.arange(len(y)) * ts
        out = np.column_stack([np.interp(t - theta, t, x[:, j], left=0.0) for j in range(x.shape[1])])
    else:
        k = ts / (2 * theta + ts)
        out = lfilter([k, k], [1.0, (ts - 2 * theta) / (2 * theta + ts)], x, axis=0)
    return out + y0


def _band(exp) -> float:
    """[rad/s] the high-pass corner below the experiment's excitation: half a sine's frequency or a
    chirp's start frequency; 20 rad/s for a step (whose energy lies below: it keeps little)."""
    w = {"sine": exp.get("frequency"), "chirp": exp.get("w0")}.get(exp["experiment"])
    return 0.5 * float(w) if w else 20.0


def _highpass(y, ts, wc):
    """Zero-phase 2nd-order Butterworth high-pass at ``wc`` [rad/s] of each column: removes the
    hanging pendulum's slow free swing (its start-up transient, which depends on the friction and says
    nothing about the input effect) and keeps the forced response."""
    sos = butter(2, wc / (np.pi / ts), btype="highpass", output="sos")
    return sosfiltfilt(sos, y, axis=0)


def _best(y, ynom_hp, kind, ts, sl):
    """(misfit [rad^2], theta, c): the hypothesis ``kind`` fitted to ``y`` over the samples ``sl``, both
    high-passed (the effect is applied to the high-passed nominal response: linear filters commute)."""
    def fit(theta):
        f = _apply(kind, theta, ynom_hp, ts)[sl]
        c = float(np.clip(np.sum(y[sl] * f) / max(np.sum(f * f), 1e-300), 1 - GAIN_FREEDOM, 1 + GAIN_FREEDOM))
        return float(np.sum((y[sl] - c * f) ** 2)), c
    vals = [fit(th)[0] for th in THETA_GRID]
    i = int(np.argmin(vals))
    lo, hi = THETA_GRID[max(i - 1, 0)], THETA_GRID[min(i + 1, THETA_GRID.size - 1)]
    best = min(((fit(th), th) for th in np.linspace(lo, hi, 11)), key=lambda z: z[0][0])
    return best[0][0], float(best[1]), best[0][1]


def _amplitudes(t, y, w):
    """Complex amplitudes A (one per column) of y ~ Re(A exp(j w t)) + a cubic drift (least squares)."""
    tn = np.linspace(-1.0, 1.0, t.size)
    X = np.column_stack([np.cos(w * t), -np.sin(w * t), np.polynomial.legendre.legvander(tn, 3)])
    c = np.linalg.lstsq(X, y, rcond=None)[0]
    return c[0] + 1j * c[1]


def _response(kind, theta, w):
    s = 1j * w
    return np.exp(-s * theta) if kind == "delay" else 1.0 / (1.0 + s * theta)


def _best_sine(A, A_nom, kind, w):
    """min over theta and c of sum |A - c E_theta(j w) A_nom|^2 [rad^2] (the lock-in version of _best)."""
    def fit(theta):
        f = _response(kind, theta, w) * A_nom
        c = float(np.clip(np.real(np.vdot(f, A)) / max(np.vdot(f, f).real, 1e-300), 1 - GAIN_FREEDOM,
                          1 + GAIN_FREEDOM))
        return float(np.sum(np.abs(A - c * f) ** 2))
    vals = [fit(th) for th in THETA_GRID]
    i = int(np.argmin(vals))
    fine = np.linspace(THETA_GRID[max(i - 1, 0)], THETA_GRID[min(i + 1, THETA_GRID.size - 1)], 21)
    return min(fit(th) for th in fine)


def _assess_sine(exp, recs, ynom, sl, dev_sims):
    """The sine's assessment on lock-in amplitudes at its frequency (the start-up swing, whose shape
    depends on the friction, is not used); amplitude variance 2 sigma^2 / N per part."""
    rec = recs["delay"]
    w, t = float(exp["frequency"]), rec.t[sl]
    var = 2.0 * _sigma2() / t.size
    A_nom = _amplitudes(t, ynom[sl], w)
    other = {"delay": "lag", "actuator_lag": "delay"}
    truth = {"delay": _response("delay", TAU, w) * A_nom, "actuator_lag": _response("lag", TAU, w) * A_nom}
    sep = min(np.sqrt(_best_sine(truth[c], A_nom, other[c], w) / var) for c in truth)
    floor = max(np.sqrt(min(_best_sine(_amplitudes(t, yd[sl], w), A_nom, k, w) for k in ("delay", "lag")) / var)
                for yd in dev_sims)
    named = {}
    for c, r in recs.items():
        A = _amplitudes(t, measured(r)[sl], w)
        named[c] = "delay" if _best_sine(A, A_nom, "delay", w) < _best_sine(A, A_nom, "lag", w) else "actuator_lag"
    return float(sep), float(floor), named


def _sigma2():
    """Noise variance per sample [rad^2]: quantisation plus the reference rig's analogue jitter."""
    res = NOMINAL.encoder_resolution
    return res * res * (1.0 / 12.0 + 0.3 ** 2)


@lru_cache(maxsize=32)
def _assess(items: tuple, student: str | None):
    exp = dict(items)
    recs = {c: record_on(exp, Effect(c, {p: TAU}), student) for c, p in (("delay", "tau"), ("actuator_lag", "T"))}
    rec = recs["delay"]
    ts, n = rec.sample_time, len(rec)
    sl, wc = slice(int(SKIP * n), int(0.95 * n)), _band(exp)
    ynom = simulate_record(Plant.nominal(), rec)
    dev_sims = [simulate_record(Plant.nominal(params=NOMINAL.with_(
        **{k: getattr(NOMINAL, k) * (1 + sign * v) for k, v in DEVIATION_SPREAD.items()})), rec)
        for sign in (+1, -1)]                            # the rig deviations' extreme corners
    if exp["experiment"] == "sine":
        sep, floor, named = _assess_sine(exp, recs, ynom, sl, dev_sims)
    else:
        hp = lambda y: _highpass(y, ts, wc)  # noqa: E731
        yn = hp(ynom)
        truth = {"delay": hp(_apply("delay", TAU, ynom, ts)), "actuator_lag": hp(_apply("lag", TAU, ynom, ts))}
        other = {"delay": "lag", "actuator_lag": "delay"}
        sep = min(np.sqrt(_best(truth[c], yn, other[c], ts, sl)[0] / _sigma2()) for c in truth)
        floor = max(np.sqrt(min(_best(hp(yd), yn, k, ts, sl)[0] for k in ("delay", "lag")) / _sigma2())
                    for yd in dev_sims)
        named = {}
        for c, r in recs.items():
            y = hp(measured(r))
            fits = {k: _best(y, yn, k, ts, sl)[0] for k in ("delay", "lag")}
            named[c] = "delay" if fits["delay"] < fits["lag"] else "actuator_lag"
    a = sl.start
    amp = abs(lockin(rec.t[a:], rec.phi[a:], float(exp["frequency"]))[0]) / NOMINAL.encoder_resolution \
        if exp["experiment"] == "sine" else float(np.std(rec.phi[a:]) / NOMINAL.encoder_resolution)
    return {"separation": float(sep), "floor": float(floor), "named": named,
            "response_counts": float(amp)}


def _key(exp):
    return tuple(sorted((k, exp[k] if k == "experiment" else float(exp[k]))
                        for k in ("experiment", *KINDS[exp["experiment"]])))


def assess(experiment: dict, student: str | None = None) -> dict:
    """What the grader sees of ``experiment`` (a second or two; cached): ``separation`` (noise standard
    deviations between the 5 ms delay and the best-fitting lag and vice versa, the smaller), ``floor``
    (the same measure for what the rig's parameter deviations change beyond a gain), ``named`` (what the
    better-fitting hypothesis is on the student's delay and lag records) and ``response_counts`` (the
    response's size in encoder counts: a sine's amplitude, else its standard deviation). Raises
    ValueError for an experiment outside the budget."""
    fb = Feedback("experiment")
    if _validate(fb, experiment, budget(student)) is not None:
        raise ValueError("; ".join(fb.messages))
    return dict(_assess(_key(experiment), student))


def check_experiment(func, student: str | None = None) -> Feedback:
    """``func() -> experiment dict`` (see :data:`KINDS`): does it separate a 5 ms delay from a 5 ms lag,
    by the physics and on the student's own records (see the module docstring)?"""
    fb = Feedback("an experiment that separates a delay from a lag")
    b = budget(student)
    exp, err = call(fb, func) if callable(func) else (func, None)
    if err is not None or _validate(fb, exp, b) is not None:
        return fb
    kind = exp["experiment"]
    got = _assess(_key(exp), student)
    sep, floor, named = got["separation"], got["floor"], got["named"]
    right = named == {"delay": "delay", "actuator_lag": "actuator_lag"}
    if kind == "sine" and got["response_counts"] < MIN_COUNTS:
        return fb.fail(f"the response at {exp['frequency']:g} rad/s is only {got['response_counts']:.2f} encoder "
                       "counts: below a count the quantiser hides the difference on a real encoder; use a "
                       "lower frequency or more amplitude (the response falls like 1/omega^2)")
    if sep >= MIN_SEPARATION and sep >= FLOOR_FACTOR * floor and right:
        return fb.note(f"your {kind} puts the 5 ms delay and the 5 ms lag {sep:.0f} noise standard deviations "
                       f"apart ({sep / max(floor, 1e-9):.0f} times what the rig's parameter deviations do), "
                       "and on your records the right one fits better on both rigs")
    if sep >= MIN_SEPARATION and sep >= FLOOR_FACTOR * floor:
        return fb.fail(f"by the physics your {kind} separates them ({sep:.0f} noise standard deviations), but "
                       f"on your records the better fit names the delay rig '{named['delay']}' and the lag "
                       f"rig '{named['actuator_lag']}': use a longer record to average the noise down")
    if sep < MIN_SEPARATION:
        fb.fail(f"your {kind} puts the 5 ms delay and the best-fitting lag only {sep:.1f} noise standard "
                f"deviations apart (at least {MIN_SEPARATION:g} needed)")
    else:
        fb.fail(f"your {kind} puts the 5 ms delay and the best-fitting lag {sep:.0f} noise standard deviations "
                f"apart, but the rig's own small parameter deviations change the response by {floor:.0f} on "
                f"the same scale (the separation must be at least {FLOOR_FACTOR:g} times that): the "
                "difference is where the nominal model itself is unsure")
    if kind == "step":
        return fb.fail("a step's energy is at low frequency, where exp(-s tau) and 1/(1 + s T) agree to "
                       "first order (both shift the response by 5 ms): excite near omega = 1/tau")
    if kind == "sine":
        wt = float(exp["frequency"]) * TAU
        if wt < 0.35:
            return fb.fail(f"at omega tau = {wt:.2f} the delay and the lag differ by only "
                           f"{100 * (1 - 1 / np.sqrt(1 + wt * wt)):.1f} % in amplitude, as much as the rig's "
                           "own parameter deviations: go to a higher frequency")
        if got["response_counts"] < 3.0 and sep < MIN_SEPARATION:
            return fb.fail(f"the response at {exp['frequency']:g} rad/s is only {got['response_counts']:.1f} "
                           "encoder counts: below a few counts quantisation and noise hide the difference; use "
                           "a lower frequency or more amplitude (the response falls like 1/omega^2)")
        return fb.fail("use the whole amplitude and duration of your budget (more periods average the noise "
                       "down), or a nearby frequency")
    return fb.fail("a chirp spreads its energy over many frequencies, most where the two effects agree "
                   "or where the response is below the encoder's resolution; put it where omega tau "
                   "is near 1 and the response is several counts")
