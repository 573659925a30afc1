"""Balanced truncation of a possibly unstable controller, factorised once for every order.

The unstable (and marginal) part is split off by an ordered real Schur form and a Sylvester equation
(Hsu and Hou 1991, as ``control.balred`` does) and kept exactly; the stable part is balanced once by
the square-root method (Gramians from Lyapunov equations, their symmetric square roots), after which
every truncation order costs only a few matrix products. D-K iteration bisects over the order, so this
replaces several SLICOT AB09 calls by one factorisation.
"""
from __future__ import annotations

import control as ct
import numpy as np
from scipy.linalg import eigh, schur, solve_continuous_lyapunov, solve_sylvester, svd

__all__ = ["BalancedTruncation"]


def _sqrtm_psd(M):
    w, V = eigh((M + M.T) / 2)
    return V * np.sqrt(np.clip(w, 0.0, None))[None, :]


class BalancedTruncation:
    """Prepare the truncations of K (StateSpace); ``self(order)`` returns the reduced StateSpace.

    Attributes: ``n_unstable`` (states kept exactly), ``hsv`` (Hankel singular values of the stable
    part, decreasing). Valid orders: n_unstable .. K.nstates.
    """

    def __init__(self, K, margin: float = 1e-9):
        A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (K.A, K.B, K.C, K.D))
        self.n = A.shape[0]
        self.D = D
        scale = max(1.0, float(np.max(np.abs(np.linalg.eigvals(A))))) if self.n else 1.0
        T, Z, ns = schur(A, output="real", sort=lambda x, y: x < -margin * scale)
        Bt, Ct = Z.T @ B, C @ Z
        self.n_unstable = self.n - ns
        A11, A12, A22 = T[:ns, :ns], T[:ns, ns:], T[ns:, ns:]
        # decouple: x1 = z1 + X z2 with A11 X - X A22 = -A12
        X = solve_sylvester(A11, -A22, -A12) if ns and self.n_unstable else np.zeros((ns, self.n_unstable))
        B1 = Bt[:ns] - X @ Bt[ns:]
        C1, C2 = Ct[:, :ns], Ct[:, ns:] + Ct[:, :ns] @ X
        self.unstable = (A22, Bt[ns:], C2)
        if ns:
            P = solve_continuous_lyapunov(A11, -B1 @ B1.T)
            Q = solve_continuous_lyapunov(A11.T, -C1.T @ C1)
            Lp, Lq = _sqrtm_psd(P), _sqrtm_psd(Q)
            U, s, Vh = svd(Lq.T @ Lp)
            self.hsv = s
            keep = s > s[0] * 1e-14 if s.size else s > 0
            U, s, Vh = U[:, keep], s[keep], Vh[keep]
            Si = 1.0 / np.sqrt(s)
            Tr = Lp @ Vh.T * Si[None, :]          # x = Tr xb
            Tl = (Si[:, None] * U.T) @ Lq.T        # xb = Tl x
            self.bal = (Tl @ A11 @ Tr, Tl @ B1, C1 @ Tr)
        else:
            self.hsv = np.zeros(0)
            self.bal = (np.zeros((0, 0)), np.zeros((0, B.shape[1])), np.zeros((C.shape[0], 0)))

    @property
    def max_order(self) -> int:
        """Largest order available (the minimal part of the stable subsystem plus the unstable)."""
        return self.bal[0].shape[0] + self.n_unstable

    def __call__(self, order: int) -> ct.StateSpace:
        order = int(order)
        if not self.n_unstable <= order <= self.max_order:
            raise ValueError(f"order must be between {self.n_unstable} (unstable part) and "
                             f"{self.max_order}, got {order}")
        r = order - self.n_unstable
        Ab, Bb, Cb = self.bal
        Au, Bu, Cu = self.unstable
        A = np.block([[Ab[:r, :r], np.zeros((r, Au.shape[0]))], [np.zeros((Au.shape[0], r)), Au]])
        B = np.vstack([Bb[:r], Bu])
        C = np.hstack([Cb[:, :r], Cu])
        return ct.ss(A, B, C, self.D)
