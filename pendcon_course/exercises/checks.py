"""Graders for the exercises: they call a student's function on fresh inputs and check properties,
not variables, and say what is likely wrong when a check fails.

Each returns a :class:`Feedback` (``passed``, ``messages``) that prints as a short report.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import mechanics as mech
from ..parameters import NOMINAL, PlantParameters

__all__ = ["Feedback", "check_linearization", "check_nrmse", "check_pole_placement"]


@dataclass
class Feedback:
    """The result of a check: passed, and messages for the student (hints on failure)."""

    name: str
    passed: bool = True
    messages: list = field(default_factory=list)

    def fail(self, msg: str) -> "Feedback":
        self.passed = False
        self.messages.append(msg)
        return self

    def __str__(self):
        head = f"{self.name}: {'PASSED' if self.passed else 'NOT YET'}"
        return "\n".join([head] + [f"  - {m}" for m in self.messages])

    __repr__ = __str__

    def __bool__(self):
        return self.passed


def _call(fb, func, *args):
    try:
        return func(*args), None
    except NotImplementedError:
        return None, fb.fail("your function still raises NotImplementedError: write your code where "
                             "the stub is")
    except Exception as exc:  # noqa: BLE001 - the student's code may fail in any way; say how
        return None, fb.fail(f"your function raised {type(exc).__name__}: {exc}")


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


def check_linearization(func, seed: int = 0) -> Feedback:
    """``func(params) -> (A, B)``: the frictionless linearisation at up-up, states
    (phi, phi_dot, psi, psi_dot) as deviations, input u [V] (torque k u). Checked against finite
    differences of the nonlinear model for the nominal and two perturbed parameter sets."""
    fb = Feedback("linearization at up-up")
    rng = np.random.default_rng(seed)
    for label, p in [("nominal", NOMINAL), ("perturbed 1", _perturbed(rng)),
                     ("perturbed 2", _perturbed(rng))]:
        out, err = _call(fb, func, p)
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
        elif not np.allclose(B, B_ref, rtol=1e-5, atol=1e-8):
            fb.fail("B is off: the input enters through M(q*)^-1 (0, k)^T, both accelerations "
                    "(phi and psi) feel it because M is not diagonal")
        if not np.allclose(A, A_ref, rtol=1e-5, atol=1e-6):
            fb.fail("A differs from finite differences of the nonlinear model; the acceleration rows "
                    "are -M(q*)^-1 dg/dq (mind the order (psi, phi) of M versus the state order)")
        return fb
    fb.messages.append("A and B match finite differences of the nonlinear model for three parameter "
                       "sets")
    return fb


def _nrmse_ref(y, yhat):
    y, yhat = np.asarray(y, float), np.asarray(yhat, float)
    return 100.0 * (1.0 - np.linalg.norm(y - yhat) / np.linalg.norm(y - np.mean(y)))


def check_nrmse(func, seed: int = 0) -> Feedback:
    """``func(y, yhat) -> fit [%]``: MATLAB ``compare``'s NRMSE fit 100 (1 - |y - yhat| / |y - mean(y)|)."""
    fb = Feedback("NRMSE fit")
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, 500)
    cases = [(np.sin(9 * t) + 0.3, np.sin(9 * t) + 0.3 + 0.1 * rng.normal(size=t.size)),
             (rng.normal(size=300) + 5, rng.normal(size=300)),
             (np.cos(4 * t), np.cos(4 * t))]
    for y, yhat in cases:
        got, err = _call(fb, func, y, yhat)
        if err is not None:
            return fb
        want = _nrmse_ref(y, yhat)
        try:
            got = float(got)
        except (TypeError, ValueError):
            return fb.fail("return one number (the fit in percent)")
        if abs(got - want) <= 1e-9 * max(1, abs(want)):
            continue
        if abs(got - want / 100) <= 1e-9:
            return fb.fail("the fit is in percent: multiply by 100")
        alt = 100 * (1 - np.linalg.norm(y - yhat) / np.linalg.norm(y))
        if abs(got - alt) <= 1e-9 * max(1, abs(alt)):
            return fb.fail("normalise by |y - mean(y)|, not |y|: a constant offset must not help the fit")
        alt = 100 * (1 - np.linalg.norm(y - yhat) / np.linalg.norm(yhat - np.mean(yhat)))
        if abs(got - alt) <= 1e-9 * max(1, abs(alt)):
            return fb.fail("normalise by the *measured* signal y, not the model output yhat")
        alt = 100 * (1 - np.sum((y - yhat) ** 2) / np.sum((y - np.mean(y)) ** 2))
        if abs(got - alt) <= 1e-9 * max(1, abs(alt)):
            return fb.fail("use norms (square roots), not sums of squares: that would be R^2")
        return fb.fail(f"expected {want:.4f} %, got {got:.4f} % (y = the measurement, yhat = the model)")
    fb.messages.append("matches 100 (1 - |y - yhat| / |y - mean(y)|) on three signal pairs, "
                       "including a perfect fit (100 %) and one worse than the mean (negative)")
    return fb


def check_pole_placement(func, seed: int = 0) -> Feedback:
    """``func(A, B, poles) -> K`` (1 x n) with eig(A - B K) = poles for single-input (A, B),
    including repeated poles (the paper's lambda = 1 gives a triple pole)."""
    fb = Feedback("pole placement")
    rng = np.random.default_rng(seed)
    for trial in range(4):
        n = 3 + trial % 3
        A = rng.normal(size=(n, n))
        B = rng.normal(size=(n, 1))
        poles = -rng.uniform(1, 5, n)
        if trial >= 2:
            poles[:3] = poles[0]  # a triple pole
        got, err = _call(fb, func, A, B, poles)
        if err is not None:
            if trial >= 2 and "repeated" in " ".join(fb.messages):
                fb.messages.append("hint: scipy's place_poles refuses poles repeated more often than "
                                   "rank(B); Ackermann's formula (or python-control's acker) handles them")
            return fb
        K = np.atleast_2d(np.asarray(got, float))
        if K.shape != (1, n):
            return fb.fail(f"K must be 1 x {n}, got {K.shape}")
        # compare characteristic polynomials (robust for repeated poles)
        want = np.poly(poles)
        have = np.poly(A - B @ K)
        if np.allclose(have, want, rtol=1e-6, atol=1e-6 * np.max(np.abs(want))):
            continue
        if np.allclose(np.poly(A + B @ K), want, rtol=1e-6, atol=1e-6 * np.max(np.abs(want))):
            return fb.fail("sign convention: with u = -K x the closed loop is A - B K; your K places "
                           "the poles of A + B K")
        return fb.fail(f"eig(A - B K) = {np.round(np.sort(np.linalg.eigvals(A - B @ K)), 4)}, "
                       f"requested {np.round(np.sort(poles), 4)}"
                       + (" (a repeated pole: see Ackermann's formula)" if trial >= 2 else ""))
    fb.messages.append("places distinct and repeated poles for four random systems")
    return fb
