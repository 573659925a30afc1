"""H-infinity synthesis on SLICOT's SB10AD (through slycot), with a bracketed gamma search.

Why not ``control.hinfsyn``: it asks SB10AD to bisect down from gamma = 1e100 and returns the
controller *at* the optimum it finds. Timed the same way (warm, median of 5, one BLAS thread each;
``benchmarks/bench_hinf.py``, ``docs/benchmarks.md``) it is not slow but 3-5 x slower than this
module on the course's plants (1.5-4.9 s against 0.46-1.0 s, measured on a shared machine at load
11), and what it returns is the problem: at the optimum I - gamma^-2 X Y is nearly
singular, its controllers have poles at 1e9-1e11 rad/s, and their closed loops, measured by the
frequency sweep, are unstable on two of the four course plants and exceed the reported gamma 16-fold on
a third. Here

1. the plant is checked first (partition, (A, B2) stabilizable, (C2, A) detectable, D12 full column
   rank, D21 full row rank) and any failure is one clear line (:class:`HinfError`);
2. states are balanced and the control and measurement channels normalised (neither changes the
   closed-loop norm), because the IdHFDyn puts poles at 2600 rad/s next to modes at 5 rad/s;
3. gamma is bracketed from below by the Parrott bound at infinity and from above by growing a first
   guess until SB10AD returns an admissible controller, then bisected (in log scale) to ``gtol``;
4. the controller is computed at a *suboptimal* gamma, ``(1 + suboptimal)`` times the optimum, so that
   it has no needlessly fast poles (near the optimum I - gamma^-2 X Y becomes singular and the
   controller's poles run off to infinity);
5. the closed loop is checked for stability and its H-infinity norm is measured independently by a
   dense frequency sweep (:func:`pendcon_course.robust.norms.hinf_norm_sweep`); a controller whose
   sweep exceeds the gamma it was computed for is not returned.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import control as ct
import numpy as np
import slycot
from slycot.exceptions import SlycotArithmeticError, SlycotParameterError

from ._threads import single_thread
from .lft import check_plant, closed_loop_matrices, is_stable, partition
from .norms import hinf_norm_sweep

__all__ = ["HinfError", "HinfResult", "hinf_synthesis", "hinfsyn", "check_assumptions"]


class HinfError(ValueError):
    """No H-infinity controller for this generalized plant (the message says why, in one line)."""


@dataclass
class HinfResult:
    """Everything one synthesis produced.

    Attributes
    ----------
    K : the controller (u = K y), StateSpace named ``K`` with inputs/outputs from P's y and u names.
    gamma : the gamma the controller was computed for (the returned bound) [-].
    gamma_opt : the smallest gamma found admissible by the bisection (to ``gtol``) [-].
    norm : the closed-loop H-infinity norm measured by the frequency sweep [-] (<= gamma).
    peak_frequency : where the sweep found it [rad/s].
    closed_loop_poles : eigenvalues of F_l(P, K) [1/s].
    calls : number of SB10AD calls; seconds: wall time [s].
    """

    K: ct.StateSpace
    gamma: float
    gamma_opt: float
    norm: float
    peak_frequency: float
    closed_loop_poles: np.ndarray
    calls: int = 0
    seconds: float = 0.0
    history: list = field(default_factory=list)   # (gamma, admissible) per SB10AD call


def _rank(M, tol=1e-9):
    if M.size == 0:
        return 0
    s = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(s > tol * max(1.0, s[0])))


def check_assumptions(P, nmeas: int, ncon: int) -> None:
    """Raise :class:`HinfError` (one line) if P violates an assumption of the Glover-Doyle formulas."""
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(P, nmeas, ncon)
    n = A.shape[0]
    if C1.shape[0] < ncon:
        raise HinfError(f"fewer performance outputs ({C1.shape[0]}) than controls ({ncon}): "
                        "D12 cannot have full column rank")
    if B1.shape[1] < nmeas:
        raise HinfError(f"fewer exogenous inputs ({B1.shape[1]}) than measurements ({nmeas}): "
                        "D21 cannot have full row rank")
    r12, r21 = _rank(D12), _rank(D21)
    if r12 < ncon:
        raise HinfError(f"D12 is rank deficient (rank {r12} < {ncon} controls): weight every control "
                        "with a nonzero feedthrough (a biproper W2)")
    if r21 < nmeas:
        raise HinfError(f"D21 is rank deficient (rank {r21} < {nmeas} measurements): every "
                        "measurement needs its own noise/disturbance input")
    if n == 0:
        return
    # PBH test with eigenvectors: a mode with Re >= 0 whose left eigenvector is orthogonal to B2
    # (right eigenvector in the null space of C2) cannot be stabilised (detected).
    lam, W = np.linalg.eig(A.T)          # left eigenvectors of A
    lamr, V = np.linalg.eig(A)
    scale = max(1.0, float(np.max(np.abs(lam))))
    b2n, c2n = max(np.linalg.norm(B2), 1e-300), max(np.linalg.norm(C2), 1e-300)
    for k in np.nonzero(lam.real >= -1e-9 * scale)[0]:
        w = W[:, k] / np.linalg.norm(W[:, k])
        if np.linalg.norm(w.conj() @ B2) / b2n < 1e-9:
            raise HinfError(f"(A, B2) is not stabilizable: the mode at s = {lam[k]:.4g} 1/s cannot be "
                            "moved by the controls")
    for k in np.nonzero(lamr.real >= -1e-9 * scale)[0]:
        v = V[:, k] / np.linalg.norm(V[:, k])
        if np.linalg.norm(C2 @ v) / c2n < 1e-9:
            raise HinfError(f"(C2, A) is not detectable: the mode at s = {lamr[k]:.4g} 1/s is not seen "
                            "by the measurements")


def _balance(A, B, C, iters: int = 8):
    """Diagonal state scaling t (x = diag(t) x') that balances row and column norms of [A B; C .]."""
    n = A.shape[0]
    t = np.ones(n)
    if n == 0:
        return t
    for _ in range(iters):
        At = A * t[None, :] / t[:, None]
        Bt, Ct = B / t[:, None], C * t[None, :]
        off = At - np.diag(np.diag(At))
        col = np.sqrt(np.sum(off ** 2, axis=0) + np.sum(Ct ** 2, axis=0))
        row = np.sqrt(np.sum(off ** 2, axis=1) + np.sum(Bt ** 2, axis=1))
        f = np.where((col > 0) & (row > 0), np.sqrt(row / np.where(col > 0, col, 1.0)), 1.0)
        f = np.clip(f, 1e-4, 1e4)
        if np.all(np.abs(np.log(f)) < 1e-3):
            break
        t = t * f
    return t


def _sb10ad(A, B, C, D, nmeas, ncon, gamma):
    n, m = B.shape
    p = C.shape[0]
    try:
        out = slycot.sb10ad(n, m, p, ncon, nmeas, gamma, A, B, C, D, job=4)
    except (SlycotArithmeticError, SlycotParameterError, ValueError) as exc:
        return None, getattr(exc, "info", -1)
    return out, 0


_INFO = {1: "[A - jwI, B2; C1, D12] loses column rank on the imaginary axis (a plant zero or pole "
            "on s = jw that the performance outputs do not see; move weight poles off the axis)",
         2: "[A - jwI, B1; C2, D21] loses row rank on the imaginary axis (a plant zero or pole on "
            "s = jw that the exogenous inputs do not excite; move weight poles off the axis)",
         3: "D12 is rank deficient", 4: "D21 is rank deficient"}


def hinf_synthesis(P, nmeas: int, ncon: int, *, suboptimal: float = 0.03, gtol: float = 0.01,
                   gamma_max: float = 1e6, gamma_init: float | None = None,
                   verify: bool = True) -> HinfResult:
    """Suboptimal H-infinity controller for the generalized plant P (measurements, controls last).

    Parameters
    ----------
    P : control.StateSpace, continuous time, inputs (w, u), outputs (z, y).
    nmeas, ncon : number of measurements y (last outputs) and controls u (last inputs).
    suboptimal : the controller is computed at gamma = (1 + suboptimal) * gamma_opt [-].
    gtol : relative accuracy of the bisection for gamma_opt [-].
    gamma_max : give up (HinfError) if no admissible controller exists below this gamma [-].
    gamma_init : first guess of an admissible gamma (speeds up repeated designs, e.g. D-K).
    verify : measure the closed-loop norm by a frequency sweep (else ``norm`` is nan).

    Returns
    -------
    HinfResult (``K`` and ``gamma`` are what :func:`hinfsyn` returns).
    """
    with single_thread():
        return _hinf_synthesis(P, nmeas, ncon, suboptimal, gtol, gamma_max, gamma_init, verify)


def _hinf_synthesis(P, nmeas, ncon, suboptimal, gtol, gamma_max, gamma_init, verify):
    t0 = time.perf_counter()
    P = check_plant(P, nmeas, ncon)
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(P, nmeas, ncon)
    tb = _balance(A, np.hstack([B1, B2]), np.vstack([C1, C2]))
    check_assumptions(ct.ss(A * tb[None, :] / tb[:, None], np.vstack([B1.T, B2.T]).T / tb[:, None],
                            np.vstack([C1, C2]) * tb[None, :], P.D), nmeas, ncon)
    nw, nz = B1.shape[1], C1.shape[0]
    # --- scaling: controls and measurements normalised, states balanced -------------------------
    su = 1.0 / np.maximum(np.linalg.norm(D12, axis=0), 1e-300)          # u = diag(su) u'
    sy = 1.0 / np.maximum(np.linalg.norm(D21, axis=1), 1e-300)          # y' = diag(sy) y
    B2s, D12s, D22s = B2 * su[None, :], D12 * su[None, :], (D22 * su[None, :]) * sy[:, None]
    C2s, D21s = C2 * sy[:, None], D21 * sy[:, None]
    Bs, Cs = np.hstack([B1, B2s]), np.vstack([C1, C2s])
    t = _balance(A, Bs, Cs)
    As, Bs, Cs = A * t[None, :] / t[:, None], Bs / t[:, None], Cs * t[None, :]
    Ds = np.block([[D11, D12s], [D21s, D22s]])
    # SB10AD's formulas assume D22 = 0 after its own loop shifting; remove D22 explicitly.
    D22z = Ds[nz:, nw:].copy()
    Ds0 = Ds.copy()
    Ds0[nz:, nw:] = 0.0

    # --- gamma bracket -------------------------------------------------------------------------
    def perp_norm(M, basis_cols):
        if M.size == 0:
            return 0.0
        Q, _ = np.linalg.qr(basis_cols)
        R = M - Q @ (Q.T @ M)
        return float(np.linalg.svd(R, compute_uv=False)[0]) if R.size else 0.0

    lo = max(perp_norm(D11, D12), perp_norm(D11.T, D21.T), 1e-8)
    history, calls = [], 0
    Pscaled = ct.ss(As, Bs, Cs, Ds0)

    # Stability margin of the closed loop, relative to the fastest open-loop mode: 1e-11 of it, a few
    # thousand times the eigenvalue solver's rounding (eps |A|) but far below any pole a design places.
    # (It was 1e-9: with W2's pole at 1e4 rad/s that is 1e-5 1/s, exactly W1's quasi-integrator, which
    # stays a closed-loop pole; whether a controller passed then hung on the last digits.)
    stab_tol = 1e-11 * max(1.0, float(np.max(np.abs(np.linalg.eigvals(As)))))

    def attempt(g):
        nonlocal calls
        calls += 1
        out, info = _sb10ad(As, Bs, Cs, Ds0, nmeas, ncon, g)
        if out is None:
            history.append((g, False))
            if info in _INFO:
                raise HinfError(_INFO[info])
            return None
        _, Ak, Bk, Ck, Dk = out[:5]
        Kss = ct.ss(Ak, Bk, Ck, Dk)
        try:
            Acl = closed_loop_matrices(Pscaled, Kss, nmeas, ncon)[0]
        except ValueError:
            history.append((g, False))
            return None
        ok = is_stable(Acl, stab_tol)[0]
        history.append((g, bool(ok)))
        return (Ak, Bk, Ck, Dk) if ok else None

    hi = gamma_init if gamma_init is not None else max(10.0 * lo, 1.0)
    if hi <= lo:
        hi = 1.5 * lo
    found = attempt(hi)
    while found is None:
        lo = max(lo, hi)
        hi *= 10.0
        if hi > gamma_max:
            raise HinfError(f"no stabilizing controller achieves ||F_l(P, K)||_inf <= {gamma_max:g} "
                            "(weights too demanding or the plant cannot be stabilised)")
        found = attempt(hi)
    if gamma_init is not None and lo < hi / 10:
        # quick downward steps from a warm start before bisecting
        while hi / 2 > lo:
            if attempt(hi / 2) is None:
                lo = hi / 2
                break
            hi = hi / 2
    while hi / lo > 1.0 + gtol:
        mid = np.sqrt(hi * lo)
        if attempt(mid) is None:
            lo = mid
        else:
            hi = mid
    gamma_opt = hi

    # --- the suboptimal controller, verified --------------------------------------------------
    last_err = ""
    g0 = gamma_opt * (1.0 + suboptimal)
    # 5 % steps first; then wider ones: near a weight pole close to the imaginary axis (w_N1 = 1e-5
    # rad/s) SB10AD's "admissible" controller can fail the sweep at some gammas and pass at others
    for g in g0 * np.array([1.0, 1.05, 1.05 ** 2, 1.05 ** 3, 1.25, 1.5, 2.0]):
        ks = attempt(g)
        if ks is not None:
            Ak, Bk, Ck, Dk = ks
            Dk = np.atleast_2d(Dk)
            # undo D22 removal: K = K0 (I + D22 K0)^-1, then the channel scalings
            if np.any(D22z):
                K0 = ct.ss(Ak, Bk, Ck, Dk)
                Kfb = ct.feedback(K0, ct.ss(D22z), sign=-1)
                Ak, Bk, Ck, Dk = Kfb.A, Kfb.B, Kfb.C, Kfb.D
            Bk, Ck, Dk = Bk * sy[None, :], Ck * su[:, None], Dk * su[:, None] * sy[None, :]
            yl = list(P.output_labels[nz:])
            ul = list(P.input_labels[nw:])
            K = ct.ss(Ak, Bk, Ck, Dk, inputs=yl, outputs=ul, name="K",
                      states=[f"K_x{i}" for i in range(np.shape(Ak)[0])])
            Acl, Bcl, Ccl, Dcl = closed_loop_matrices(P, K, nmeas, ncon)
            poles = np.linalg.eigvals(Acl)
            if verify:
                nrm, wpk = hinf_norm_sweep(Acl, Bcl, Ccl, Dcl)
            else:
                nrm, wpk = float("nan"), float("nan")
            if not np.all(poles.real < 0):
                last_err = f"closed loop unstable after unscaling (max Re = {poles.real.max():.3g})"
            elif verify and not nrm <= g * (1 + 1e-6):
                last_err = f"frequency sweep finds ||F_l(P,K)|| = {nrm:.6g} > gamma = {g:.6g}"
            else:
                return HinfResult(K, float(g), float(gamma_opt), float(nrm), float(wpk), poles,
                                  calls, time.perf_counter() - t0, history)
    raise HinfError(f"synthesis could not be verified near gamma = {gamma_opt:.4g}: {last_err}")


def hinfsyn(P, nmeas: int, ncon: int, **kw):
    """H-infinity synthesis (CONTRACT): ``(K, gamma)`` for the generalized plant P.

    P has its measurements last among the outputs and its controls last among the inputs; the
    returned K closes u = K y. ``gamma`` is the bound the controller was computed for; the closed loop
    is verified stable and its norm, measured by a dense frequency sweep, is <= gamma. Keyword
    arguments go to :func:`hinf_synthesis`. Raises :class:`HinfError` (a ValueError) with one line
    saying why when no controller exists.

    Examples
    --------
    Robust stabilisation of G = 1/(s - 1) against additive uncertainty: z = u, y = G u + w, so the
    closed loop is K S, whose smallest norm is 2 p / b = 2 (Glover 1986):

    >>> import control as ct
    >>> from pendcon_course.robust import hinfsyn
    >>> P = ct.ss([[1.0]], [[0.0, 1.0]], [[0.0], [1.0]], [[0.0, 1.0], [1.0, 0.0]])
    >>> K, gamma = hinfsyn(P, 1, 1)
    >>> 2.0 < gamma < 2.1
    True
    """
    r = hinf_synthesis(P, nmeas, ncon, **kw)
    return r.K, r.gamma
