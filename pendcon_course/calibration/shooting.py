"""Output-error refinement by multiple shooting: short open-loop simulations, each from its own start.

A long open-loop replay of a double pendulum diverges chaotically, so the records are cut into
segments of :data:`.records.SEGMENT_S` seconds; each training segment gets its own initial state
(phi, phi', psi, psi'), fitted together with the mechanical base parameters and the encoder offsets
(the segments' starts are free: "multiple shooting" without continuity constraints, which the data
then enforce). The residual is what the encoders read minus what the model predicts, in units of
the residual's own standard deviation per channel.

Levenberg-Marquardt on this block-structured problem: the Jacobian (finite differences; the segments
are independent, so 4 extra runs give every segment's initial-state columns at once) is reduced to
the global parameters by a Schur complement per segment.

The inputs' timing relative to the encoder samples is a nuisance parameter per record, ``tau`` [s],
fitted with the rest: a rig's loop reads its encoders and applies its command at slightly different instants,
and ``import`` holds each input from the first grid instant after it was logged, up to a sample late.
Leaving it out biases the inertias by more than their intervals on a jittered log.

Covariance: a cluster-robust ("sandwich") estimate with the segments as clusters, after profiling
out each segment's initial state, so residuals correlated within a segment (quantisation, small model
errors) do not make the intervals too narrow; see :func:`covariance`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import CalibrationError
from .differentiate import smooth_derivatives
from .records import actuator_samples, segments
from .segment_sim import N_TH, simulate_segments, substeps_for

__all__ = ["Segments", "build_segments", "initial_states", "refine", "Refinement", "covariance",
           "fit_initial_states", "predict", "prediction_cost"]


@dataclass
class Segments:
    """Segments of several records, with the records' inputs concatenated (global sample index)."""

    starts: np.ndarray      # global index of each segment's first sample
    n_samp: np.ndarray      # samples per segment
    ts: np.ndarray          # [s] sample time per segment
    tpwm: np.ndarray        # [s] PWM time constant per segment (0: none)
    sub: np.ndarray         # RK4 steps per sample
    rec: np.ndarray         # index of the record of each segment
    u_sat: np.ndarray       # per global sample: the input after the limit [V or N m]
    ue0: np.ndarray         # the actuator output at each sample instant (timing 0)
    u2: np.ndarray          # [N m]
    y: np.ndarray           # (n_seg, n_max, 2) measured phi, delta [rad]
    mask: np.ndarray        # (n_seg, n_max) valid samples
    x0_guess: np.ndarray    # (n_seg, 4) initial state from the smoothed measurement, offsets removed
    bounds: tuple = ()      # (first sample, end, sample time, PWM time constant) of each record

    def inputs(self, tau):
        """(u_sat, u_eff at the sample instants, u2) with each record's inputs ``tau[r]`` [s] late
        (early when negative) relative to its encoder samples, |tau| < one sample: each sample's value
        is the mean of the shifted zero-order-hold signal over it. Cached per ``tau``."""
        key = tuple(float(x) for x in np.atleast_1d(tau))
        cache = self.__dict__.setdefault("_cache", {})
        if key not in cache:
            if len(cache) > 8:
                cache.clear()
            if not any(key) or not self.bounds:
                cache[key] = (self.u_sat, self.ue0, self.u2)
            else:
                us, ue, w2 = self.u_sat.copy(), self.ue0.copy(), self.u2.copy()
                for (a, b, ts, T), tr in zip(self.bounds, np.broadcast_to(key, (len(self.bounds),))):
                    f = tr / ts
                    for arr, src in ((us, self.u_sat), (w2, self.u2)):
                        if f > 0:     # late: part of each sample still holds the previous value
                            arr[a + 1:b] = src[a + 1:b] - f * (src[a + 1:b] - src[a:b - 1])
                        else:         # early: part of each sample already holds the next value
                            arr[a:b - 1] = src[a:b - 1] - f * (src[a + 1:b] - src[a:b - 1])
                    ue[a:b] = actuator_samples(us[a:b], ts, T, None)[1]
                cache[key] = (us, ue, w2)
        return cache[key]

    def subset(self, which) -> "Segments":
        """The segments selected by a boolean mask or index array."""
        f = {k: getattr(self, k) for k in ("starts", "n_samp", "ts", "tpwm", "sub", "rec", "y", "mask",
                                          "x0_guess")}
        return Segments(**{k: v[which] for k, v in f.items()}, u_sat=self.u_sat, ue0=self.ue0,
                        u2=self.u2, bounds=self.bounds)


def build_segments(records, held_out: bool, offsets=(0.0, 0.0)) -> Segments:
    """The training (``held_out=False``) or held-out segments of all records."""
    st, ns, tss, tp, sb, ri, ys, x0s, bounds = [], [], [], [], [], [], [], [], []
    base = 0
    for r, rec in enumerate(records):
        bounds.append((base, base + len(rec), rec.sample_time, rec.T_pwm))
        starts, n, held = segments(rec)
        sel = starts[held] if held_out else starts[~held]
        x0 = initial_states(rec, sel, offsets)
        for s, x in zip(sel, x0):
            st.append(base + s)
            ns.append(n)
            tss.append(rec.sample_time)
            tp.append(rec.T_pwm)
            sb.append(substeps_for(rec.sample_time))
            ri.append(r)
            ys.append(np.column_stack([rec.phi_m[s:s + n], rec.delta_m[s:s + n]]))
            x0s.append(x)
        base += len(rec)
    n_max = max(ns) if ns else 1
    y = np.zeros((len(ys), n_max, 2))
    mask = np.zeros((len(ys), n_max), bool)
    for i, yi in enumerate(ys):
        y[i, :len(yi)] = yi
        mask[i, :len(yi)] = True
    cat = lambda name: np.concatenate([getattr(rec, name) for rec in records])  # noqa: E731
    return Segments(np.array(st, dtype=np.int64), np.array(ns, dtype=np.int64), np.array(tss),
                    np.array(tp), np.array(sb, dtype=np.int64), np.array(ri, dtype=np.int64),
                    cat("u_sat"), cat("u_eff0"), cat("u2"), y, mask, np.array(x0s).reshape(-1, 4),
                    tuple(bounds))


def initial_states(rec, starts, offsets) -> np.ndarray:
    """(phi, phi', psi, psi') at sample indices ``starts`` from the zero-phase local polynomial of
    :mod:`.differentiate` (the same estimate as a ``# start: measured`` record's), offsets removed."""
    o1, o2 = offsets
    phi, phid, _ = smooth_derivatives(rec.phi_m - o1, rec.sample_time)
    psi, psid, _ = smooth_derivatives(rec.phi_m + rec.delta_m - o1 - o2, rec.sample_time)
    s = np.asarray(starts, dtype=int)
    return np.column_stack([phi[s], phid[s], psi[s], psid[s]])


def predict(th, offsets, x0, seg: Segments, tau=0.0) -> np.ndarray:
    """Predicted encoder readings (n_seg, n_max, 2) [rad] with the inputs ``tau`` [s] late (one
    number, or one per record)."""
    y = simulate_segments(th, x0, seg, *seg.inputs(tau))
    y[..., 0] += offsets[0]
    y[..., 1] += offsets[1]
    return y


def prediction_cost(th, offsets, seg: Segments, res_floor: float) -> float:
    """How well ``th``, ``offsets`` predict the segments from their filter-estimated starts: the sum over
    the two channels of log(RMS error [rad]) (each RMS at least ``res_floor``), i.e. the Gaussian
    likelihood with one unknown variance per channel, up to constants; ``inf`` when a simulation
    diverges (non-positive mass matrix, NaN). Lower is better; compares refinement starts."""
    with np.errstate(all="ignore"):
        e = seg.y - predict(th, offsets, seg.x0_guess, seg)
        rms = [np.sqrt(np.mean(e[..., a][seg.mask] ** 2)) for a in range(2)]
    if not all(np.isfinite(rms)):
        return float("inf")
    return float(sum(np.log(max(r, res_floor)) for r in rms))


@dataclass
class Refinement:
    """Result of :func:`refine`: ``theta`` (the N_TH mechanical base parameters), ``offsets``,
    ``tau`` the inputs' timing per record [s], ``x0`` per segment, ``sigma`` per channel [rad], ``cov`` over
    (free mechanical, offsets, tau),
    ``free`` (indices into theta), ``iterations``, ``cost`` (sum of squared weighted residuals)."""

    theta: np.ndarray
    offsets: tuple
    tau: np.ndarray
    x0: np.ndarray
    sigma: np.ndarray
    cov: np.ndarray
    free: tuple
    iterations: int
    cost: float
    n_segments: int
    n_residuals: int


def _residuals(p_full, x0, seg, sigma):
    th, off, tau = p_full[:N_TH], p_full[N_TH:N_TH + 2], p_full[N_TH + 2:]
    e = (seg.y - predict(th, off, x0, seg, tau)) / sigma
    e[~seg.mask] = 0.0
    return e


def _jacobian(p_full, x0, seg, sigma, free, scale, e0):
    """Columns of d(residual)/d(scaled global parameter) and d(residual)/d(x0 of its segment)."""
    n_seg, n_max = seg.y.shape[:2]
    Jg = np.zeros((n_seg, n_max, 2, len(free)))
    for c, i in enumerate(free):
        h = 1e-6 * scale[i]
        p = p_full.copy()
        p[i] += h
        Jg[..., c] = (_residuals(p, x0, seg, sigma) - e0) / 1e-6
    Jl = np.zeros((n_seg, n_max, 2, 4))
    xs = np.maximum(np.abs(x0).max(axis=0), 1.0)
    for c in range(4):
        h = 1e-7 * xs[c]
        x = x0.copy()
        x[:, c] += h
        Jl[..., c] = (_residuals(p_full, x, seg, sigma) - e0) / h
    m = seg.mask[..., None, None]
    return (Jg * m).reshape(n_seg, 2 * n_max, len(free)), (Jl * m).reshape(n_seg, 2 * n_max, 4)


def _reduced(Jg, Jl, e, lam=0.0):
    """Schur complement: reduced normal matrix and gradient of the global parameters."""
    A = np.einsum("snj,snk->sjk", Jl, Jl)
    A = A + lam * np.einsum("sjj->sj", A)[:, :, None] * np.eye(4)
    B = np.einsum("snj,snk->sjk", Jl, Jg)
    gl = np.einsum("snj,sn->sj", Jl, e)
    Ainv = np.linalg.inv(A + 1e-300 * np.eye(4))
    H = np.einsum("snj,snk->jk", Jg, Jg) - np.einsum("sjk,sjl,slm->km", B, Ainv, B)
    g = np.einsum("snj,sn->j", Jg, e) - np.einsum("sjk,sjl,sl->k", B, Ainv, gl)
    return H, g, Ainv, B, gl


def covariance(Jg, Jl, e, n_free):
    """Cluster-robust covariance of the scaled global parameters (clusters = segments).

    Each segment's initial state is profiled out: ``Jt_s = Jg_s - Jl_s (Jl_s' Jl_s)^-1 Jl_s' Jg_s``;
    bread ``H = sum Jt_s' Jt_s``, meat ``sum (Jt_s' e_s)(Jt_s' e_s)' / (1 - h_s)^2`` with h_s =
    trace(Jt_s H^-1 Jt_s') the segment's leverage (the jackknife-like "CR3" correction: a segment that
    pulls the fit towards itself hides its own residual; with tens of segments and some 15 global
    parameters the plain sandwich is too narrow); ``cov = H^-1 meat H^-1``.
    """
    A = np.einsum("snj,snk->sjk", Jl, Jl)
    B = np.einsum("snj,snk->sjk", Jl, Jg)
    X = np.linalg.solve(A + 1e-12 * np.eye(4), B)
    Jt = Jg - np.einsum("snj,sjk->snk", Jl, X)
    H = np.einsum("snj,snk->jk", Jt, Jt)
    Hinv = np.linalg.pinv(H)
    score = np.einsum("snj,sn->sj", Jt, e)
    lev = np.einsum("snj,jk,snk->s", Jt, Hinv, Jt)          # each segment's share of the leverage
    score = score / np.clip(1.0 - lev, 0.05, None)[:, None]
    meat = score.T @ score
    return Hinv @ meat @ Hinv, Hinv


def fit_initial_states(th, offsets, seg: Segments, tau=0.0, iterations: int = 4) -> np.ndarray:
    """Each segment's initial state fitted to its own samples with the parameters held (Gauss-Newton
    per segment, starting from the filter's estimate): how the held-out segments are judged."""
    tau = np.broadcast_to(np.asarray(tau, dtype=float), (max(len(seg.bounds), 1),))
    p = np.concatenate([np.asarray(th, dtype=float), np.asarray(offsets, dtype=float), tau])
    x0 = seg.x0_guess.copy()
    sigma = np.ones(2)
    for _ in range(iterations):
        e = _residuals(p, x0, seg, sigma)
        _, Jl = _jacobian(p, x0, seg, sigma, (), np.ones_like(p), e)
        A = np.einsum("snj,snk->sjk", Jl, Jl) + 1e-12 * np.eye(4)
        g = np.einsum("snj,sn->sj", Jl, e.reshape(e.shape[0], -1))
        dx = -np.linalg.solve(A, g[..., None])[..., 0]
        x_new = x0 + dx
        better = (np.sum(_residuals(p, x_new, seg, sigma) ** 2, axis=(1, 2))
                  < np.sum(e ** 2, axis=(1, 2)))
        x0 = np.where(better[:, None], x_new, x0)
    return x0


def refine(theta0, offsets0, seg: Segments, free, res_floor: float, max_iter: int = 30,
           tol: float = 1e-8) -> Refinement:
    """Levenberg-Marquardt on the training segments from the linear fit's estimate.

    ``free``: indices of the mechanical base parameters fitted (the others stay at ``theta0``);
    both offsets are always fitted. ``res_floor`` [rad]: the smallest residual standard deviation
    assumed (the encoder's quantisation, resolution / sqrt(12)).
    """
    n_rec = len(seg.bounds)
    p = np.concatenate([np.asarray(theta0, dtype=float), np.asarray(offsets0, dtype=float), np.zeros(n_rec)])
    gfree = tuple(free) + tuple(range(N_TH, N_TH + 2 + n_rec))
    ref = np.abs(p).copy()
    ref[N_TH:N_TH + 2] = 1e-3
    ref[N_TH + 2:] = [0.1 * b[2] for b in seg.bounds]
    scale = np.where(ref > 0, ref, 1e-4)
    for i in range(6, 10):  # friction coefficients can be tiny: scale by the inertia's size
        scale[i] = max(scale[i], 1e-3 * abs(p[0]))
    x0 = seg.x0_guess.copy()
    sigma = np.array([1.0, 1.0])
    with np.errstate(all="ignore"):   # a diverging start (NaN, overflow) is refused just below
        e = _residuals(p, x0, seg, sigma)
        for axis in range(2):  # initial weights from the starting parameters' prediction
            sigma[axis] = max(np.sqrt(np.mean(e[..., axis][seg.mask] ** 2)), res_floor)
        e = _residuals(p, x0, seg, sigma)
        cost = float(np.sum(e ** 2))
    if not np.isfinite(cost):
        raise CalibrationError("the starting parameters make the short simulations of the records diverge "
                               "(a non-positive inertia or gravity term): START is too far from this rig")
    lam, it = 1e-3, 0
    for it in range(1, max_iter + 1):
        Jg, Jl = _jacobian(p, x0, seg, sigma, gfree, scale, e)
        ef = e.reshape(e.shape[0], -1)
        improved = False
        for _try in range(12):
            H, g, Ainv, B, gl = _reduced(Jg, Jl, ef, lam)
            Hd = H + lam * np.diag(np.diag(H))
            dz = np.linalg.solve(Hd, -g)
            dx = -np.einsum("sjk,sk->sj", Ainv, gl + np.einsum("sjk,k->sj", B, dz))
            p_new = p.copy()
            p_new[list(gfree)] += dz * scale[list(gfree)]
            x_new = x0 + dx
            e_new = _residuals(p_new, x_new, seg, sigma)
            c_new = float(np.sum(e_new ** 2))
            if np.isfinite(c_new) and c_new < cost:
                rel = (cost - c_new) / cost
                p, x0, e, cost = p_new, x_new, e_new, c_new
                lam = max(lam / 3.0, 1e-9)
                improved = True
                break
            lam *= 8.0
        if not improved or rel < tol:
            break
        if it % 3 == 0:  # re-estimate the channel weights as the fit improves
            raw = e * sigma
            for axis in range(2):
                sigma[axis] = max(np.sqrt(np.mean(raw[..., axis][seg.mask] ** 2)), res_floor)
            e = _residuals(p, x0, seg, sigma)
            cost = float(np.sum(e ** 2))
    raw = e * sigma
    for axis in range(2):
        sigma[axis] = max(np.sqrt(np.mean(raw[..., axis][seg.mask] ** 2)), res_floor)
    e = _residuals(p, x0, seg, sigma)
    Jg, Jl = _jacobian(p, x0, seg, sigma, gfree, scale, e)
    if not (np.all(np.isfinite(Jg)) and np.all(np.isfinite(Jl))):
        raise CalibrationError("the fitted parameters sit where the short simulations diverge (a mass "
                               "matrix near singular): the records do not determine the mechanics")
    cov_s, _ = covariance(Jg, Jl, e.reshape(e.shape[0], -1), len(gfree))
    sc = scale[list(gfree)]
    cov = cov_s * np.outer(sc, sc)
    return Refinement(p[:N_TH], (float(p[N_TH]), float(p[N_TH + 1])), p[N_TH + 2:].copy(), x0, sigma.copy(), cov,
                      tuple(free), it, float(np.sum(e ** 2)), int(seg.starts.size),
                      int(seg.mask.sum() * 2))
