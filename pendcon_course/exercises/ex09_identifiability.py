"""Exercise 09 "what the records cannot tell": build a second rig, with a different upper-link mass,
that records exactly what the student's rig records.

Calibration (notebook 09) fits base parameters, M11, M22, b, M12c, a1, a2 and the friction, not the
masses and lengths themselves. The exercise makes that concrete: given the student's rig (named
parameters drawn by :func:`pendcon_course.calibration.foreign.draw_rig` around the course's: synthesized,
no real rig) and an upper-link mass m2' drawn for them (10-30 % heavier or 10-20 % lighter), the student
writes ``same_records(rig, m2) -> rig'``: the named parameters of a rig with that m2 whose every record
is the same.

The grader (:func:`check_same_records`) calls it on the student's rig and on two fresh rigs and checks,
by two independent methods, that the records cannot tell the rigs apart:

* the base parameters (:func:`pendcon_course.calibration.base_from_named`) agree within 1e-9
  (relative), and nothing else (gears, rotors, friction, offsets, actuator) changed;
* the course's simulator (:class:`pendcon_course.simulate.Simulator`) runs both rigs for 2 s from the
  same swinging start with the same torques at D1 and D2: the angles agree within 1e-7 rad.

A wrong answer gets the base parameter it breaks and which named parameter should take it up.
"""
from __future__ import annotations

import numpy as np

from ..calibration.base import base_from_named, named_start
from ..calibration.foreign import draw_rig, rig_parameters
from ..parameters import COURSE
from .checks import Feedback, call
from .variant import rng as variant_rng, student_id

__all__ = ["EXERCISE", "MECHANICAL", "variant", "check_same_records", "simulate_pair"]

EXERCISE = "ex09_identifiability"
MECHANICAL = ("m1", "l1", "J1S", "L", "m2", "l2", "J2S")
"""The named parameters a solution may change (masses [kg], lengths [m], inertias [kg m^2])."""
REL_TOL = 1e-9
"""Relative tolerance on the base parameters (round-off of a few operations)."""
SIM_TOL = 1e-7
"""[rad] largest difference of the two rigs' simulated angles over 2 s (round-off grows in a chaotic
double pendulum, but stays far below one encoder count, 1.5e-3 rad)."""

_HINT = {
    "a2": "a2 = m2 l2 g (the upper link's gravity torque) changed: with a new m2 the centre of gravity "
          "l2 must move so that m2 l2 stays",
    "b": "b = m2 l2 L (the coupling) changed: keep m2 l2 (then L stays as it is)",
    "M22": "M22 = J2S + m2 l2^2 + J_rotor2 gear2^2 changed: the upper link's own inertia J2S takes up the "
           "difference",
    "a1": "a1 = (m1 l1 + m2 L) g changed: the upper link's mass hangs at D2, on link 1, so link 1's "
          "centre of gravity l1 (or m1) must compensate",
    "M11": "M11 = J1S + m1 l1^2 + m2 L^2 + rotor terms changed: link 1's own inertia J1S takes up the "
           "difference",
    "M12c": "M12c = J_rotor2 gear2 (1 - gear2) changed: leave the rotors and gears alone",
}


def _draw(rng, sid: str, k: int, j: int):
    rig = draw_rig((EXERCISE, sid, k, j), COURSE, "torque")
    factor = float(rng.uniform(1.1, 1.3) if rng.uniform() < 0.6 else rng.uniform(0.8, 0.9))
    return rig, float(rig["m2"] * factor)


def _physical(rig: dict, m2: float) -> bool:
    """Whether a rig with this m2 and the same base parameters has positive lengths and inertias."""
    b = base_from_named(rig)
    g = b["a2"] / (rig["m2"] * rig["l2"])
    l2 = b["a2"] / (m2 * g)
    j2 = b["M22"] - m2 * l2 ** 2 - rig["J_rotor2"] * rig["gear2"] ** 2
    l1 = (b["a1"] / g - m2 * rig["L"]) / rig["m1"]
    rotors = rig["J_rotor1"] * rig["gear1"] ** 2 + rig["J_rotor2"] * (1 - rig["gear2"]) ** 2
    j1 = b["M11"] - rig["m1"] * l1 ** 2 - m2 * rig["L"] ** 2 - rotors
    return min(l2, j2, l1, j1) > 0


def variant(student: str | None = None, k: int = 0):
    """``(rig, m2)``: the student's rig (named parameters, SI; ``k`` > 0: the grader's fresh rigs) and the
    upper-link mass [kg] the second rig must have (drawn so that a physical second rig exists)."""
    sid = student_id(student)
    rng = variant_rng(sid, f"{EXERCISE}:{k}")
    for j in range(50):
        rig, m2 = _draw(rng, sid, k, j)
        if _physical(rig, m2):
            return rig, m2
    raise RuntimeError("no physical variant drawn")  # pragma: no cover


def simulate_pair(rig_a: dict, rig_b: dict, seed: int = 0, duration: float = 2.0, dt: float = 1e-3):
    """The angles (phi, delta) [rad] of two rigs simulated from the same swinging start with the same
    multisine torques at D1 and D2 (an (N, 2) array each): what any experiment would record."""
    from ..plant import Plant
    from ..simulate import Simulator
    rng = np.random.default_rng(seed)
    n = int(round(duration / dt))
    t = np.arange(n) * dt
    pa = rig_parameters(rig_a)
    w = rng.uniform(2.0, 25.0, (2, 5))
    ph = rng.uniform(0, 2 * np.pi, (2, 5))
    u = 0.3 * pa.a1 * np.sin(np.outer(t, w[0]) + ph[0]).mean(axis=1)
    u2 = 0.2 * pa.a2 * np.sin(np.outer(t, w[1]) + ph[1]).mean(axis=1)
    x0 = np.array([rng.uniform(-1, 1), rng.uniform(-2, 2), rng.uniform(-1, 1), rng.uniform(-2, 2)])
    out = []
    for rig in (rig_a, rig_b):
        res = Simulator(Plant.nominal(params=rig_parameters(rig)), dt, x0=x0).run(n, u=u, u2=u2)
        out.append(np.column_stack([res.phi_meas, res.delta_meas]))
    return out


def _one(fb: Feedback, func, rig: dict, m2: float, which: str) -> bool:
    got, err = call(fb, func, dict(rig), m2)
    if err is not None:
        return False
    if not isinstance(got, dict):
        fb.fail(f"return the second rig as a dict of named parameters (like the one you got), not "
                f"{type(got).__name__}")
        return False
    missing = sorted(set(rig) - set(got))
    if missing:
        fb.fail(f"the second rig has no {', '.join(missing)}: start from a copy of the first (dict(rig))")
        return False
    try:
        new_m2 = float(got["m2"])
    except (TypeError, ValueError):
        fb.fail(f"m2 must be a number, got {got['m2']!r}")
        return False
    if not np.isclose(new_m2, m2, rtol=1e-9):
        fb.fail(f"{which}: m2 = {new_m2:.5g} kg, asked for {m2:.5g} kg")
        return False
    changed = [k for k in rig if k not in MECHANICAL and got[k] != rig[k]]
    if changed:
        fb.fail(f"{which}: {', '.join(changed)} changed: only masses, lengths and link inertias differ "
                "between the two rigs (" + ", ".join(MECHANICAL) + ")")
        return False
    try:
        vals = {k: float(got[k]) for k in MECHANICAL}
    except (TypeError, ValueError):
        fb.fail("every mass, length and inertia must be a number")
        return False
    bad = [k for k, v in vals.items() if not (np.isfinite(v) and v > 0)]
    if bad:
        fb.fail(f"{which}: {', '.join(bad)} = {', '.join(f'{vals[k]:.4g}' for k in bad)}: not a physical rig "
                "(masses, lengths and inertias are positive)")
        return False
    want, have = base_from_named(named_start(rig)), base_from_named(named_start({**got, **vals}))
    off = [k for k in ("a2", "b", "M22", "a1", "M11", "M12c")
           if not np.isclose(have[k], want[k], rtol=REL_TOL, atol=0.0)]
    if off:
        k = off[0]
        fb.fail(f"{which}: {k} is {have[k]:.6g} instead of {want[k]:.6g}, so the records differ. {_HINT[k]}")
        return False
    ya, yb = simulate_pair(rig, {**got, **vals}, seed=int(m2 * 1e6) % 2 ** 31)
    diff = float(np.max(np.abs(ya - yb)))
    if not diff <= SIM_TOL:
        fb.fail(f"{which}: the simulated angles of the two rigs differ by {diff:.2g} rad")
        return False
    return True


def check_same_records(func, student: str | None = None) -> Feedback:
    """``func(rig, m2) -> rig2`` (dicts of named parameters, SI): ``rig2`` has upper-link mass ``m2`` and
    records exactly what ``rig`` records; checked on the student's rig and two fresh ones."""
    fb = Feedback("a rig with another m2 that records the same")
    sid = student_id(student)
    cases = [("your rig", *variant(sid, 0))] + [(f"fresh rig {k}", *variant(sid, k)) for k in (1, 2)]
    for which, rig, m2 in cases:
        if not _one(fb, func, rig, m2, which):
            return fb
    fb.note("on your rig and two fresh ones the base parameters agree and the simulator records the same "
            f"angles (within {SIM_TOL:g} rad) for m2 changed by "
            + ", ".join(f"{100 * (m2 / rig['m2'] - 1):+.0f} %" for _, rig, m2 in cases))
    return fb
