"""The mu upper bound of a two-block structure on a whole frequency grid at once (golden section).

For two complex full blocks the D-scaling has one free parameter: with D_z = diag(d I_{n_inputs_1}, I)
and D_w = diag(d I_{n_outputs_1}, I) the bound is

    mu_up(M) = min over d > 0 of sigma_max(D_z M D_w^-1),
    D_z M D_w^-1 = [[M11, d M12], [M21 / d, M22]],

and sigma_max(e^S M e^-S) is a convex function of the real diagonal S (Sezginer and Overton 1990), so
the function of x = ln d is convex: a golden-section search finds its minimum. Run for every
frequency of a grid together (one batched SVD per step), it replaces the per-frequency AB13MD calls of
:func:`pendcon_course.robust.mu.mu_upper` where only the bound is needed (the mu analysis behind the
notebook 06 explorer). The bound is the same quantity AB13MD computes for complex blocks (its G-scales
vanish), and for one scalar plus one full block it equals mu (at most three blocks);
``tests/test_robust_mu.py`` compares both methods on random matrices and on the pendulum loop.
"""
from __future__ import annotations

import numpy as np

__all__ = ["mu_upper_two_blocks", "X_RANGE"]

X_RANGE = 35.0
"""Search interval of x = ln d: |x| <= 35, i.e. d in 6e-16 .. 1.6e15 [-]."""
_PHI = (np.sqrt(5.0) - 1.0) / 2.0


def _smax(F, n1i, n1o, x):
    """sigma_max of the D-scaled matrices, one scale exp(x[k]) per matrix F[k]."""
    d = np.exp(x)[:, None, None]
    G = F.copy()
    G[:, :n1i, n1o:] *= d
    G[:, n1i:, :n1o] /= d
    return np.linalg.svd(G, compute_uv=False)[:, 0]


def mu_upper_two_blocks(F, blocks, tol: float = 1e-10):
    """Upper bound of mu and its D-scales for a stack of matrices F (n, nz, nw), two full blocks.

    Parameters
    ----------
    F : complex array (n, nz, nw): the closed loop at n frequencies.
    blocks : two (n_inputs, n_outputs) pairs (rows, columns of each block), as for
        :func:`pendcon_course.robust.mu.mu_upper`.
    tol : width of the final interval in x = ln d [-].

    Returns
    -------
    upper : (n,) the bound per matrix [-].
    d : (n, 2) the D-scales (d, 1), normalised like ``mu_upper``'s (last block 1).
    """
    F = np.asarray(F, dtype=complex)
    if F.ndim != 3 or len(blocks) != 2:
        raise ValueError("mu_upper_two_blocks needs a stack of matrices (n, nz, nw) and two blocks")
    (n1i, n1o), (n2i, n2o) = blocks
    if F.shape[1] != n1i + n2i or F.shape[2] != n1o + n2o:
        raise ValueError(f"blocks {blocks} do not fit {F.shape[1]} x {F.shape[2]} matrices")
    n = F.shape[0]
    a, b = np.full(n, -X_RANGE), np.full(n, X_RANGE)
    c, e = b - _PHI * (b - a), a + _PHI * (b - a)
    fc, fe = _smax(F, n1i, n1o, c), _smax(F, n1i, n1o, e)
    steps = int(np.ceil(np.log(tol / (2 * X_RANGE)) / np.log(_PHI)))
    for _ in range(steps):
        left = fc <= fe                      # the minimum lies in [a, e]: drop (e, b]
        b = np.where(left, e, b)
        a = np.where(left, a, c)
        c_new = np.where(left, b - _PHI * (b - a), e)
        e_new = np.where(left, c, a + _PHI * (b - a))
        moved = np.where(left, c_new, e_new)
        fm = _smax(F, n1i, n1o, moved)
        fe, fc = np.where(left, fc, fm), np.where(left, fm, fe)
        c, e = c_new, e_new
    x = 0.5 * (a + b)
    up = _smax(F, n1i, n1o, x)
    return up, np.column_stack([np.exp(x), np.ones(n)])
