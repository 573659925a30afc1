"""Grader of exercise 02 "delay or lag": design the one experiment that separates a 5 ms input delay
from a 5 ms actuator lag.

The student returns an experiment (a dict, :func:`check_experiment`). The grader records it on two
reference rigs (:class:`pendcon_course.refrig.ReferenceRig`: synthesized data) that differ only in the
hidden effect, a delay ``tau`` = :data:`TAU` or a lag ``T`` = :data:`TAU`, each with the student's own
small parameter deviations and noise seed, and runs the course's diagnosis
(:func:`pendcon_course.identification.diagnose`) on each record alone. It passes when the diagnosis
names ``delay`` on the first and ``actuator_lag`` on the second. The student's budget (largest
amplitude, longest record) is drawn from ``STUDENT_ID`` (:func:`budget`).

Why it is hard: at low frequency exp(-s tau) = 1 - s tau + ... and 1 / (1 + s T) = 1 - s T + ...
agree to first order; they differ by (omega tau)^2 / 2 in amplitude, so the experiment must put energy
where omega tau is near 1 (about 200 rad/s), while the hanging pendulum's response to a sine falls like
1 / omega^2 and must stay well above one encoder count.
"""
from __future__ import annotations

import numpy as np

from ..identification.frequency import lockin
from ..parameters import NOMINAL
from ..refrig import Effect, ReferenceRig
from .checks import Feedback, call
from .variant import rng as variant_rng

__all__ = ["EXERCISE", "TAU", "budget", "record_on", "check_experiment", "KINDS"]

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


def check_experiment(func, student: str | None = None) -> Feedback:
    """``func() -> experiment dict`` (see :data:`KINDS`): does the course's diagnosis, run on the
    experiment alone, name a 5 ms delay ``delay`` and a 5 ms lag ``actuator_lag``?"""
    from ..identification import diagnose
    fb = Feedback("an experiment that separates a delay from a lag")
    b = budget(student)
    exp, err = call(fb, func) if callable(func) else (func, None)
    if err is not None or _validate(fb, exp, b) is not None:
        return fb
    kind = exp["experiment"]
    got = {}
    for eff, want in ((Effect("delay", {"tau": TAU}), "delay"), (Effect("actuator_lag", {"T": TAU}),
                                                                 "actuator_lag")):
        rec = record_on(exp, eff, student)
        got[want] = (diagnose([rec]).cause, rec)
    if got["delay"][0] == "delay" and got["actuator_lag"][0] == "actuator_lag":
        return fb.note(f"the diagnosis of your {kind} names the delay rig 'delay' and the lag rig "
                       "'actuator_lag'")
    fb.fail(f"the course's diagnosis of your {kind} says '{got['delay'][0]}' for the 5 ms delay and "
            f"'{got['actuator_lag'][0]}' for the 5 ms lag")
    count = NOMINAL.encoder_resolution
    if kind == "step":
        return fb.fail("a step's energy is at low frequency, where exp(-s tau) and 1/(1 + s T) agree to "
                       "first order (both shift the response by 5 ms): excite near omega = 1/tau")
    if kind == "sine":
        w = float(exp["frequency"])
        wt = w * TAU
        rec = got["delay"][1]
        a = int(0.3 * len(rec))
        amp = abs(lockin(rec.t[a:], rec.phi[a:], w)[0]) / count
        if wt < 0.35:
            return fb.fail(f"at omega tau = {wt:.2f} the delay and the lag differ by only "
                           f"{100 * (1 - 1 / np.sqrt(1 + wt * wt)):.1f} % in amplitude, as much as the rig's "
                           "own parameter deviations: go to a higher frequency")
        if amp < 3.0:
            return fb.fail(f"the response at {w:g} rad/s is only {amp:.1f} encoder counts: below a few "
                           "counts quantisation and noise hide the difference; use a lower frequency or "
                           "more amplitude (the response falls like 1/omega^2)")
        return fb.fail("try a longer record (more periods average the noise down) or a nearby "
                       "frequency")
    return fb.fail("a chirp spreads its energy over many frequencies, most where the two effects agree "
                   "or where the response is below the encoder's resolution; put it where omega tau "
                   "is near 1 and the response is several counts")
