"""A quick linear fit of the mechanics' base parameters (the diagnosis's ``parameters`` cause).

The Euler-Lagrange model of :mod:`pendcon_course.mechanics` (q = (psi, phi), delta = psi - phi) is
*linear in its base parameters* (:data:`pendcon_course.causes.BASE_NAMES`):

* psi: J2 psi'' + b (cos(delta) phi'' + sin(delta) phi'^2) + a2 sin(psi) + r_psi_c s(delta') + r_psi_v delta' = 0
* phi: J1 phi'' + b (cos(delta) psi'' - sin(delta) psi'^2) + a1 sin(phi) + r_phi_c s(phi') + r_phi_v phi'
  - r_psi_c s(delta') - r_psi_v delta' = k u_eff

with s(v) = tanh(v / V_EPS) the regularised sign and u_eff the input after the model's actuator chain
(PWM lag, gain). The angles are differentiated with a zero-phase Savitzky-Golay filter (the input gets
the same smoothing, so both sides of the equation see the same filter), the two equations are stacked
(weighted by their residual level, two passes) and solved by linear least squares: one global optimum,
no simulation. The torque constant k is the rig's: a gain error and all base parameters scaled by its
inverse are the same data (the ``gain`` cause, with one parameter, is preferred then).

Only open-loop records sampled slower than :data:`pendcon_course.identification.diagnosis.
FAST_SAMPLE_TIME`, starting at rest and without a D2 torque ``u2`` enter (the short kHz records carry no
mechanics; the psi equation above has no input). The rotor inertias behind gears are not fitted
(they stay the profile's; on the course's rig they are zero), and the encoder offsets are the
profile's. The 95 %
intervals are the least-squares covariance with the residual's own variance, inflated by its
integrated autocorrelation time (the filtered residual is not white).

:func:`with_base` turns base parameters back into physical ones (individual masses and lengths are not
identifiable: m1 and m2 are kept, the lengths and inertias about the centres of gravity follow).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, sosfiltfilt

from ..causes import BASE_NAMES
from ..mechanics import V_EPS
from ..parameters import G, PlantParameters

__all__ = ["base_parameters", "with_base", "MechanicsFit", "fit_mechanics", "mechanics_candidate",
           "OUTPUT_ERROR_NAMES", "LP_CUTOFF", "Z95"]

LP_CUTOFF = 100.0
"""[rad/s] cut-off of the zero-phase low-pass before differentiation: above the pendulum's motion in
the slow records (swings of a few rad/s, sines up to some 50 rad/s), far below the quantisation noise."""
LP_ORDER = 4
EDGE_S = 0.05
"""[s] left out at each end of a record (the filter's start-up)."""
Z95 = 1.959964
"""Two-sided 95 % normal quantile."""


def base_parameters(p: PlantParameters, config: str = "double") -> dict:
    """The base parameters of ``p`` (SI; names :data:`~pendcon_course.causes.BASE_NAMES`)."""
    return {"J1": p.J1(config), "J2": p.J2, "b": p.b, "a1": p.a1, "a2": p.a2, "r_phi_c": p.r_phi_c,
            "r_phi_v": p.r_phi_v, "r_psi_c": p.r_psi_c, "r_psi_v": p.r_psi_v}


def with_base(p: PlantParameters, base: dict, config: str = "double") -> PlantParameters:
    """``p`` changed so that its base parameters are ``base`` (any subset; PlantParameters field names
    are applied as they are). m1 and m2 are kept unless an inertia about a centre of gravity would turn
    negative (then the mass is raised until it is 10 % of the inertia about the joint).
    Raises ValueError when no physical set has these base parameters (e.g. a1 too small for m2 L)."""
    fields = {k: v for k, v in base.items() if k not in BASE_NAMES}
    if fields:
        p = p.with_(**fields)
    if not any(k in BASE_NAMES for k in base):
        return p
    b0 = base_parameters(p, config)
    bb = {k: float(base.get(k, b0[k])) for k in BASE_NAMES}
    if not all(bb[k] > 0 for k in ("J1", "J2", "b", "a1", "a2")):
        raise ValueError(f"base parameters must be positive: {bb}")
    m2l2 = bb["a2"] / G
    m2 = max(p.m2, 1.0 / 0.9 * m2l2 ** 2 / bb["J2"])
    l2 = m2l2 / m2
    L = bb["b"] / m2l2
    J2S = bb["J2"] - m2 * l2 ** 2
    m1l1 = bb["a1"] / G - m2 * L
    extra = p.J1(config) - (p.J1S + p.m1 * p.l1 ** 2 + p.m2 * p.L ** 2)   # the bar, if fitted
    rest = bb["J1"] - extra - m2 * L ** 2
    if m1l1 <= 0 or rest <= 0:
        raise ValueError(f"no physical link 1 has J1 = {bb['J1']:.4g} kg m^2, a1 = {bb['a1']:.4g} N m "
                         f"with m2 L = {m2 * L:.4g} kg m")
    m1 = max(p.m1, 1.0 / 0.9 * m1l1 ** 2 / rest)
    l1 = m1l1 / m1
    J1S = rest - m1 * l1 ** 2
    return p.with_(m1=m1, l1=l1, J1S=J1S, L=L, m2=m2, l2=l2, J2S=J2S,
                   **{k: max(bb[k], 0.0) for k in ("r_phi_c", "r_phi_v", "r_psi_c", "r_psi_v")})


@dataclass
class MechanicsFit:
    """Base parameters fitted by :func:`fit_mechanics`: ``values`` and ``intervals`` (95 %), the
    ``nominal`` ones, and how many rows entered (``n_rows``; 0: nothing to fit on)."""

    values: dict
    intervals: dict
    nominal: dict
    n_rows: int

    def changed(self) -> dict:
        """The base parameters whose 95 % interval excludes the nominal value (the ``parameters``
        cause's CONTRACT ``parameters``)."""
        return {k: v for k, v in self.values.items()
                if not (self.intervals[k][0] <= self.nominal[k] <= self.intervals[k][1])}


def _actuated(u, dt, plant):
    """u after the model's linear actuator chain at the sample instants (PWM lag exact under ZOH,
    gain), clipped at the limit first [V]."""
    a = plant.actuator
    u = np.asarray(u, float)
    if a.u_max is not None:
        u = np.clip(u, -a.u_max, a.u_max)
    out = np.empty_like(u)
    if a.T_pwm > 0:
        e = np.exp(-dt / a.T_pwm)
        x = 0.0
        for i, ui in enumerate(u):       # value at t_i: the previous sample's input held over dt
            out[i] = x
            x = e * x + (1 - e) * ui
    else:
        out[:] = np.concatenate([[0.0], u[:-1]])
    return out * a.gain


def _rows(rec, n, plant):
    """Regressor rows (2 per sample: psi then phi equation), right-hand sides, for ``rec[:n]``.

    Angles and torque pass the same zero-phase low-pass (:func:`_lowpass`), then the angles are
    differentiated by central differences: the linear terms of the equation see exactly the filtered
    equation, and the encoder quantisation is removed before it is differentiated twice."""
    dt = rec.sample_time
    edge = int(round(EDGE_S / dt))
    if n < 4 * edge:
        return None
    pp = plant.params          # true angles: the encoder offsets taken off (measured = true + offset)
    phi_true = np.asarray(rec.phi[:n], float) - getattr(pp, "offset_phi", 0.0)
    psi_true = phi_true + np.asarray(rec.delta[:n], float) - getattr(pp, "offset_delta", 0.0)
    phi, psi = _lowpass(phi_true, dt), _lowpass(psi_true, dt)
    f1, s1 = np.gradient(phi, dt), np.gradient(psi, dt)
    f2, s2 = np.gradient(f1, dt), np.gradient(s1, dt)
    uf = _lowpass(_actuated(rec.u[:n], dt, plant), dt)
    cut = slice(edge, n - edge)
    cd, sn = np.cos(psi - phi), np.sin(psi - phi)
    sg = np.tanh((s1 - f1) / V_EPS)
    z = np.zeros(n)
    # columns: J1, J2, b, a1, a2, r_phi_c, r_phi_v, r_psi_c, r_psi_v
    eq_psi = np.column_stack([z, s2, cd * f2 + sn * f1 ** 2, z, np.sin(psi), z, z, sg, s1 - f1])
    eq_phi = np.column_stack([f2, z, cd * s2 - sn * s1 ** 2, np.sin(phi), z,
                              np.tanh(f1 / V_EPS), f1, -sg, -(s1 - f1)])
    k = plant.params.k
    return eq_psi[cut], np.zeros(n)[cut], eq_phi[cut], (k * uf)[cut]


def _lowpass(x, dt):
    """Zero-phase Butterworth low-pass (order :data:`LP_ORDER` each way, cut-off :data:`LP_CUTOFF`)."""
    wn = min(0.9, LP_CUTOFF * dt / np.pi)
    sos = butter(LP_ORDER, wn, output="sos")
    return sosfiltfilt(sos, x)


def _tau_int(e, maxlag=200):
    """Integrated autocorrelation time of ``e`` (1 for white noise): 1 + 2 sum rho_k up to the first
    non-positive rho."""
    e = np.asarray(e) - np.mean(e)
    n = e.size
    if n < 10 or not np.any(e):
        return 1.0
    f = np.fft.rfft(e, 2 * n)
    r = np.fft.irfft(f * np.conj(f))[:min(maxlag, n - 1) + 1]
    r = r / r[0]
    tau = 1.0
    for rho in r[1:]:
        if rho <= 0:
            break
        tau += 2 * rho
    return float(tau)


def _solve(X, y):
    """Least squares with columns scaled to unit norm; returns (theta, covariance) with the residual's
    variance inflated by its integrated autocorrelation time."""
    cn = np.maximum(np.linalg.norm(X, axis=0), 1e-300)
    th, *_ = np.linalg.lstsq(X / cn, y, rcond=None)
    e = y - (X / cn) @ th
    s2 = float(e @ e) / max(e.size - X.shape[1], 1)
    half = e.size // 2
    tau = max(_tau_int(e[:half]), _tau_int(e[half:]))
    cov = s2 * tau * np.linalg.pinv((X / cn).T @ (X / cn))
    return th / cn, cov / np.outer(cn, cn)


def fit_mechanics(records: list, n_fit: list, plant) -> MechanicsFit:
    """Fit the base parameters to the fit segments ``records[i][:n_fit[i]]`` (records at rest at
    their start), starting from ``plant``'s.

    Two stages, because the psi equation has no input: (1) the psi equation divided by b gives the
    ratios J2/b, a2/b, r_psi_c/b, r_psi_v/b (regress the coupling term on the others); (2) the phi
    equation with those ratios is linear in J1, b, a1, r_phi_c, r_phi_v (its right-hand side is the
    known torque). The intervals of stage 2 are exact least-squares ones; the ratios' uncertainty is
    carried into J2, a2, r_psi_* to first order.
    """
    nominal = base_parameters(plant.params, plant.config)
    parts = [r for r in (_rows(rec, n, plant) for rec, n in zip(records, n_fit)) if r is not None]
    if not parts:
        return MechanicsFit(dict(nominal), {k: (0.0, np.inf) for k in nominal}, nominal, 0)
    P = np.vstack([p[0] for p in parts])          # psi rows (columns BASE_NAMES)
    F = np.vstack([p[2] for p in parts])          # phi rows
    tq = np.concatenate([p[3] for p in parts])    # torque k u_eff [N m]
    # stage 1: -coupling = rho_J2 psi'' + rho_a2 sin(psi) + rho_c s(delta') + rho_v delta'
    i_psi = [1, 4, 7, 8]
    rho, cov_rho = _solve(P[:, i_psi], -P[:, 2])
    # stage 2: phi equation, the r_psi terms carried by b through the ratios
    coup = F[:, 2] + F[:, 7] * rho[2] + F[:, 8] * rho[3]
    X2 = np.column_stack([F[:, 0], coup, F[:, 3], F[:, 5], F[:, 6]])
    th, cov = _solve(X2, tq)
    J1, b, a1, rpc, rpv = th
    vals = {"J1": J1, "J2": rho[0] * b, "b": b, "a1": a1, "a2": rho[1] * b, "r_phi_c": rpc,
            "r_phi_v": rpv, "r_psi_c": rho[2] * b, "r_psi_v": rho[3] * b}
    sd = {"J1": np.sqrt(cov[0, 0]), "b": np.sqrt(cov[1, 1]), "a1": np.sqrt(cov[2, 2]),
          "r_phi_c": np.sqrt(cov[3, 3]), "r_phi_v": np.sqrt(cov[4, 4])}
    for name, j in (("J2", 0), ("a2", 1), ("r_psi_c", 2), ("r_psi_v", 3)):
        # product rule: var(rho b) = b^2 var(rho) + rho^2 var(b)
        sd[name] = np.sqrt(b ** 2 * cov_rho[j, j] + rho[j] ** 2 * cov[1, 1])
    out = {k: float(vals[k]) for k in BASE_NAMES}
    iv = {k: (float(out[k] - Z95 * sd[k]), float(out[k] + Z95 * sd[k])) for k in BASE_NAMES}
    return MechanicsFit(out, iv, nominal, int(P.shape[0] + F.shape[0]))


OUTPUT_ERROR_NAMES = BASE_NAMES
"""The base parameters the ``parameters`` cause refines by output error: all of them (the friction of
joint 2 sets how fast the upper link's swing decays: a long step shows it)."""
SEARCH_FACTOR = 5.0
"""The output-error search spans the rig's value / 5 to x 5 for every base parameter."""


def mechanics_candidate(plant):
    """The ``parameters`` cause with search bounds around ``plant``'s base parameters (log
    coordinates, :data:`SEARCH_FACTOR` either way) over :data:`OUTPUT_ERROR_NAMES`."""
    from dataclasses import replace

    from ..causes import CAUSES, Param
    c = CAUSES["parameters"]
    nom = base_parameters(plant.params, plant.config)
    units = {q.name: q.unit for q in c.params}
    params = tuple(Param(n, units[n], max(nom[n], 1e-7) / SEARCH_FACTOR,
                         max(nom[n], 1e-7) * SEARCH_FACTOR, True) for n in OUTPUT_ERROR_NAMES)
    return replace(c, params=params, diff_step=2e-3)
