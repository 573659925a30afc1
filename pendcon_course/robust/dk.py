"""mu synthesis by D-K iteration, for any structure of complex full blocks.

One iteration (Doyle 1985; Skogestad and Postlethwaite, 2nd ed., Sect. 8.12):

1. **K step**: an H-infinity controller for the scaled plant D(s) P D(s)^-1 (:func:`hinf_synthesis`,
   at a gamma a few percent above the optimum, so the controller has no needlessly fast poles);
2. **check**: the closed loop F_l(P, K) of the *unscaled* plant must be stable (eigenvalues): a mu
   value on a frequency grid says nothing about an unstable loop, so an unstable K is never kept;
3. **D step**: the mu upper bound of F_l(P, K)(j omega) on ``omega`` with its optimal D-scales d_i
   (the performance block's scale is 1), each fitted by a stable minimum-phase transfer function
   (:func:`pendcon_course.robust.dfit.fit_dscale`, weighted near the mu peak);
4. **stop** when the peak of the mu bound improved by less than ``tol`` (relative) on the best so far,
   or after ``max_iter`` iterations; the best stable controller is kept.

Finally the controller's order is reduced by balanced truncation (:mod:`.reduce`: stable part; the
unstable part is kept) to the smallest order whose closed loop is stable and whose mu curve stays within
``reduce_tol`` times the peak of the full-order one at every frequency (each candidate re-checked).
"""
from __future__ import annotations

import time

import control as ct
import numpy as np

from ._threads import single_thread
from .dfit import fit_dscale, peak_weights
from .hinf import HinfError, hinf_synthesis
from .lft import FreqResp, check_plant, closed_loop_matrices, is_stable
from .mu import check_blocks, mu_sweep
from .reduce import BalancedTruncation

__all__ = ["musyn", "default_omega", "scaled_plant"]


def default_omega(P, per_decade: int = 12) -> np.ndarray:
    """A log grid [rad/s] two decades around P's pole magnitudes (at most 1e-3 .. 1e6)."""
    ev = np.abs(np.linalg.eigvals(P.A)) if P.nstates else np.array([1.0])
    ev = ev[ev > 1e-9]
    lo = max(1e-3, ev.min() / 30) if ev.size else 1e-2
    hi = min(1e6, ev.max() * 30) if ev.size else 1e2
    n = int(np.ceil(np.log10(hi / lo) * per_decade)) + 1
    return np.logspace(np.log10(lo), np.log10(hi), n)


def scaled_plant(P, blocks, dhats, nmeas: int, ncon: int) -> ct.StateSpace:
    """diag(D_z(s), I) P diag(D_w(s)^-1, I) with D_z = diag(d_i I_{n_inputs_i}), D_w likewise.

    ``dhats`` holds one SISO system per block except the last (whose scale is 1).
    """
    left, right = [], []
    for (ni, no), dh in zip(blocks, list(dhats) + [None]):
        one = ct.ss([], [], [], [[1.0]])
        d = one if dh is None else dh
        di = one if dh is None else _inverse(dh)
        left += [d] * ni
        right += [di] * no
    left += [ct.ss([], [], [], [[1.0]])] * nmeas
    right += [ct.ss([], [], [], [[1.0]])] * ncon
    L = ct.append(*left)
    R = ct.append(*right)
    Ps = ct.ss(P.A, P.B, P.C, P.D)
    S = L * Ps * R
    return ct.ss(S.A, S.B, S.C, S.D, inputs=list(P.input_labels), outputs=list(P.output_labels),
                 name="P_scaled")


def _inverse(d):
    """The inverse of a biproper SISO StateSpace (D != 0)."""
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (d.A, d.B, d.C, d.D))
    Di = 1.0 / D[0, 0]
    if A.size == 0:
        return ct.ss([], [], [], [[Di]])
    return ct.ss(A - B @ C * Di, B * Di, -Di * C, [[Di]])


def _evaluate(P, K, bl, omega, nmeas, ncon):
    Acl, Bcl, Ccl, Dcl = closed_loop_matrices(P, K, nmeas, ncon)
    stable, maxre = is_stable(Acl)
    sweep = mu_sweep((Acl, Bcl, Ccl, Dcl), bl, omega) if stable else None
    return stable, maxre, sweep


def _reduce(P, K, bl, omega, nmeas, ncon, mu_full, reduce_tol):
    """Smallest balanced truncation of K keeping the loop stable and the mu curve within
    reduce_tol * peak; the order is bisected (each candidate fully re-checked)."""
    n = K.nstates
    Kss = ct.ss(K.A, K.B, K.C, K.D)
    try:
        bt = BalancedTruncation(Kss)
        nu = bt.n_unstable

        def truncate(order):
            return bt(order)
    except (ValueError, np.linalg.LinAlgError):   # fall back to SLICOT's AB09 (one call per order)
        nu = int(np.sum(np.linalg.eigvals(K.A).real >= 0)) if n else 0

        def truncate(order):
            return ct.balred(Kss, order, method="truncate")
    cache = {}

    def ok(order):
        if order not in cache:
            try:
                Kr = truncate(order)
            except Exception:  # noqa: BLE001 - this order is not reachable
                cache[order] = None
                return None
            Acl, Bcl, Ccl, Dcl = closed_loop_matrices(P, Kr, nmeas, ncon)
            if not is_stable(Acl)[0]:
                cache[order] = None
                return None
            # cheap certificate first: with the full-order loop's D-scales fixed, sigma_max of the
            # scaled reduced loop bounds its mu from above at every frequency
            F = FreqResp(Acl, Bcl, Ccl, Dcl)(omega)
            sig = np.linalg.svd(dl[:, :, None] * F / dr[:, None, :], compute_uv=False)[:, 0]
            # the whole curve must stay close: the peak alone would let a truncation change the
            # low-frequency behaviour (e.g. the near-integral action) unnoticed
            good = np.all(sig <= mu_full.upper + reduce_tol * mu_full.peak)
            cache[order] = (Kr, None) if good else None
        return cache[order]

    dl = np.hstack([np.repeat(mu_full.d[:, [i]], ni, axis=1) for i, (ni, _) in enumerate(bl)])
    dr = np.hstack([np.repeat(mu_full.d[:, [i]], no, axis=1) for i, (_, no) in enumerate(bl)])
    lo, hi = max(nu, 1), n          # invariant: order hi is acceptable (n: K itself)
    while hi - lo > 0:
        mid = (lo + hi) // 2
        if ok(mid) is not None:
            hi = mid
        else:
            lo = mid + 1
    if hi < n and ok(hi) is not None:
        Kr = ok(hi)[0]
        return Kr, _evaluate(P, Kr, bl, omega, nmeas, ncon)[2]
    return K, None


def musyn(P, nmeas: int, ncon: int, blocks, omega=None, *, max_iter: int = 10, tol: float = 0.001,
          max_order: int = 4, suboptimal: float = 0.005, gtol: float = 0.001, reduce: bool = True,
          reduce_tol: float = 0.005, callback=None):
    """mu synthesis by D-K iteration (CONTRACT): ``(K, info)``.

    Parameters
    ----------
    P : generalized plant (StateSpace): inputs (w_1..w_m, u), outputs (z_1..z_m, y), the uncertainty
        channels first and the performance channel last, measurements and controls last.
    nmeas, ncon : number of measurements and controls.
    blocks : list of (n_inputs, n_outputs) complex full blocks, uncertainty blocks first and the
        performance block last (n_inputs: rows of the closed loop, n_outputs: its columns).
    omega : frequency grid [rad/s] for mu and the D-scale fits (default :func:`default_omega`).
    max_iter, tol : stop rule (iterations; relative improvement of the mu peak).
    max_order : highest order of each fitted D-scale.
    suboptimal : relative distance of each H-infinity step's gamma above its optimum.
    gtol : relative accuracy of each H-infinity step's bisection for the optimum.
    reduce, reduce_tol : balanced truncation of the final controller, accepted if the closed loop
        stays stable and its mu peak grows by at most reduce_tol (relative).
    callback : called after every iteration with that iteration's record (dict), e.g. to print
        progress.

    Returns
    -------
    K : StateSpace, u = K y (inputs/outputs named after P's y and u).
    info : dict with ``mu_peak`` (peak of the mu upper bound of F_l(P, K) over omega), ``omega``,
        ``mu`` (the bound per frequency), ``stable`` (always True for a returned K), ``history``
        (per iteration: iteration, gamma, mu_peak, stable, d_orders, seconds), ``order`` and
        ``order_full`` of K, ``iterations``, ``stop`` (why it stopped), ``seconds``.
    """
    t0 = time.perf_counter()
    P = check_plant(P, nmeas, ncon)
    nz, nw = P.noutputs - nmeas, P.ninputs - ncon
    bl = check_blocks(blocks, nz, nw)
    omega = default_omega(P) if omega is None else np.asarray(omega, dtype=float)
    if omega.ndim != 1 or omega.size < 4 or np.any(omega <= 0) or np.any(np.diff(omega) <= 0):
        raise ValueError("omega must be an increasing array of at least 4 positive frequencies [rad/s]")
    history = []
    best = None            # (mu_peak, K, sweep, iteration)
    dhats = []
    thetas = [None] * (len(bl) - 1)    # last fits, warm starts for the next D step
    gamma_prev = None
    stop = f"max_iter = {max_iter} reached"
    with single_thread():
        for it in range(1, max_iter + 1):
            ti = time.perf_counter()
            Ps = P if not dhats else scaled_plant(P, bl, dhats, nmeas, ncon)
            try:
                r = hinf_synthesis(Ps, nmeas, ncon, suboptimal=suboptimal, verify=False, gtol=gtol,
                                   gamma_init=None if gamma_prev is None else gamma_prev * 1.5)
            except HinfError as exc:
                if best is None:
                    raise
                stop = f"H-infinity step failed at iteration {it}: {exc}"
                break
            gamma_prev = r.gamma
            stable, maxre, sw = _evaluate(P, r.K, bl, omega, nmeas, ncon)
            rec = {"iteration": it, "gamma": r.gamma, "stable": bool(stable),
                   "max_real_pole": maxre, "mu_peak": sw.peak if stable else float("inf"),
                   "mu_peak_frequency": sw.peak_frequency if stable else float("nan"),
                   "controller_order": r.K.nstates, "d_orders": [], "seconds": 0.0}
            if not stable:
                rec["seconds"] = time.perf_counter() - ti
                history.append(rec)
                if callback:
                    callback(rec)
                stop = f"closed loop unstable at iteration {it} (max Re = {maxre:.3g}); kept the best"
                if best is None:
                    raise HinfError(stop)
                break
            improved = best is None or sw.peak < best[0] * (1.0 - tol)
            if best is None or sw.peak < best[0]:
                best = (sw.peak, r.K, sw, it)
            # D step: fit the scales of every block but the last
            wts = peak_weights(sw.upper)
            dhats, orders = [], []
            for i in range(len(bl) - 1):
                dh, n, _, thetas[i] = fit_dscale(omega, sw.d[:, i], wts, max_order=max_order,
                                                 warm=thetas[i])
                dhats.append(dh)
                orders.append(n)
            rec["d_orders"] = orders
            rec["seconds"] = time.perf_counter() - ti
            history.append(rec)
            if callback:
                callback(rec)
            if not improved:
                stop = f"mu peak improved by less than {tol:.1%} at iteration {it}"
                break
            if len(bl) == 1:
                stop = "a single (performance) block: one H-infinity step is the mu-optimal design"
                break
    mu_peak, K, sw, it_best = best
    order_full = K.nstates
    if reduce and K.nstates > 1:
        Kr, swr = _reduce(P, K, bl, omega, nmeas, ncon, sw, reduce_tol)
        if swr is not None:
            K, sw = Kr, swr
    K = ct.ss(K.A, K.B, K.C, K.D, inputs=list(P.output_labels[nz:]), outputs=list(P.input_labels[nw:]),
              name="K_mu", states=[f"K_x{i}" for i in range(K.nstates)])
    Acl = closed_loop_matrices(P, K, nmeas, ncon)[0]
    stable, maxre = is_stable(Acl)
    if not stable:  # cannot happen: every candidate was checked; kept as a guard
        raise HinfError(f"final closed loop unstable (max Re = {maxre:.3g})")
    info = {"mu_peak": sw.peak, "mu_peak_frequency": sw.peak_frequency, "omega": omega,
            "mu": sw.upper, "dscales": sw.d, "stable": True, "max_real_pole": maxre,
            "history": history, "best_iteration": it_best, "order": K.nstates,
            "order_full": order_full, "iterations": len(history), "stop": stop,
            "seconds": time.perf_counter() - t0}
    return K, info
