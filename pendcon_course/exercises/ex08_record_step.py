"""Exercise 08 · record a step on your simulated rig and hand in the log (notebook 08).

Each student gets their own simulated rig (:func:`variant_rig`: the course's reference rig,
``pendcon_course.refrig.ReferenceRig``, with the paper's IdHFDyn and parameter deviations drawn from
the id; the same machinery that synthesized ``data/``, there is no real rig behind it) and an
experiment to run on it (:func:`specification`: a step of a given height at a given time). The student
records it with ``pendcon_course.rig`` and hands in the CSV file. The grader checks that the file

1. is a valid CONTRACT file (:func:`pendcon_course.dataio.load`), marked ``complete: true``;
2. is the experiment asked for: ``experiment: step`` at ``down-down``, the sample time, the number of
   samples (duration / sample time), and a ``u`` column that *is* that step (height and time);
3. is physically consistent: the noise-free simulation of the student's rig driven by the file's ``u``
   explains the file's ``phi`` and ``delta`` (NRMSE fit >= :data:`MIN_FIT` percent each), so angles
   copied from another experiment or edited by hand are rejected. (The fit cannot tell two students'
   rigs apart, 95-96 % against 99 %; a neighbour's file already fails at 2, every specification differs.)

``check_step_log`` takes the handed-in path, or the student's function ``record(rig, spec, path)``,
which it runs on a freshly opened rig of the student (so an unsolved notebook fails without a traceback).
"""
from __future__ import annotations

import os

import numpy as np

from .. import dataio
from ..refrig import PAPER_EFFECT, ReferenceRig
from ..simulate import simulate
from .checks import Feedback
from .grading import quiet
from .variant import rng, seed

__all__ = ["EXERCISE", "variant_rig", "specification", "check_step_log", "nrmse_fit", "recorded", "MIN_FIT"]

EXERCISE = "ex08_record_step"
MIN_FIT = 90.0
"""Smallest NRMSE fit [%] of the rig's simulation to the handed-in angles."""


def variant_rig(student_id: str | None = None, exercise: str = EXERCISE) -> ReferenceRig:
    """The student's simulated rig: the paper's IdHFDyn, deviations drawn from the id (masses and
    lengths +-5 %, friction x 0.7..1.5), encoder jitter seeded by the id."""
    g = rng(student_id, exercise + ":rig")
    dev = {"m2": g.uniform(0.95, 1.05), "l2": g.uniform(0.95, 1.05), "J1S": g.uniform(0.95, 1.05),
           "r_phi_v": g.uniform(0.7, 1.5), "r_psi_c": g.uniform(0.7, 1.5)}
    return ReferenceRig(seed=seed(student_id, exercise) % 2 ** 31, effect=PAPER_EFFECT,
                        deviations={k: round(float(v), 3) for k, v in dev.items()})


def specification(student_id: str | None = None) -> dict:
    """The step to record: ``amplitude`` [V], ``t_step`` [s], ``duration`` [s], ``sample_time`` [s],
    ``equilibrium``."""
    g = rng(student_id, EXERCISE)
    return {"amplitude": round(float(g.uniform(0.8, 2.5)), 2), "t_step": round(float(g.uniform(0.05, 0.3)), 2),
            "duration": 1.5, "sample_time": 1e-3, "equilibrium": "down-down"}


def nrmse_fit(y, yhat) -> float:
    """100 (1 - |y - yhat| / |y - mean(y)|) [%]."""
    y, yhat = np.asarray(y, float), np.asarray(yhat, float)
    den = np.linalg.norm(y - np.mean(y))
    return float(100.0 * (1.0 - np.linalg.norm(y - yhat) / den)) if den > 0 else float("-inf")


def _load(fb, path):
    if path is None or not str(path).strip():
        fb.fail("hand in the path of your recording (the CSV file the rig wrote)")
        return None
    if not os.path.exists(os.fspath(path)):
        fb.fail(f"{path}: no such file; record the experiment first (the rig returns the path it wrote)")
        return None
    try:
        return dataio.load(path)
    except dataio.DataError as exc:
        fb.fail(f"not a valid course data file: {exc}")
    return None


def check_common(fb, rec, spec, kind) -> bool:
    """Completeness, kind, equilibrium, sample time and length; False (with a hint) if one fails."""
    m = rec.meta
    if str(m.get("complete", "true")).strip().lower() != "true":
        fb.fail(f"the file is marked 'complete: {m.get('complete')}' (fault: {m.get('fault', '?')}): the "
                "experiment stopped early; reset the rig and record it again")
        return False
    if m.get("experiment") != kind:
        fb.fail(f"the file holds a '{m.get('experiment')}' experiment, the exercise asks for '{kind}'")
        return False
    if m.get("equilibrium") != spec["equilibrium"]:
        fb.fail(f"recorded at {m.get('equilibrium')}, the exercise asks for {spec['equilibrium']}")
        return False
    if abs(rec.sample_time / spec["sample_time"] - 1) > 1e-6:
        fb.fail(f"sample time {rec.sample_time:g} s, the exercise asks for {spec['sample_time']:g} s")
        return False
    n = int(round(spec["duration"] / spec["sample_time"]))
    if rec.t.size != n:
        fb.fail(f"{rec.t.size} samples, the exercise asks for {spec['duration']:g} s at {spec['sample_time']:g} s "
                f"= {n} samples")
        return False
    return True


def recorded(fb, record, student_id, spec, exercise):
    """The path to check: ``record`` itself, or what the student's ``record(rig, spec, path)`` wrote
    on a fresh rig of theirs (None, with a hint, if it fails)."""
    if not callable(record):
        return record
    import tempfile
    from ..rig import connect
    path = os.path.join(tempfile.mkdtemp(prefix=f"{exercise}-"), "recording.csv")
    try:
        with quiet(), connect(rig=variant_rig(student_id, exercise)) as rig:
            got = record(rig, dict(spec), path)
    except NotImplementedError:
        fb.fail("your function still raises NotImplementedError: write your code where the stub is")
        return None
    except Exception as exc:  # noqa: BLE001 - the student's code may fail in any way; say how
        fb.fail(f"your function raised {type(exc).__name__}: {exc}")
        return None
    return path if got is None else got


def check_step_log(path, student_id: str | None = None) -> Feedback:
    """The handed-in step recording at ``path``, or the one ``path(rig, spec, out)`` records
    (module docstring)."""
    fb = Feedback("recorded step on your rig")
    spec = specification(student_id)
    path = recorded(fb, path, student_id, spec, EXERCISE)
    if not fb.passed:
        return fb
    rec = _load(fb, path)
    if rec is None or not check_common(fb, rec, spec, "step"):
        return fb
    want = np.where(rec.t >= spec["t_step"] - 1e-9, spec["amplitude"], 0.0)
    if np.max(np.abs(rec.u - want)) > 1e-5 * max(1.0, spec["amplitude"]):
        a = float(np.max(np.abs(rec.u)))
        on = rec.t[np.argmax(np.abs(rec.u) > 0.5 * a)] if a > 0 else float("nan")
        if abs(a - spec["amplitude"]) > 1e-5 * spec["amplitude"]:
            return fb.fail(f"the step is {a:g} V high, the exercise asks for {spec['amplitude']} V (volts at the "
                           "amplifier input)")
        return fb.fail(f"the step comes at t = {on:g} s, the exercise asks for t_step = {spec['t_step']} s")
    rig = variant_rig(student_id)
    with quiet():
        sim = simulate(rig.plant, u=rec.u, sample_time=rec.sample_time, equilibrium=spec["equilibrium"])
    fits = {k: nrmse_fit(getattr(rec, k), getattr(sim, k)) for k in ("phi", "delta")}
    fb.messages.append(f"{rec.t.size} samples, complete; the simulation of your rig explains phi with "
                       f"{fits['phi']:.1f} % and delta with {fits['delta']:.1f} %")
    if min(fits.values()) < MIN_FIT:
        return fb.fail(f"the angles do not follow from the input on your rig (fit below {MIN_FIT:g} %): was "
                       "the file recorded on your own rig (variant_rig(STUDENT_ID)) and left unedited?")
    return fb
