"""One evaluation for every controller of the course: the closed-loop facts of ``summary.json``.

Every controller K is u = K y with y = (delta, phi - pi) [rad], u [V] (CONTRACT), a python-control
StateSpace with 2 inputs and 1 output. The loop is closed with *positive* feedback u = K y + d
(d: input disturbance [V]). The loop transfer function broken at the plant input is therefore
``L_i(s) = -K(s) G(s)`` (scalar), with sensitivity ``S_i = 1 / (1 + L_i)`` and complementary
sensitivity ``T_i = L_i / (1 + L_i)``.

The plants a controller designed for ``config`` meets (:func:`evaluation_plants`):

* ``nominal``   Euler-Lagrange mechanics with PWM lag and the voltage limit (:meth:`Plant.nominal`),
* ``extended``  plus the IdHFDyn H(s) as identified from ``data/`` (:func:`identified_resonance`),
* ``allpass``   plus the paper's all-pass G_el with T_A = 4 ms (Sect. IV),
* ``spring``    the ``spring`` configuration (bar with the mass on its spring) with the extended
                actuator: the plant Sect. V's controllers really meet.

Linear facts come from closed-loop eigenvalues (the limit left out, frictionless mechanics). The
disturbance fact is a nonlinear run (:func:`disturbance_response`): the extended plant, friction and the
+-10 V limit, at rest at up-up, d = 6 V from t = 0 on, sampled at 1 ms, noise-free.

Definitions (stated once, used for every controller):

* *survives*: |phi - pi| stays below :data:`FALL_ANGLE` = 1 rad for the whole run (t_final = 10 s);
* *settling time*: the last instant at which |phi - pi| is above :data:`SETTLE_BAND` = 0.05 rad
  (about 3 degrees; wider than the permanent oscillations that Coulomb friction and the integrator
  cause, 0.02-0.04 rad with the course's controllers, so it measures the return to upright, not the
  friction limit cycle); ``None`` if it is still outside the band in the last second of the run or
  the pendulum fell;
* *peak |u|*: the largest commanded amplifier input (controller output plus d, before the limit) [V];
* *T_i roll-off* [dB/decade]: the least-squares slope of 20 log10 |T_i(j omega)| against
  log10 omega over :data:`ROLLOFF_BAND` = 1000..10000 rad/s (the decade holding the IdHFDyn at
  2600 rad/s), with T_i on the design plant (mechanics alone), 41 log-spaced points;
* *Nyquist criterion* (paper Sect. III): the curve L_i(j omega) avoids the circle of radius 1 around
  -1 iff the minimum distance min |1 + L_i(j omega)| = 1 / ||S_i||_inf is >= 1;
* *spring-pole damping*: the closed loop on the spring plant has two poles more than on the bar
  plant; the spring poles are the pair left over when the bar loop's poles are matched one to one to
  the nearest spring-loop poles (Hungarian assignment); damping = -Re(s) / |s|.
"""
from __future__ import annotations

from functools import lru_cache

import control as ct
import numpy as np
from scipy.optimize import linear_sum_assignment, minimize_scalar

from .extension import identified_resonance
from .parameters import NOMINAL, PlantParameters
from .plant import Plant
from .simulate import SimResult, simulate

__all__ = ["evaluation_plants", "lti", "closed_loop_matrix", "closed_loop", "closed_loop_poles",
           "is_stable", "loop_response", "nyquist_distance", "sensitivity_peak", "stability_margins",
           "disturbance_response", "settling_time", "ti_rolloff", "spring_poles", "controller_facts",
           "FALL_ANGLE", "SETTLE_BAND", "ROLLOFF_BAND", "T_FINAL", "STABILITY_TOL"]

FALL_ANGLE = 1.0
"""|phi - pi| [rad] beyond which the pendulum counts as fallen (the reference rig's abort angle)."""
SETTLE_BAND = 0.05
"""Band [rad] on |phi - pi| for the settling time."""
ROLLOFF_BAND = (1.0e3, 1.0e4)
"""Frequency band [rad/s] over which the T_i roll-off is measured."""
T_FINAL = 10.0
"""Length [s] of the disturbance run."""
STABILITY_TOL = 1e-6
"""A closed loop is stable when every eigenvalue has Re < -STABILITY_TOL [1/s]."""
T_A_PAPER = NOMINAL.T_A


def evaluation_plants(config: str = "double", params: PlantParameters = NOMINAL) -> dict:
    """The four plants of the facts: ``nominal``, ``extended``, ``allpass`` and ``spring``."""
    if config not in ("double", "bar"):
        raise ValueError(f"unknown design config {config!r}: use 'double' or 'bar'")
    res, _ = identified_resonance()
    ext = Plant.extended(config, params, res)
    return {"nominal": Plant.nominal(config, params), "extended": ext,
            "allpass": ext.with_(allpass=params.T_A),
            "spring": Plant.extended("spring", params, res)}


@lru_cache(maxsize=64)
def _linear(plant: Plant) -> ct.StateSpace:
    return plant.linear("up-up")


def lti(plant) -> ct.StateSpace:
    """The linear plant u -> (delta, phi) of a :class:`Plant` (at up-up) or a StateSpace as given.

    Plants are frozen dataclasses, so their linearisation is cached (the evaluation of ~10
    controllers and the slider callbacks reuse it)."""
    if isinstance(plant, Plant):
        return _linear(plant)
    if isinstance(plant, ct.StateSpace):
        if plant.ninputs != 1 or plant.noutputs != 2:
            raise ValueError(f"plant must map u to (delta, phi): got {plant.ninputs} inputs, "
                             f"{plant.noutputs} outputs")
        return plant
    raise ValueError(f"plant must be a pendcon_course.plant.Plant or a control.StateSpace, "
                     f"got {type(plant).__name__}")


def _check_K(K) -> ct.StateSpace:
    if not isinstance(K, ct.StateSpace):
        try:
            K = ct.ss(K)
        except Exception:  # noqa: BLE001
            raise ValueError(f"K must be a control.StateSpace, got {type(K).__name__}") from None
    if K.ninputs != 2 or K.noutputs != 1:
        raise ValueError(f"K must map (delta, phi) to u: got {K.ninputs} inputs, {K.noutputs} outputs")
    if not K.isctime():
        raise ValueError("K must be continuous-time (dt = 0)")
    return K


def closed_loop_matrix(K, plant):
    """(A, B_d, C) of the loop u = K y + d: states (plant, controller), input d [V], outputs (delta, phi, u)."""
    K = _check_K(K)
    G = lti(plant)
    Ap, Bp, Cp, Dp = (np.asarray(M, float) for M in (G.A, G.B, G.C, G.D))
    Ak, Bk, Ck, Dk = (np.asarray(M, float) for M in (K.A, K.B, K.C, K.D))
    Ak = Ak.reshape(K.nstates, K.nstates)
    Bk, Ck = Bk.reshape(K.nstates, 2), Ck.reshape(1, K.nstates)
    # u = Dk (Cp x + Dp u) + Ck xk + d  ->  u = E (Dk Cp x + Ck xk + d),  E = (1 - Dk Dp)^-1
    e = 1.0 - float((Dk @ Dp).item())
    if abs(e) < 1e-12:
        raise ValueError("the loop is algebraically singular (1 - D_K D_G = 0)")
    E = 1.0 / e
    Cu = E * np.hstack([Dk @ Cp, Ck])              # u as a function of the loop state (for d = 0)
    Du = np.array([[E]])
    Cy = np.hstack([Cp, np.zeros((2, K.nstates))]) + Dp @ Cu
    Dy = Dp @ Du
    A = np.block([[Ap, np.zeros((G.nstates, K.nstates))], [Bk @ Cp, Ak]]) + \
        np.vstack([Bp, Bk @ Dp]) @ Cu
    B = np.vstack([Bp, Bk @ Dp]) @ Du
    C = np.vstack([Cy, Cu])
    D = np.vstack([Dy, Du])
    return A, B, C, D


def closed_loop(K, plant) -> ct.StateSpace:
    """The closed loop as a StateSpace: input ``d`` [V], outputs ``delta``, ``phi`` [rad], ``u`` [V]."""
    A, B, C, D = closed_loop_matrix(K, plant)
    return ct.ss(A, B, C, D, inputs=["d"], outputs=["delta", "phi", "u"], name="closed_loop")


def closed_loop_poles(K, plant) -> np.ndarray:
    """Eigenvalues [rad/s] of the linearised closed loop at up-up (the voltage limit left out)."""
    return np.linalg.eigvals(closed_loop_matrix(K, plant)[0])


def is_stable(K, plant, tol: float = STABILITY_TOL) -> bool:
    """True when every closed-loop eigenvalue has Re < -tol."""
    return bool(np.max(closed_loop_poles(K, plant).real) < -tol)


def _freq(sys, w):
    """Frequency response (n_w, n_out, n_in) of a StateSpace at omega = w [rad/s]."""
    A, B, C, D = (np.asarray(M, complex) for M in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    s = 1j * np.asarray(w, float)
    if n == 0:
        return np.broadcast_to(D, (s.size,) + D.shape).copy()
    M = s[:, None, None] * np.eye(n)[None] - A[None]
    X = np.linalg.solve(M, np.broadcast_to(B, (s.size,) + B.shape))
    return C[None] @ X + D[None]


def loop_response(K, plant, omega) -> np.ndarray:
    """L_i(j omega) = -K(j omega) G(j omega) (scalar loop broken at the plant input), per omega."""
    K = _check_K(K)
    G = lti(plant)
    return -(_freq(K, omega) @ _freq(G, omega))[:, 0, 0]


def default_omega(n: int = 600) -> np.ndarray:
    """The frequency grid [rad/s] of the course's Nyquist and roll-off evaluations: 0.01..1e5, log."""
    return np.logspace(-2, 5, n)


def nyquist_distance(K, plant, omega=None) -> tuple[float, float]:
    """(min_omega |1 + L_i(j omega)|, the omega [rad/s] where it occurs): the paper's Nyquist criterion.

    The curve avoids the unit circle around -1 iff the distance is >= 1. The minimum over the grid
    ``omega`` (default :func:`default_omega`) is refined by a bounded scalar search between the
    neighbouring grid points. For a stable loop it equals 1 / ||S_i||_inf.
    """
    w = default_omega() if omega is None else np.asarray(omega, float)
    d = np.abs(1.0 + loop_response(K, plant, w))
    i = int(np.argmin(d))
    best, wbest = float(d[i]), float(w[i])
    lo, hi = w[max(i - 1, 0)], w[min(i + 1, w.size - 1)]
    if hi > lo:
        f = lambda lw: float(np.abs(1.0 + loop_response(K, plant, [10.0 ** lw]))[0])  # noqa: E731
        r = minimize_scalar(f, bounds=(np.log10(lo), np.log10(hi)), method="bounded",
                            options={"xatol": 1e-6})
        if r.fun < best:
            best, wbest = float(r.fun), float(10.0 ** r.x)
    return best, wbest


def sensitivity_peak(K, plant) -> float:
    """||S_i||_inf of the closed loop by python-control's L-infinity norm (independent of the grid)."""
    A, B, C, D = closed_loop_matrix(K, plant)
    # S_i maps d to u_total = u: u = K y + d, so the "u" output of closed_loop is S_i d
    s = ct.ss(A, B, C[2:3], D[2:3], inputs=["d"], outputs=["u"], name="S_i")
    return float(ct.linfnorm(s)[0])


def stability_margins(K, plant) -> dict:
    """Gain margin [-], phase margin [deg], their crossover frequencies [rad/s] and the Nyquist distance.

    Margins of the loop L_i = -K G as python-control computes them (gain margin may be < 1 for a loop
    that needs a minimum gain, the plant being unstable). ``inf`` where there is no crossover.
    """
    K = _check_K(K)
    G = lti(plant)
    KG = ct.ss(K.A, K.B, K.C, K.D) * ct.ss(G.A, G.B, G.C, G.D)
    L = ct.ss(KG.A, KG.B, -KG.C, -KG.D, inputs=["u_in"], outputs=["u_back"], name="L_i")
    with np.errstate(all="ignore"):
        gm, pm, _, wg, wp, _ = ct.stability_margins(L)
    dist, wd = nyquist_distance(K, plant)
    return {"gain_margin": float(gm), "phase_margin_deg": float(pm), "omega_gain_crossover": float(wg),
            "omega_phase_crossover": float(wp), "nyquist_distance": dist, "omega_nyquist": wd}


def disturbance_response(K, plant=None, d: float = 6.0, t_final: float = T_FINAL,
                         sample_time: float = 1e-3, x0=None) -> SimResult:
    """The nonlinear run: the plant (default: extended, with limit and friction) at rest at up-up,
    the constant input disturbance ``d`` [V] from t = 0, the run stopped when |phi - pi| > FALL_ANGLE."""
    K = _check_K(K)
    plant = evaluation_plants()["extended"] if plant is None else plant
    if not isinstance(plant, Plant):
        raise ValueError("disturbance_response needs a pendcon_course.plant.Plant (it is nonlinear)")
    return simulate(plant, controller=K, t_final=t_final, sample_time=sample_time, disturbance=d,
                    equilibrium="up-up", x0=x0, abort_angle=FALL_ANGLE)


def settling_time(t, err, band: float = SETTLE_BAND, hold: float = 1.0):
    """The last time [s] |err| > band, or None if |err| leaves the band within ``hold`` s of the end."""
    t, err = np.asarray(t), np.abs(np.asarray(err))
    out = np.nonzero(err > band)[0]
    if out.size == 0:
        return 0.0
    if t[-1] - t[out[-1]] < hold:
        return None
    return round(float(t[min(out[-1] + 1, t.size - 1)]), 6)


def ti_rolloff(K, plant, band=ROLLOFF_BAND, n: int = 41) -> float:
    """T_i roll-off [dB/decade]: least-squares slope of 20 log10 |T_i| vs log10 omega over ``band``."""
    w = np.logspace(np.log10(band[0]), np.log10(band[1]), n)
    L = loop_response(K, plant, w)
    mag = 20.0 * np.log10(np.abs(L / (1.0 + L)))
    return float(np.polyfit(np.log10(w), mag, 1)[0])


def spring_poles(K, spring_plant, bar_plant) -> np.ndarray:
    """The closed-loop pole pair of the spring (the two left over after matching, see module doc)."""
    ps = closed_loop_poles(K, spring_plant)
    pb = closed_loop_poles(K, bar_plant)
    cost = np.abs(pb[:, None] - ps[None, :]) / (1.0 + np.abs(ps[None, :]))
    _, cols = linear_sum_assignment(cost)
    left = np.setdiff1d(np.arange(ps.size), cols)
    return ps[left]


def _jsonable_poles(p):
    p = np.sort_complex(np.asarray(p))
    return [[float(z.real), float(z.imag)] for z in p]


def controller_facts(K, config: str = "double", params: PlantParameters = NOMINAL,
                     t_final: float = T_FINAL) -> dict:
    """The closed-loop facts of ``summary.json`` for a controller designed for ``config``.

    Returns a JSON-able dict: ``stable`` {nominal, extended, allpass, spring} (linear eigenvalues),
    ``max_real_pole`` per plant [1/s], ``disturbance`` {d, survives, peak_phi, settling_time, peak_u,
    t_final, fell_at} (nonlinear extended plant with the limit), ``ti_rolloff_db_per_decade``,
    ``nyquist`` {distance, omega, avoids_unit_circle} on the nominal plant, ``margins``,
    ``spring_poles`` [[re, im], ...] and ``spring_damping`` [-], and ``definitions`` (one line each).
    """
    K = _check_K(K)
    plants = evaluation_plants(config, params)
    stable, maxre = {}, {}
    for name, plant in plants.items():
        p = closed_loop_poles(K, plant)
        maxre[name] = float(np.max(p.real))
        stable[name] = bool(maxre[name] < -STABILITY_TOL)
    run = disturbance_response(K, plants["extended"], d=params.d_step, t_final=t_final)
    err = run.phi - np.pi
    survives = not run.aborted
    dist = {"d": params.d_step, "survives": survives, "peak_phi": float(np.max(np.abs(err))),
            "settling_time": settling_time(run.t, err) if survives else None,
            "peak_u": float(np.max(np.abs(run.u))), "t_final": t_final,
            "fell_at": None if survives else float(run.t[-1])}
    design = Plant.nominal(config, params).mechanics_lti("up-up")
    nom = plants["nominal"]
    nd, nw = nyquist_distance(K, nom)
    try:
        m = stability_margins(K, nom)
        margins = {k: (None if not np.isfinite(v) else v) for k, v in m.items()}
    except Exception:  # noqa: BLE001 - margins are informative; a failure must not hide the facts
        margins = None
    sp = spring_poles(K, plants["spring"], Plant.extended("bar", params, identified_resonance()[0]))
    damp = float(np.min(-sp.real / np.abs(sp))) if sp.size else None
    return {"stable": stable, "max_real_pole": maxre, "disturbance": dist,
            "ti_rolloff_db_per_decade": ti_rolloff(K, design),
            "nyquist": {"distance": nd, "omega": nw, "avoids_unit_circle": bool(nd >= 1.0)},
            "margins": margins, "spring_poles": _jsonable_poles(sp), "spring_damping": damp,
            "definitions": {
                "stable": "all closed-loop eigenvalues of the linearised loop have Re < -1e-6",
                "survives": f"|phi - pi| < {FALL_ANGLE} rad for {t_final} s with d = {params.d_step} V "
                            "on the nonlinear extended plant with the voltage limit",
                "settling_time": f"last time |phi - pi| > {SETTLE_BAND} rad [s]",
                "ti_rolloff": "LSQ slope of 20log10|T_i| vs log10(omega) over 1e3..1e4 rad/s, design plant",
                "nyquist": "min |1 + L_i(j omega)| on the nominal plant, L_i = -K G",
                "spring_damping": "-Re/|s| of the spring pole pair (bar loop matched to spring loop)"}}
