"""Linear fractional transformations and the plumbing every robust-control step shares.

A generalized plant ``P`` has its exogenous inputs ``w`` first and the controls ``u`` last, its
performance outputs ``z`` first and the measurements ``y`` last (CONTRACT). Closing ``u = K y`` gives
the lower LFT ``F_l(P, K)`` (from ``w`` to ``z``). Everything here works on plain matrices of
python-control StateSpace objects; signal names are kept where they exist.
"""
from __future__ import annotations

import control as ct
import numpy as np

__all__ = ["partition", "lower_lft", "closed_loop_matrices", "is_stable", "freqresp",
           "ss_from_matrices", "check_plant", "FreqResp"]


def check_plant(P, nmeas: int, ncon: int, what: str = "P") -> ct.StateSpace:
    """Validate a generalized plant and its partition; return it as a continuous StateSpace."""
    if not isinstance(P, ct.StateSpace):
        try:
            P = ct.ss(P)
        except Exception as exc:  # noqa: BLE001 - one clear line
            raise TypeError(f"{what}: needs a control.StateSpace, got {type(P).__name__} ({exc})")
    if not P.isctime():
        raise ValueError(f"{what}: only continuous-time plants are supported (dt = {P.dt})")
    nmeas, ncon = int(nmeas), int(ncon)
    if nmeas < 1 or ncon < 1:
        raise ValueError(f"{what}: nmeas and ncon must be >= 1 (got {nmeas}, {ncon})")
    if P.noutputs <= nmeas or P.ninputs <= ncon:
        raise ValueError(f"{what}: {P.noutputs} outputs / {P.ninputs} inputs leave no performance "
                         f"channel for nmeas={nmeas}, ncon={ncon}")
    for M, name in ((P.A, "A"), (P.B, "B"), (P.C, "C"), (P.D, "D")):
        if not np.all(np.isfinite(M)):
            raise ValueError(f"{what}: matrix {name} contains NaN or inf")
    return P


def partition(P, nmeas: int, ncon: int):
    """(A, B1, B2, C1, C2, D11, D12, D21, D22) of a generalized plant."""
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    nw, nz = B.shape[1] - ncon, C.shape[0] - nmeas
    return (A, B[:, :nw], B[:, nw:], C[:nz], C[nz:], D[:nz, :nw], D[:nz, nw:], D[nz:, :nw],
            D[nz:, nw:])


def closed_loop_matrices(P, K, nmeas: int, ncon: int):
    """State-space matrices (A, B, C, D) of F_l(P, K) with u = K y (states: P's, then K's)."""
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(P, nmeas, ncon)
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (K.A, K.B, K.C, K.D))
    nk = Ak.shape[0]
    Bk, Ck = Bk.reshape(nk, nmeas), Ck.reshape(ncon, nk)
    R = np.eye(nmeas) - D22 @ Dk
    if np.linalg.cond(R) > 1e12:
        raise ValueError("closed loop is ill-posed: I - D22 Dk is singular")
    Ri = np.linalg.inv(R)
    # y = Ri (C2 x + D22 Ck xk + D21 w) ; u = Ck xk + Dk y
    Cy = np.hstack([Ri @ C2, Ri @ D22 @ Ck])
    Dy = Ri @ D21
    Cu = np.hstack([Dk @ Ri @ C2, Ck + Dk @ Ri @ D22 @ Ck])
    Du = Dk @ Ri @ D21
    n = A.shape[0]
    Acl = np.block([[A, np.zeros((n, nk))], [np.zeros((nk, n)), Ak]])
    Acl = Acl + np.vstack([B2 @ Cu, Bk @ Cy])
    Bcl = np.vstack([B1 + B2 @ Du, Bk @ Dy])
    Ccl = np.hstack([C1, np.zeros((C1.shape[0], nk))]) + D12 @ Cu
    Dcl = D11 + D12 @ Du
    return Acl, Bcl, Ccl, Dcl


def ss_from_matrices(A, B, C, D, inputs=None, outputs=None, name=None) -> ct.StateSpace:
    """A StateSpace, with signal names when given."""
    kw = {}
    if inputs is not None:
        kw["inputs"] = list(inputs)
    if outputs is not None:
        kw["outputs"] = list(outputs)
    if name is not None:
        kw["name"] = name
    return ct.ss(A, B, C, D, **kw)


def lower_lft(P, K, nmeas: int, ncon: int, name: str = "N") -> ct.StateSpace:
    """F_l(P, K) as a StateSpace, inputs/outputs named after P's exogenous channels."""
    Acl, Bcl, Ccl, Dcl = closed_loop_matrices(P, K, nmeas, ncon)
    nw, nz = P.ninputs - ncon, P.noutputs - nmeas
    return ss_from_matrices(Acl, Bcl, Ccl, Dcl, list(P.input_labels[:nw]),
                            list(P.output_labels[:nz]), name)


def is_stable(A, margin: float = 0.0) -> tuple[bool, float]:
    """(all eigenvalues have real part < -margin, the largest real part) [1/s]."""
    A = np.atleast_2d(np.asarray(A, dtype=float))
    if A.size == 0:
        return True, -np.inf
    r = float(np.max(np.linalg.eigvals(A).real))
    return r < -margin, r


class FreqResp:
    """A reusable evaluator of C (j w I - A)^-1 B + D (omega in rad/s): the factorisation of A is done
    once. Uses the eigendecomposition of A when it is well conditioned (one vectorised product for all
    frequencies) and a batched solve on the Hessenberg form otherwise."""

    def __init__(self, A, B, C, D):
        A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D))
        self.D = D
        self.n = A.shape[0] if A.size else 0
        self.mode = "static"
        if self.n == 0:
            return
        lam, V = np.linalg.eig(A)
        if np.linalg.cond(V) < 1e6:
            self.mode = "eig"
            self.lam, self.CV = lam, C @ V
            self.VB = np.linalg.solve(V, B.astype(complex))
        else:
            from scipy.linalg import hessenberg
            self.mode = "hess"
            H, Q = hessenberg(A, calc_q=True)
            self.H, self.Bh, self.Ch = H, Q.T @ B, C @ Q

    def __call__(self, omega) -> np.ndarray:
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        D = self.D
        if self.mode == "static":
            return np.broadcast_to(D, (omega.size,) + D.shape).astype(complex)
        if self.mode == "eig":
            R = 1.0 / (1j * omega[:, None] - self.lam[None, :])          # (nw, n)
            return np.einsum("in,wn,nj->wij", self.CV, R, self.VB, optimize=True) + D[None]
        n = self.n
        out = np.empty((omega.size, D.shape[0], D.shape[1]), dtype=complex)
        eye = np.eye(n)
        chunk = max(1, int(2e6 // max(n * n, 1)))
        for s in range(0, omega.size, chunk):
            w = omega[s:s + chunk]
            M = 1j * w[:, None, None] * eye[None] - self.H[None]
            X = np.linalg.solve(M, np.broadcast_to(self.Bh, (w.size,) + self.Bh.shape))
            out[s:s + chunk] = self.Ch[None] @ X + D[None]
        return out


def freqresp(A, B, C, D, omega) -> np.ndarray:
    """Frequency response C (j w I - A)^-1 B + D, shape (len(omega), ny, nu); omega in rad/s."""
    return FreqResp(A, B, C, D)(omega)
