"""The structured singular value mu for complex full-block structures: bounds and frequency sweeps.

A structure is a list of ``(n_inputs, n_outputs)`` complex full blocks (CONTRACT), one per Delta_i:
Delta_i maps the ``n_inputs`` outputs z_i of the closed loop N to its ``n_outputs`` inputs w_i, so N
(``nz x nw``) has its rows partitioned by the n_inputs and its columns by the n_outputs, and

    mu(N) = 1 / min { ||Delta|| : Delta = diag(Delta_i), det(I - N Delta) = 0 }.

* Upper bound (:func:`mu_upper`): min over D = diag(d_i I) of sigma_max(D_z N D_w^-1), computed by
  SLICOT's AB13MD (Fan, Tits and Doyle 1991) on N padded with zero rows/columns to square blocks
  (padding changes neither mu nor the bound). It returns the optimal d_i, the D-scales of D-K iteration.
* Lower bound (:func:`mu_lower`): the power iteration of Packard and Doyle (1993) for full complex
  blocks, restarted from several vectors; every candidate is turned into an admissible Delta with
  ||Delta_i|| = 1 and the bound reported is the spectral radius rho(N Delta), so it is a true lower
  bound whether or not the iteration converged; :func:`worst_perturbation` returns that Delta, scaled
  to the smallest destabilising size.

For at most three complex full blocks the upper bound equals mu (Doyle 1982; Packard and Doyle 1993),
so the two bounds must meet; ``tests/test_robust_mu.py`` checks that for one scalar plus one full block.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import slycot

from .lft import FreqResp

__all__ = ["check_blocks", "mu_upper", "mu_lower", "worst_perturbation", "MuSweep", "mu_sweep"]


def check_blocks(blocks, nz: int | None = None, nw: int | None = None) -> list[tuple[int, int]]:
    """Validate a block structure; with nz, nw also that it fits an nz x nw matrix."""
    try:
        bl = [(int(a), int(b)) for a, b in blocks]
    except (TypeError, ValueError):
        raise ValueError(f"blocks must be a list of (n_inputs, n_outputs) pairs, got {blocks!r}")
    if not bl or any(a < 1 or b < 1 for a, b in bl):
        raise ValueError(f"every block needs n_inputs >= 1 and n_outputs >= 1, got {bl}")
    if nz is not None and sum(a for a, _ in bl) != nz:
        raise ValueError(f"blocks' n_inputs sum to {sum(a for a, _ in bl)} but the closed loop has "
                         f"{nz} performance/uncertainty outputs")
    if nw is not None and sum(b for _, b in bl) != nw:
        raise ValueError(f"blocks' n_outputs sum to {sum(b for _, b in bl)} but the closed loop has "
                         f"{nw} exogenous/uncertainty inputs")
    return bl


def _pad(M, bl):
    """Square-block embedding of M (zero rows/columns) and the block sizes."""
    sizes = [max(a, b) for a, b in bl]
    n = sum(sizes)
    Z = np.zeros((n, n), dtype=complex)
    ro = co = 0
    rows, cols = [], []
    for (a, b), s in zip(bl, sizes):
        rows += list(range(ro, ro + a))
        cols += list(range(co, co + b))
        ro += s
        co += s
    Z[np.ix_(rows, cols)] = M
    return Z, sizes


def mu_upper(M, blocks, x=None):
    """Upper bound of mu(M) for complex full blocks and its D-scales.

    Returns
    -------
    mu : float, the bound [-].
    d : ndarray, one positive scale per block (normalised so the last is 1): sigma_max(D_z M D_w^-1)
        = mu with D_z = diag(d_i I_{n_inputs_i}), D_w = diag(d_i I_{n_outputs_i}).
    x : warm start for the next call at a nearby matrix (AB13MD's ``x``).
    """
    M = np.atleast_2d(np.asarray(M, dtype=complex))
    bl = check_blocks(blocks, *M.shape)
    if len(bl) == 1:
        return float(np.linalg.svd(M, compute_uv=False)[0]), np.ones(1), None
    Z, sizes = _pad(M, bl)
    if not np.any(Z):
        return 0.0, np.ones(len(bl)), None
    try:
        mu, d, _, xo = slycot.ab13md(Z, np.array(sizes), np.full(len(sizes), 2), x)
    except Exception:  # noqa: BLE001 - a bad warm start: retry cold
        mu, d, _, xo = slycot.ab13md(Z, np.array(sizes), np.full(len(sizes), 2))
    starts = np.cumsum([0] + sizes[:-1])
    dv = np.asarray(d, dtype=float)[starts]
    dv = dv / dv[-1]
    return float(mu), dv, xo


def _unit_delta(a, b, bl):
    """Delta_i = b_i a_i^H / (|a_i| |b_i|) (n_outputs_i x n_inputs_i, norm 1), block diagonal."""
    nz, nw = sum(x for x, _ in bl), sum(y for _, y in bl)
    Delta = np.zeros((nw, nz), dtype=complex)
    r = c = 0
    for ni, no in bl:
        ai, bi = a[r:r + ni], b[c:c + no]
        na, nb = np.linalg.norm(ai), np.linalg.norm(bi)
        if na > 0 and nb > 0:
            Delta[c:c + no, r:r + ni] = np.outer(bi, ai.conj()) / (na * nb)
        else:
            Delta[c:c + no, r:r + ni] = np.eye(no, ni)
        r += ni
        c += no
    return Delta


def _rho(M, Delta):
    ev = np.linalg.eigvals(M @ Delta)
    k = int(np.argmax(np.abs(ev)))
    return float(np.abs(ev[k])), ev[k]


def _rescale_blocks(x, x_sizes, y, y_sizes):
    """x cut into blocks of ``x_sizes``, each scaled to the norm of the matching block of y (cut by
    ``y_sizes``); a zero block of x stays zero. The alignment step of the power iteration, used in
    both directions (rows to columns and back)."""
    out = np.empty(x.shape[0], dtype=complex)
    r = c = 0
    for nx, ny in zip(x_sizes, y_sizes):
        nxi, nyi = np.linalg.norm(x[r:r + nx]), np.linalg.norm(y[c:c + ny])
        out[r:r + nx] = x[r:r + nx] * (nyi / nxi if nxi > 0 else 0.0)
        r += nx
        c += ny
    return out


def _power(M, bl, b, iters=200, tol=1e-10):
    nw = M.shape[1]
    w = np.ones(nw, dtype=complex)
    beta_old = 0.0
    a = M @ b
    for _ in range(iters):
        a = M @ b
        na = np.linalg.norm(a)
        if na == 0:
            break
        a /= na
        z = _rescale_blocks(a, [ni for ni, _ in bl], w, [no for _, no in bl])
        w = M.conj().T @ z
        nw_ = np.linalg.norm(w)
        if nw_ == 0:
            break
        w /= nw_
        b = _rescale_blocks(w, [no for _, no in bl], a, [ni for ni, _ in bl])
        nb = np.linalg.norm(b)
        if nb == 0:
            break
        b /= nb
        if abs(na - beta_old) <= tol * max(na, 1e-300):
            break
        beta_old = na
    return a, b


def worst_perturbation(M, blocks, restarts: int = 8, seed: int = 0):
    """(lower bound of mu(M), Delta): a block-diagonal Delta with det(I - M Delta) = 0 and
    ||Delta|| = 1 / bound (the smallest destabilising perturbation found)."""
    M = np.atleast_2d(np.asarray(M, dtype=complex))
    bl = check_blocks(blocks, *M.shape)
    rng = np.random.default_rng(seed)
    nz, nw = M.shape
    # starts: the top right singular vector, then random complex vectors
    _, _, Vh = np.linalg.svd(M)
    starts = [Vh[0].conj().copy()]
    starts += [rng.normal(size=nw) + 1j * rng.normal(size=nw) for _ in range(restarts)]
    best, best_delta = 0.0, np.zeros((nw, nz), dtype=complex)
    for b0 in starts:
        b = b0 / np.linalg.norm(b0)
        a, b = _power(M, bl, b)
        D = _unit_delta(a, b, bl)
        r, lam = _rho(M, D)
        if r > best:
            best, best_delta = r, D / lam
    return best, best_delta


def mu_lower(M, blocks, restarts: int = 8, seed: int = 0) -> float:
    """Lower bound of mu(M) (see :func:`worst_perturbation`)."""
    return worst_perturbation(M, blocks, restarts, seed)[0]


@dataclass
class MuSweep:
    """mu bounds of a closed loop over frequency.

    Attributes: omega [rad/s]; upper, lower [-] per frequency (lower is None unless asked); d
    (len(omega), n_blocks) D-scales; peak (max of upper) and peak_frequency [rad/s].
    """

    omega: np.ndarray
    upper: np.ndarray
    d: np.ndarray
    lower: np.ndarray | None = None

    @property
    def peak(self) -> float:
        return float(np.max(self.upper))

    @property
    def peak_frequency(self) -> float:
        return float(self.omega[int(np.argmax(self.upper))])


def mu_sweep(N, blocks, omega, lower: bool = False, restarts: int = 4, method: str = "ab13md") -> MuSweep:
    """mu upper (and optionally lower) bound of the closed loop N (StateSpace or (A, B, C, D))
    on the frequency grid omega [rad/s].

    ``method``: "ab13md" (SLICOT, one call per frequency) or "golden" (two-block structures only:
    :func:`pendcon_course.robust.mu_two.mu_upper_two_blocks`, all frequencies at once, the same bound;
    one block is sigma_max either way)."""
    A, B, C, D = (N.A, N.B, N.C, N.D) if hasattr(N, "A") else N
    omega = np.asarray(omega, dtype=float)
    F = FreqResp(A, B, C, D)(omega)
    bl = check_blocks(blocks, F.shape[1], F.shape[2])
    if method not in ("ab13md", "golden"):
        raise ValueError(f"method must be 'ab13md' or 'golden', got {method!r}")
    lo = np.empty(omega.size) if lower else None
    if len(bl) == 1:                         # one full block: sigma_max, all frequencies at once
        up, dd = np.linalg.svd(F, compute_uv=False)[:, 0], np.ones((omega.size, 1))
    elif method == "golden" and len(bl) == 2:
        from .mu_two import mu_upper_two_blocks
        up, dd = mu_upper_two_blocks(F, bl)
    else:
        up = np.empty(omega.size)
        dd = np.empty((omega.size, len(bl)))
        x = None
        for k in range(omega.size):
            up[k], dd[k], x = mu_upper(F[k], bl, x)
    if lower:
        for k in range(omega.size):
            lo[k] = mu_lower(F[k], bl, restarts=restarts, seed=k)
    return MuSweep(omega, up, dd, lo)
