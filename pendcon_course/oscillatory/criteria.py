"""The paper's three Sect. V criteria, evaluated for any controller designed on the bar plant.

1. *The pendulum's closed-loop poles are only moderately shifted by the spring dynamics*:
   the closed loop on the spring plant has two poles more than on the bar plant; the bar loop's poles
   are matched one to one to the nearest spring-loop poles (Hungarian assignment, as
   :func:`pendcon_course.evaluation.spring_poles`) and the *shift* of each is |s_spring - s_bar| /
   |s_bar|. Criterion 1 holds when the largest shift over the pendulum poles (|s_bar| below
   :data:`PENDULUM_BAND` = 100 rad/s, i.e. leaving out the PWM and IdHFDyn modes) is at most
   :data:`MODERATE_SHIFT` = 0.25.
2. *The spring poles get a small positive damping*: the left-over pair (the spring mode) has
   damping zeta = -Re(s)/|s| with 0 < zeta <= :data:`SMALL_DAMPING` = 0.3.
3. *The oscillatory disturbance of maximum amplitude is almost completely rejected*: a nonlinear
   run (:func:`deflection_run`: spring plant with Coulomb and viscous friction, the +-10 V limit, the
   PWM lag and the IdHFDyn) starts upright at rest with the spring at its end stop z = z_max. The
   spring's contribution to phi at maximum amplitude is A_spring = z_max |phi / z|, the ratio of the
   Hann-windowed lock-in amplitudes of phi and z at the spring mode's frequency over :data:`WINDOW` =
   (0.5 s, 3.5 s) (:func:`oscillation_amplitude`; phi and z of one mode decay together, so the ratio
   hardly depends on the window, and the friction limit cycle at 3-6 rad/s stays outside the
   lock-in's main lobe). With friction, phi partly sticks and the measured ratio falls below the
   linear mode shape (``phi_spring_amplitude_linear``, reported beside it). A_spring is compared with
   what the paper compares it with, the permanent oscillation that Coulomb friction causes anyway
   (peak |phi - pi| over the last 5 s of a run kicked by 0.02 rad, no deflection, on the same
   plant): ratio rho = A_spring / A_friction. Fulfilled for rho <= :data:`ALMOST_COMPLETE`
   = 0.2, *partially* for rho <= 1 (the spring's part no larger than friction's), not fulfilled
   beyond, or when the pendulum falls or the spring grows.

Two methods for the spring mode, for the tests: the linear eigenvalue (damping, frequency) and the
decay rate of the spring oscillation in a nonlinear run without friction (:func:`decay_rate`);
and for phi's share: the measured ratio against the mode shape of the spring equation
m0 L0 phi'' + m0 z'' + c z = 0, which for a mode exp(s t) fixes |phi| / |z| = |c/m0 + s^2| / (L0 |s|^2)
(:func:`mode_shape_ratio`): the pendulum must move to take energy out of the spring, so a larger
damping costs a larger phi, and a spring mode detuned from sqrt(c/m0) costs more still.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..evaluation import FALL_ANGLE, _check_K, closed_loop_poles
from ..mechanics import equilibrium_state
from ..parameters import NOMINAL, PlantParameters
from ..simulate import SimResult, simulate
from .plants import bar_plant, spring_plant

__all__ = ["criteria", "spring_mode", "pendulum_pole_shift", "deflection_run", "oscillation_amplitude",
           "decay_rate", "mode_shape_ratio", "spring_transmission", "friction_amplitude", "SpringMode",
           "PENDULUM_BAND", "MODERATE_SHIFT", "SMALL_DAMPING", "ALMOST_COMPLETE", "WINDOW", "T_FINAL"]

PENDULUM_BAND = 100.0
"""|s| [rad/s] below which a bar-loop pole counts as a pendulum pole (criterion 1)."""
MODERATE_SHIFT = 0.25
"""Largest relative shift |ds|/|s| [-] of a pendulum pole that counts as moderate (criterion 1)."""
SMALL_DAMPING = 0.3
"""Largest damping [-] that still counts as small (criterion 2)."""
ALMOST_COMPLETE = 0.2
"""Largest rho = A_spring / A_friction [-] for 'almost completely rejected' (criterion 3)."""
WINDOW = (0.5, 3.5)
"""Window [s] after the deflection over which phi's spring-frequency amplitude is measured."""
T_FINAL = 12.0
"""Length [s] of the deflection run."""


@dataclass(frozen=True)
class SpringMode:
    """The closed-loop spring pole pair: ``pole`` (upper half plane) [1/s], ``damping`` [-],
    ``frequency`` = |Im| [rad/s], ``decay`` = Re(pole) [1/s] (negative: the oscillation decays)."""

    pole: complex
    damping: float
    frequency: float
    decay: float


def _matched(K, params):
    ps = closed_loop_poles(K, spring_plant(params))
    pb = closed_loop_poles(K, bar_plant(params))
    cost = np.abs(pb[:, None] - ps[None, :]) / (1.0 + np.abs(ps[None, :]))
    rows, cols = linear_sum_assignment(cost)
    return ps, pb[rows], ps[cols], np.setdiff1d(np.arange(ps.size), cols)


def spring_mode(K, params: PlantParameters = NOMINAL) -> SpringMode:
    """The spring's closed-loop pole pair on the linearised spring plant (see the module docstring)."""
    K = _check_K(K)
    ps, _, _, left = _matched(K, params)
    pair = ps[left]
    if pair.size != 2:
        raise ValueError(f"expected the spring to add 2 closed-loop poles, found {pair.size}")
    p = complex(pair[np.argmax(pair.imag)])
    return SpringMode(p, float(-p.real / abs(p)), float(abs(p.imag)), float(p.real))


def pendulum_pole_shift(K, params: PlantParameters = NOMINAL, band: float = PENDULUM_BAND) -> float:
    """Largest relative shift |s_spring - s_bar| / |s_bar| [-] of the bar loop's poles below ``band``."""
    K = _check_K(K)
    _, pb, ps, _ = _matched(K, params)
    keep = np.abs(pb) < band
    if not np.any(keep):
        raise ValueError(f"no closed-loop pole below {band} rad/s")
    return float(np.max(np.abs(ps[keep] - pb[keep]) / np.maximum(np.abs(pb[keep]), 1e-9)))


def deflection_run(K, params: PlantParameters = NOMINAL, z0: float | None = None, t_final: float = T_FINAL,
                   friction: bool = True, kick: float = 0.0, sample_time: float = 1e-3) -> SimResult:
    """The nonlinear run of criterion 3: spring plant upright at rest, the spring deflected to ``z0``
    [m] (default z_max) at t = 0, phi kicked by ``kick`` [rad]; stopped if |phi - pi| > 1 rad."""
    K = _check_K(K)
    z0 = params.z_max if z0 is None else float(z0)
    if not np.isfinite(z0) or abs(z0) > params.z_max * (1 + 1e-9):
        raise ValueError(f"z0 must lie within the end stops +-{params.z_max} m, got {z0!r}")
    x0 = equilibrium_state("up-up", "spring")
    x0[4] = z0
    x0[0] += float(kick)
    x0[2] += float(kick)
    plant = spring_plant(params).with_(friction=bool(friction))
    return simulate(plant, controller=K, t_final=t_final, sample_time=sample_time, x0=x0,
                    equilibrium="up-up", abort_angle=FALL_ANGLE)


def _lockin(t, x, omega, window):
    t, x = np.asarray(t, float), np.asarray(x, float)
    m = (t >= window[0]) & (t <= window[1])
    if np.count_nonzero(m) < 16:
        raise ValueError(f"window {window} s holds fewer than 16 samples of the run "
                         f"(it lasted {t[-1] if t.size else 0:.3g} s)")
    tt, xx = t[m], x[m] - np.mean(x[m])
    h = np.hanning(tt.size)
    return np.exp(-1j * np.atleast_1d(omega)[:, None] * tt[None, :]) @ (xx * h) * 2.0 / np.sum(h)


def oscillation_amplitude(t, x, omega: float, window=WINDOW, search: float = 0.1) -> tuple[float, float]:
    """(amplitude, frequency [rad/s]) of the oscillation of ``x`` near ``omega`` over ``window`` [s].

    Hann-windowed lock-in: the mean is removed, the signal multiplied by the Hann window and by
    exp(-j w t); 2 |mean| / mean(window) is the amplitude of a sinusoid at w. The frequency is refined
    as the maximiser over w in omega (1 +- ``search``) (31 points), so a slightly detuned closed-loop
    spring mode is measured at its own frequency.
    """
    ws = np.linspace(omega * (1 - search), omega * (1 + search), 31)
    amps = np.abs(_lockin(t, x, ws, window))
    i = int(np.argmax(amps))
    return float(amps[i]), float(ws[i])


def mode_shape_ratio(pole: complex, params: PlantParameters = NOMINAL) -> float:
    """|phi| / |z| [rad/m] of a mode exp(``pole`` t) [1/s] of the spring equation
    m0 L0 phi'' + m0 z'' + c z = 0: |c/m0 + s^2| / (L0 |s|^2)."""
    s = complex(pole)
    if s == 0:
        raise ValueError("the mode shape needs a pole s != 0")
    return abs(params.c / params.m0 + s * s) / (params.L0 * abs(s) ** 2)


def spring_transmission(run: SimResult, omega: float, window=WINDOW) -> tuple[float, float]:
    """(|phi / z| [rad/m], frequency [rad/s]) of the spring oscillation in a run: lock-in amplitude
    ratio of phi and z at the frequency where z's amplitude peaks near ``omega``."""
    a_z, w = oscillation_amplitude(run.t, run.z, omega, window)
    if a_z <= 0:
        raise ValueError("the spring does not oscillate in this run (z amplitude 0)")
    a_phi = float(np.abs(_lockin(run.t, run.phi, w, window))[0])
    return a_phi / a_z, w


def decay_rate(t, z, omega: float, window: float = 1.0, t_max: float | None = None) -> float:
    """Exponential rate sigma [1/s] of the oscillation of ``z`` near ``omega`` (z ~ exp(sigma t)).

    The lock-in amplitude is measured in consecutive windows of ``window`` s and log-amplitude is
    fitted linearly against the window centre. Negative: decaying; positive: growing.
    """
    t = np.asarray(t, float)
    t_end = t[-1] if t_max is None else min(t_max, t[-1])
    starts = np.arange(t[0], t_end - window + 1e-9, window)
    if starts.size < 3:
        raise ValueError(f"need at least 3 windows of {window} s, the run has {t_end - t[0]:.3g} s")
    amps = [oscillation_amplitude(t, z, omega, (a, a + window), search=0.05)[0] for a in starts]
    return float(np.polyfit(starts + window / 2, np.log(np.maximum(amps, 1e-300)), 1)[0])


def friction_amplitude(K, params: PlantParameters = NOMINAL, kick: float = 0.02,
                       t_final: float = T_FINAL) -> float:
    """Peak |phi - pi| [rad] over the last 5 s of a run kicked by ``kick`` rad, no deflection: the
    permanent oscillation that Coulomb friction causes with this controller (nan if it falls)."""
    r = deflection_run(K, params, z0=0.0, t_final=t_final, kick=kick)
    if r.aborted:
        return float("nan")
    m = r.t >= r.t[-1] - 5.0
    return float(np.max(np.abs(r.phi[m] - np.pi)))


def criteria(K, params: PlantParameters = NOMINAL, t_final: float = T_FINAL) -> dict:
    """The three criteria with their numbers (JSON-able; definitions in the module docstring).

    Keys: ``pole_shift`` [-], ``criterion_1``; ``spring_pole`` [re, im] [1/s], ``spring_damping`` [-],
    ``spring_frequency`` [rad/s], ``criterion_2``; ``phi_spring_amplitude`` [rad] (A_spring, from
    the nonlinear run), ``phi_spring_amplitude_linear`` [rad] (z_max times the mode shape of the
    linear spring pole), ``measured_frequency`` [rad/s], ``friction_amplitude`` [rad] (A_friction),
    ``rho`` [-],
    ``falls`` (and ``fell_at`` [s]), ``z_peak`` [m] (largest |z| of the run), ``exceeds_end_stop``,
    ``criterion_3`` ("fulfilled", "partially" or "not fulfilled").
    """
    K = _check_K(K)
    shift = pendulum_pole_shift(K, params)
    mode = spring_mode(K, params)
    c2 = bool(0.0 < mode.damping <= SMALL_DAMPING)
    run = deflection_run(K, params, t_final=t_final)
    falls = bool(run.aborted)
    if run.t[-1] >= WINDOW[1]:
        ratio, w_meas = spring_transmission(run, mode.frequency)
    else:
        ratio, w_meas = float("nan"), float("nan")
    a_phi = params.z_max * ratio
    a_lin = params.z_max * mode_shape_ratio(mode.pole, params)
    a_fr = friction_amplitude(K, params, t_final=t_final)
    rho = a_phi / a_fr if (np.isfinite(a_phi) and np.isfinite(a_fr) and a_fr > 0) else float("inf")
    z_peak = float(np.max(np.abs(run.z)))
    end_stop = bool(z_peak > params.z_max * 1.001)
    if falls or end_stop or mode.decay >= 0 or rho > 1.0:
        c3 = "not fulfilled"
    elif rho <= ALMOST_COMPLETE:
        c3 = "fulfilled"
    else:
        c3 = "partially"
    return {"pole_shift": shift, "criterion_1": bool(shift <= MODERATE_SHIFT),
            "spring_pole": [mode.pole.real, mode.pole.imag], "spring_damping": mode.damping,
            "spring_frequency": mode.frequency, "criterion_2": c2,
            "phi_spring_amplitude": a_phi, "phi_spring_amplitude_linear": a_lin,
            "measured_frequency": w_meas,
            "friction_amplitude": a_fr, "rho": rho, "falls": falls,
            "fell_at": float(run.t[-1]) if falls else None, "z_peak": z_peak,
            "exceeds_end_stop": end_stop, "criterion_3": c3}
