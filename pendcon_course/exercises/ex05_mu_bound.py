"""Exercise 05 · a mu upper bound by D-scaling, by hand (notebooks 05-06, Sect. IV).

For complex full blocks Delta = diag(Delta_1, ..., Delta_m) (``blocks`` = ``(n_inputs, n_outputs)``
pairs, the course's convention of :mod:`pendcon_course.robust.mu`),

    mu(M) <= min over d_i > 0 of sigma_max(D_z M D_w^-1),  D_z = diag(d_i I_{n_inputs_i}),
                                                            D_w = diag(d_i I_{n_outputs_i}).

The student writes that minimisation; the grader compares it on fresh matrices (some badly scaled,
where sigma_max(M) is far above mu) with the course's bound (SLICOT AB13MD,
:func:`pendcon_course.robust.mu_upper`) and checks it never falls below the course's lower bound
(:func:`pendcon_course.robust.mu_lower`), which no upper bound can.
"""
from __future__ import annotations

import numpy as np

from ..robust.mu import mu_lower, mu_upper
from .checks import Feedback
from .grading import call, quiet, student_float
from .variant import rng

__all__ = ["EXERCISE", "problem", "fresh_cases", "check_mu_upper_bound", "REL_TOL"]

EXERCISE = "ex05_mu_bound"
REL_TOL = 0.01
"""Relative tolerance [-] against the course's bound (an optimiser's accuracy, not AB13MD's)."""


def problem(student_id: str | None = None):
    """The student's matrix: the course's H-infinity closed loop N(j omega) against the all-pass
    uncertainty set (structure [(1, 1), (3, 3)]) at a frequency omega [rad/s] drawn from the id.

    Returns ``(M, blocks, omega)``.
    """
    from ..robust.design import hinf_design
    from ..robust.genplant import MU_BLOCKS, design_plant, generalized_plant
    from ..robust.lft import FreqResp, lower_lft
    from ..robust.uncertainty import w_delta
    from ..robust.weights import DEFAULT_WEIGHTS
    omega = round(float(np.exp(rng(student_id, EXERCISE).uniform(np.log(0.5), np.log(50.0)))), 2)
    with quiet():
        K = hinf_design().K
        N = lower_lft(generalized_plant(DEFAULT_WEIGHTS, design_plant(), w_delta=w_delta(0.004)), K, 2, 1)
        M = FreqResp(N.A, N.B, N.C, N.D)(np.array([omega]))[0]
    return M, [tuple(b) for b in MU_BLOCKS], omega


def fresh_cases(seed: int = 0):
    """(M, blocks) pairs the grader uses: random complex matrices, three of them badly scaled."""
    g = np.random.default_rng(seed)
    out = []
    for blocks in ([(1, 1), (3, 3)], [(1, 1), (1, 1), (2, 2)], [(2, 2), (1, 1)], [(1, 2), (2, 1)]):
        nz, nw = sum(a for a, _ in blocks), sum(b for _, b in blocks)
        M = g.normal(size=(nz, nw)) + 1j * g.normal(size=(nz, nw))
        out.append((M, blocks))
        # badly scaled: D0 M D0^-1 has the same mu but sigma_max far above it
        dz = np.concatenate([np.full(a, s) for (a, _), s in zip(blocks, 10.0 ** g.uniform(-2, 2, len(blocks)))])
        dw = np.concatenate([np.full(b, s) for (_, b), s in
                             zip(blocks, dz[np.cumsum([0] + [a for a, _ in blocks[:-1]])])])
        if len(out) <= 6:
            out.append((dz[:, None] * M / dw[None, :], blocks))
    return out


def check_mu_upper_bound(func, student_id: str | None = None, seed: int = 0) -> Feedback:
    """``func(M, blocks) -> float``: the D-scaled upper bound of mu(M) (a tuple's first item is used)."""
    fb = Feedback("mu upper bound by D-scaling")
    M0, b0, omega = problem(student_id)
    cases = [(M0, b0)] + fresh_cases(seed)
    for i, (M, blocks) in enumerate(cases):
        got, ok = call(fb, func, M.copy(), [tuple(b) for b in blocks])
        if not ok:
            return fb
        if isinstance(got, (tuple, list)) and got:
            got = got[0]
        got = student_float(fb, got, "the bound")
        if got is None:
            return fb
        with quiet():
            up, _, _ = mu_upper(M, blocks)
            lo = float(mu_lower(M, blocks))
        smax = float(np.linalg.svd(M, compute_uv=False)[0])
        rho = float(np.max(np.abs(np.linalg.eigvals(M)))) if M.shape[0] == M.shape[1] else None
        where = "your own matrix" if i == 0 else f"fresh matrix {i} (blocks {blocks})"
        if abs(got - up) <= REL_TOL * up:
            continue
        if abs(got - smax) <= 1e-6 * smax and smax > up * (1 + REL_TOL):
            return fb.fail(f"{where}: you returned sigma_max(M) = {smax:.4g}, the unstructured bound; scale "
                           "with D: minimise sigma_max(D_z M D_w^-1) over the block scales d_i")
        if rho is not None and abs(got - rho) <= 1e-6 * max(rho, 1e-12):
            return fb.fail(f"{where}: you returned the spectral radius {rho:.4g}: that is a *lower* bound of "
                           "mu for complex blocks, not the upper bound")
        if got < lo * (1 - 1e-6):
            return fb.fail(f"{where}: {got:.4g} is below a lower bound of mu ({lo:.4g}), so it cannot be an "
                           "upper bound: the scaling must be a similarity, D_z M D_w^-1 (the inverse on the "
                           "right), with one d_i per block repeated over the block's rows and columns")
        if got > up:
            return fb.fail(f"{where}: {got:.4g} is a valid bound but {got / up - 1:.1%} above the optimal "
                           f"D-scaled bound {up:.4g}: your minimisation stops early (optimise over log d_i, "
                           "fix the last d to 1, start from several points)")
        return fb.fail(f"{where}: {got:.4g}, expected {up:.4g} (within {REL_TOL:.0%})")
    fb.messages.append(f"within {REL_TOL:.0%} of the course's D-scaled bound on your matrix (omega = {omega} "
                       f"rad/s) and on {len(cases) - 1} fresh ones, badly scaled ones included; never below "
                       "the lower bound")
    return fb
