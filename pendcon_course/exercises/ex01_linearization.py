"""Grader of exercise 01 (linearisation at up-up)."""
from __future__ import annotations

import numpy as np

from .. import mechanics as mech
from ..parameters import NOMINAL, PlantParameters
from .checks import Feedback, call
from .variant import rng as variant_rng

__all__ = ["check_linearization"]


def _perturbed(rng):
    f = lambda: rng.uniform(0.8, 1.25)  # noqa: E731
    p = NOMINAL
    return p.with_(m1=p.m1 * f(), l1=p.l1 * f(), J1S=p.J1S * f(), L=p.L * f(), m2=p.m2 * f(),
                   l2=p.l2 * f(), J2S=p.J2S * f(), c_a=p.c_a * f())


def _fd_linearization(p: PlantParameters, eps=1e-6):
    p0 = p.with_(r_phi_c=0.0, r_phi_v=0.0, r_psi_c=0.0, r_psi_v=0.0)
    x0 = mech.equilibrium_state("up-up")
    A = np.column_stack([(mech.rhs(x0 + eps * e, 0.0, p0) - mech.rhs(x0 - eps * e, 0.0, p0)) / (2 * eps)
                         for e in np.eye(4)])
    B = (mech.rhs(x0, eps, p0) - mech.rhs(x0, -eps, p0)) / (2 * eps) * p.k
    return A, B.reshape(4, 1)


def check_linearization(func, student: str | None = None, seed: int = 0) -> Feedback:
    """``func(params) -> (A, B)``: the frictionless linearisation at up-up, states
    (phi, phi_dot, psi, psi_dot) as deviations, input u [V] (torque k u). Checked against finite
    differences of the nonlinear model for the nominal parameters, the student's own rig (drawn
    from ``student``, see :mod:`.variant`) and a third drawn parameter set."""
    fb = Feedback("linearization at up-up")
    rng = np.random.default_rng(seed)
    mine = _perturbed(variant_rng(student, "ex01_linearization"))
    for label, p in [("nominal", NOMINAL), ("your rig", mine), ("another rig", _perturbed(rng))]:
        out, err = call(fb, func, p)
        if err is not None:
            return fb
        try:
            A, B = (np.asarray(M, dtype=float) for M in out)
        except (TypeError, ValueError):
            return fb.fail("return a pair (A, B) of arrays")
        if A.shape != (4, 4) or B.reshape(-1).shape != (4,):
            return fb.fail(f"A must be 4x4 and B 4x1; got {A.shape} and {B.shape}")
        B = B.reshape(4, 1)
        A_ref, B_ref = _fd_linearization(p)
        if np.allclose(A, A_ref, rtol=1e-5, atol=1e-6) and np.allclose(B, B_ref, rtol=1e-5, atol=1e-8):
            continue
        if label != "nominal" and fb.passed:
            return fb.fail(f"right for the nominal parameters but wrong for {label}: are numbers "
                           "hard-coded instead of computed from the parameters?")
        if not (A[0, 1] == 1 and A[2, 3] == 1):
            fb.fail("rows 1 and 3 are kinematics: d(phi)/dt = phi_dot, d(psi)/dt = psi_dot")
        ev = np.linalg.eigvals(A)
        if np.max(np.abs(ev.real)) < 1e-6 * max(1.0, np.max(np.abs(ev))):
            fb.fail("your eigenvalues are purely imaginary: that is the hanging position. At up-up "
                    "cos(pi) = -1, so gravity *destabilises* (the stiffness changes sign)")
        if np.allclose(-B, B_ref, rtol=1e-5):
            fb.fail("B has the wrong sign: the motor torque k u acts positively on phi")
        elif np.allclose(B * p.k, B_ref, rtol=1e-5):
            fb.fail("B is for a torque input [N m]; the input is the amplifier voltage u [V], the "
                    "torque is k u: multiply by p.k")
        elif not np.allclose(B, B_ref, rtol=1e-5, atol=1e-8):
            fb.fail("B is off: the input enters through M(q*)^-1 (0, k)^T, both accelerations "
                    "(phi and psi) feel it because M is not diagonal")
        if not np.allclose(A, A_ref, rtol=1e-5, atol=1e-6):
            fb.fail("A differs from finite differences of the nonlinear model; the acceleration rows "
                    "are -M(q*)^-1 dg/dq (mind the order (psi, phi) of M versus the state order)")
        return fb
    fb.messages.append("A and B match finite differences of the nonlinear model for three parameter "
                       "sets (nominal, your rig, another)")
    return fb


