"""Grader of exercise 04 "the LQ gain, yourself": the state feedback of the paper's LQ design for the
student's own rig, checked by the optimality conditions rather than against a stored answer.

The student writes ``lq_feedback(p, r, q_e) -> F`` (5 gains, u = F x_a over x_a = (phi, phi_dot,
psi, psi_dot, xi), xi_dot = -phi) minimising int (C x_a)^2 + r u^2 dt with the paper's
C = (L 0 l_2 0 q_e). For the student's rig (parameters drawn from ``STUDENT_ID``) and fresh weights
the grader checks

1. A_a + B_a F is stable (the up-up model of :func:`pendcon_course.linearize.up_up`);
2. F is optimal: with P the cost matrix of the student's own closed loop (the Lyapunov equation
   (A_a + B_a F)^T P + P (A_a + B_a F) + C^T C + r F^T F = 0), the stationarity condition
   r F + B_a^T P = 0 holds. A stabilising F meets it only at the LQ optimum (the Riccati solution),
   so no course result is compared.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import solve_continuous_lyapunov

from ..linearize import up_up
from ..parameters import NOMINAL, PlantParameters
from .checks import Feedback, call
from .variant import rng as variant_rng

__all__ = ["EXERCISE", "student_rig", "augmented", "optimality_residual", "check_lq_feedback"]

EXERCISE = "ex04_lq_weights"
REL_TOL = 1e-6
"""Relative size of r F + B^T P (against |r F|) accepted as zero (a Riccati solver reaches ~1e-10)."""


def student_rig(student: str | None = None) -> PlantParameters:
    """The student's rig: masses and lengths of both links scaled by factors in [0.85, 1.15]."""
    rng = variant_rng(student, EXERCISE)
    return NOMINAL.with_(**{k: getattr(NOMINAL, k) * float(rng.uniform(0.85, 1.15))
                            for k in ("m1", "l1", "J1S", "L", "m2", "l2", "J2S")})


def augmented(p: PlantParameters):
    """(A_a, B_a) over (phi, phi_dot, psi, psi_dot, xi), xi_dot = -phi."""
    g = up_up(p)
    A = np.zeros((5, 5))
    A[:4, :4] = np.asarray(g.A)
    A[4, 0] = -1.0
    B = np.vstack([np.asarray(g.B), [[0.0]]])
    return A, B


def optimality_residual(F, p: PlantParameters, r: float, q_e: float, C=None):
    """|r F + B^T P| / |r F| for a stabilising F (P from the closed loop's Lyapunov equation)."""
    A, B = augmented(p)
    C = np.array([[p.L, 0.0, p.l2, 0.0, q_e]]) if C is None else C
    F = np.asarray(F, float).reshape(1, 5)
    Acl = A + B @ F
    P = solve_continuous_lyapunov(Acl.T, -(C.T @ C + r * F.T @ F))
    return float(np.linalg.norm(r * F + B.T @ P) / max(np.linalg.norm(r * F), 1e-300))


def _stable(F, p):
    A, B = augmented(p)
    return bool(np.max(np.linalg.eigvals(A + B @ np.asarray(F, float).reshape(1, 5)).real) < 0)


def check_lq_feedback(func, student: str | None = None, seed: int = 0) -> Feedback:
    """``func(p, r, q_e) -> F`` (5 gains, u = F x_a) for the paper's LQ cost; see the module doc."""
    fb = Feedback("the LQ state feedback")
    rng = np.random.default_rng(seed)
    p_mine = student_rig(student)
    cases = [(p_mine, 1e-3, 0.5), (p_mine, float(10 ** rng.uniform(-4, -2)), float(rng.uniform(0.2, 2))),
             (NOMINAL, float(10 ** rng.uniform(-4, -2)), float(rng.uniform(0.2, 2)))]
    for p, r, q_e in cases:
        where = f"(r = {r:.3g}, q_e = {q_e:.3g}{', your rig' if p is p_mine else ', nominal rig'})"
        out, err = call(fb, func, p, r, q_e)
        if err is not None:
            return fb
        try:
            F = np.asarray(out, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            return fb.fail("return the 5 gains F (u = F x_a)")
        if F.size != 5 or not np.all(np.isfinite(F)):
            return fb.fail(f"F must be 5 finite gains over (phi, phi_dot, psi, psi_dot, xi); got {F.size}")
        if not _stable(F, p):
            if _stable(-F, p) and optimality_residual(-F, p, r, q_e) < REL_TOL:
                return fb.fail("sign: the course writes u = F x_a, so F = -r^-1 B^T P (python-control's "
                               "lqr returns K for u = -K x)")
            return fb.fail(f"A_a + B_a F is unstable {where}: an LQ gain always stabilises; check "
                           "the augmented plant (xi_dot = -phi) and the sign of F")
        res = optimality_residual(F, p, r, q_e)
        if res < REL_TOL:
            continue
        if optimality_residual(F, p, np.sqrt(r), q_e) < REL_TOL:
            return fb.fail("your F is optimal for the weight sqrt(r): the output sqrt(r) u enters the cost "
                           "squared, so R = r")
        if optimality_residual(F, p, r * r, q_e) < REL_TOL:
            return fb.fail("your F is optimal for the weight r^2: R = r (the cost is (C x)^2 + r u^2)")
        if optimality_residual(F, p, r, q_e, C=np.array([[p.l2, 0.0, p.L, 0.0, q_e]])) < REL_TOL:
            return fb.fail("L and l_2 are swapped in C: C = (L 0 l_2 0 q_e) over (phi, phi_dot, psi, "
                           "psi_dot, xi)")
        if optimality_residual(F, p, r, q_e, C=np.array([[p.L, 0.0, p.l2, 0.0, 0.0]])) < 1e-3:
            return fb.fail("the integrator is missing from the cost (q_e)")
        if p is not p_mine and fb.passed:
            return fb.fail(f"right for your rig with r = 1e-3, q_e = 0.5 but not {where}: compute F from "
                           "p, r and q_e")
        return fb.fail(f"stable but not optimal {where}: |r F + B^T P| / |r F| = {res:.2g}. Solve the "
                       "Riccati equation A^T P + P A - P B r^-1 B^T P + C^T C = 0 (scipy.linalg."
                       "solve_continuous_are) and take F = -r^-1 B^T P")
    fb.note("stable and optimal (r F + B^T P = 0) for your rig and fresh weights, and for the nominal rig")
    return fb
