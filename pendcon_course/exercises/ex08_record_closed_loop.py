"""Exercise 08 · run the H2 controller against a disturbance on your rig and hand in the log (notebook 08).

The student runs the course's H2 controller (:func:`pendcon_course.designs.h2`, on the device,
discretised by Tustin at the sample time) upright on their own simulated rig
(:func:`pendcon_course.exercises.ex08_record_step.variant_rig`; the reference rig, no real rig behind
it) with the known input disturbance of their specification, and hands in the CSV file. The grader
checks that the file

1. is a valid, complete CONTRACT file: ``experiment: closed_loop`` at ``up-up``, ``controller: h2``,
   the sample time and number of samples asked for;
2. carries the disturbance asked for: column ``d`` is 0 before ``d_start`` and ``disturbance`` [V] after;
3. is what H2 did: replaying the device's discrete controller on the file's own angles gives the
   file's ``u`` (controller output plus d, clamped at +-10 V) to 1e-4 V, so a log of another
   controller or an edited one is rejected;
4. shows the pendulum up: |phi - pi| < 1 rad throughout.
"""
from __future__ import annotations

import numpy as np

from ..rig.experiment import discretise
from .checks import Feedback
from .ex08_record_step import _load, check_common, recorded
from .grading import quiet
from .variant import rng

__all__ = ["EXERCISE", "specification", "replay_u", "check_closed_loop_log"]

EXERCISE = "ex08_record_closed_loop"


def specification(student_id: str | None = None) -> dict:
    """The run: ``disturbance`` [V] from ``d_start`` [s], ``duration`` [s], ``sample_time`` [s],
    ``controller`` name, ``equilibrium``."""
    g = rng(student_id, EXERCISE)
    return {"controller": "h2", "disturbance": round(float(g.uniform(2.0, 5.0)), 1),
            "d_start": round(float(g.uniform(0.2, 0.6)), 2), "duration": 2.5, "sample_time": 1e-3,
            "equilibrium": "up-up"}


def replay_u(K, rec, u_limit: float = 10.0) -> np.ndarray:
    """The u [V] the device computes with controller K (continuous, discretised here) from the
    record's own (delta, phi) and d columns: u_k = clip(C x_k + D e_k + d_k), x_{k+1} = A x_k + B e_k."""
    c = discretise(K, rec.sample_time, "up-up")
    e = np.column_stack([rec.delta, rec.phi]) - c.y0
    d = rec.columns.get("d", np.zeros_like(rec.t))
    x = np.zeros(c.nstates)
    out = np.empty(rec.t.size)
    for k in range(rec.t.size):
        out[k] = float((c.C @ x)[0] + (c.D @ e[k])[0]) + d[k]
        x = c.A @ x + c.B @ e[k]
    return np.clip(out, -u_limit, u_limit)


def check_closed_loop_log(path, student_id: str | None = None) -> Feedback:
    """The handed-in closed-loop recording at ``path``, or the one the student's function
    ``path(rig, spec, out)`` records on a fresh rig of theirs (module docstring)."""
    from ..designs import h2
    fb = Feedback("H2 against the disturbance on your rig")
    spec = specification(student_id)
    path = recorded(fb, path, student_id, spec, EXERCISE)
    if not fb.passed:
        return fb
    rec = _load(fb, path)
    if rec is None or not check_common(fb, rec, spec, "closed_loop"):
        return fb
    if rec.meta.get("controller") != spec["controller"]:
        return fb.fail(f"controller '{rec.meta.get('controller')}' in the file, the exercise asks for "
                       f"'{spec['controller']}' (pass name=\"h2\")")
    if "d" not in rec.columns:
        return fb.fail("the file has no 'd' column: run it with the rig's closed_loop(..., disturbance=...)")
    want = np.where(rec.t >= spec["d_start"] - 1e-9, spec["disturbance"], 0.0)
    if np.max(np.abs(rec.columns["d"] - want)) > 1e-5 * spec["disturbance"]:
        got = float(np.max(np.abs(rec.columns["d"])))
        if abs(got - spec["disturbance"]) > 1e-5 * spec["disturbance"]:
            return fb.fail(f"the disturbance is {got:g} V, the exercise asks for {spec['disturbance']} V")
        return fb.fail(f"the disturbance does not start at d_start = {spec['d_start']} s")
    with quiet():
        u = replay_u(h2().K, rec)
    err = float(np.max(np.abs(u - rec.u)))
    if err > 1e-4 * max(1.0, float(np.max(np.abs(rec.u)))):
        return fb.fail(f"the file's u is not what H2 commands for the file's own angles (up to {err:.3g} V "
                       "apart): was it run with designs.h2().K, on the device (rig.closed_loop), and left unedited?")
    peak = float(np.max(np.abs(rec.phi - np.pi)))
    if peak >= 1.0:
        return fb.fail(f"the pendulum fell (|phi - pi| reached {peak:.2f} rad)")
    fb.messages.append(f"complete, {rec.t.size} samples; d = {spec['disturbance']} V from {spec['d_start']} s; "
                       f"u is H2's to {err:.1e} V; peak |phi - pi| = {peak:.3f} rad")
    return fb
