"""Grader of exercise 01 "pole and zero structure": omega_1, omega_2, omega_z1, omega_z2 of a drawn rig.

The student writes ``pole_zero(p) -> (omega_1, omega_2, omega_z1, omega_z2)`` [rad/s] from the
parameters alone. It is checked on the student's own rig (parameters drawn from ``STUDENT_ID``:
:func:`student_rig`) and on two more drawn parameter sets, against
:func:`pendcon_course.linearize.pole_zero_structure` (which takes them from the state-space model's
poles and the transfer functions' numerators: an independent computation).
"""
from __future__ import annotations

import numpy as np

from ..linearize import pole_zero_structure
from ..parameters import NOMINAL, PlantParameters
from .checks import Feedback, call
from .variant import rng as variant_rng

__all__ = ["EXERCISE", "SCALED", "student_rig", "check_pole_zero"]

EXERCISE = "ex01_pole_zero"
SCALED = ("m1", "l1", "J1S", "L", "m2", "l2", "J2S", "c_a")
"""Parameters a drawn rig scales, each by a factor uniform in [0.8, 1.25]."""
REL_TOL = 1e-6


def _drawn(rng) -> PlantParameters:
    return NOMINAL.with_(**{k: getattr(NOMINAL, k) * float(rng.uniform(0.8, 1.25)) for k in SCALED})


def student_rig(student: str | None = None) -> PlantParameters:
    """The student's rig: the nominal parameters with :data:`SCALED` drawn from the id."""
    return _drawn(variant_rng(student, EXERCISE))


def _alternatives(p: PlantParameters):
    """Typical wrong answers (name, values, hint) for parameters ``p``."""
    J1, J2, b, a1, a2 = p.J1(), p.J2, p.b, p.a1, p.a2
    pz = pole_zero_structure(p)
    true = np.array([pz.omega_1, pz.omega_2, pz.omega_z1, pz.omega_z2])
    J1S = p.J1S
    yield (true / (2 * np.pi), "your frequencies are 2 pi too small: in Hz. The course (and the paper) "
                               "gives omega in rad/s")
    yield (true[[0, 1, 3, 2]], "omega_z1 and omega_z2 are swapped: omega_z1 belongs to G_delta "
                               "(delta = psi - phi), omega_z2 to G_phi")
    yield (np.sort(np.sqrt([a1 / J1, a2 / J2])).tolist() + [np.sqrt(a2 / J2), np.sqrt(a2 / J2)],
           "your poles ignore the coupling b = m2 l2 L of the mass matrix: the links are not two "
           "separate pendulums, the poles come from det(M s^2 - dg/dq) = 0 with the full M")
    d = J1S * J2 - b * b
    if d > 0:
        c = np.roots([d, -(a2 * J1S + a1 * J2), a1 * a2])
        if np.all(c > 0):
            w = np.sort(np.sqrt(c))
            yield (list(w) + [np.sqrt(a2 / (J2 + b)), np.sqrt(a2 / J2)],
                   "J1 is the inertia of link 1 about D1: J1S + m1 l1^2 + m2 L^2 (parallel axes), not "
                   "J1S alone (use p.J1())")


def check_pole_zero(func, student: str | None = None, seed: int = 0) -> Feedback:
    """``func(p) -> (omega_1, omega_2, omega_z1, omega_z2)`` [rad/s], omega_1 < omega_2, for the
    frictionless double pendulum at up-up (G_delta has the zeros +-omega_z1, G_phi +-omega_z2)."""
    fb = Feedback("pole and zero structure at up-up")
    rng = np.random.default_rng(seed)
    sets = [("your rig", student_rig(student)), ("another rig", _drawn(rng)), ("a third rig", _drawn(rng))]
    for label, p in sets:
        out, err = call(fb, func, p)
        if err is not None:
            return fb
        try:
            got = np.asarray(out, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            return fb.fail("return four numbers (omega_1, omega_2, omega_z1, omega_z2)")
        if got.size != 4:
            return fb.fail(f"return four numbers (omega_1, omega_2, omega_z1, omega_z2), got {got.size}")
        pz = pole_zero_structure(p)
        true = np.array([pz.omega_1, pz.omega_2, pz.omega_z1, pz.omega_z2])
        if np.allclose(got, true, rtol=REL_TOL):
            continue
        if not np.all(np.isfinite(got)):
            return fb.fail("some of your frequencies are not finite (nan): at up-up cos(pi) = -1, so "
                           "the gravity terms have the opposite sign of the hanging position and the "
                           "roots in s^2 are positive (real poles +-omega)")
        if np.allclose(got[[1, 0, 2, 3]], true, rtol=REL_TOL):
            return fb.fail("omega_1 must be the smaller of the two pole frequencies")
        for alt, hint in _alternatives(p):
            if np.allclose(got, np.asarray(alt, float), rtol=1e-4):
                return fb.fail(hint)
        if label != "your rig" and fb.passed:
            return fb.fail(f"right for your rig but wrong for {label}: compute from the parameters "
                           "p, do not type in numbers")
        names = ("omega_1", "omega_2", "omega_z1", "omega_z2")
        bad = [f"{n} = {g:.4g} (expected {t:.4g})" for n, g, t in zip(names, got, true)
               if not np.isclose(g, t, rtol=REL_TOL)]
        return fb.fail(f"on {label}: " + ", ".join(bad) + ". Poles: det(M s^2 - dg/dq) = 0 is a "
                       "quadratic in s^2; zeros: the numerators of G_phi and G_delta by Cramer's rule")
    fb.note("omega_1, omega_2, omega_z1, omega_z2 right for your rig and two others")
    return fb
