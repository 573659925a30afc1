"""The simulator: the nonlinear plant, its actuator chain and (optionally) a controller, in one loop.

Signal flow (paper's conventions, CONTRACT's sign)::

    y = (delta, phi) - y0  --[quantise, noise]-->  K  --> u_c ;  u = u_c + d  (or u from a file)
    u --> limit +-u_max --> delay --> gain, PWM lag, lag, all-pass, H(s) --> u_eff --> torque k u_eff

* ``u`` is the commanded amplifier input [V] (what the CSV's ``u`` column holds, d included),
* ``d`` the known injected input disturbance [V] (the paper's 6 V),
* ``i`` the motor current [A]: torque / c_a, i.e. k_i u_eff on a voltage rig and u_eff / c_a on a
  torque rig (u_eff is then the torque at D1 [N m]),
* ``u2`` a known torque at D2 [N m] (a motor at the elbow; no actuator chain),
* encoder readings are true angles + the plant's encoder offsets (``SimResult.phi_meas``).

A recorded experiment is replayed with :func:`simulate_record` (its u, u2, sample time and start
state: at rest, or the measured start of ``# start: measured``, see :func:`start_state`).

Examples
--------
>>> import numpy as np
>>> from pendcon_course.plant import Plant
>>> from pendcon_course.simulate import simulate
>>> r = simulate(Plant(), u=np.full(1000, 1.0), sample_time=1e-3)      # a 1 V step, 1 s
>>> r.t.shape, round(float(r.t[-1]), 3)
((1000,), 0.999)
"""
from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

from . import _kernel
from . import equations
from .actuator import chain_matrices
from .mechanics import EQUILIBRIA, V_EPS, equilibrium_state, n_dof
from .plant import Plant

__all__ = ["SimResult", "Simulator", "simulate", "simulate_record", "start_state", "H_MAX",
           "START_WINDOW", "START_MIN_SAMPLES"]

H_MAX = 1.0e-4
"""Largest integration step [s]; the step is smaller when the loop's linear part is faster (see
:mod:`pendcon_course._kernel`) and always divides every sample time."""


@dataclass
class SimResult:
    """What a simulation returns; every array has one row per logged sample."""

    t: np.ndarray           # [s]
    u: np.ndarray           # [V] commanded amplifier input (controller output + d, or the file's u)
    d: np.ndarray           # [V] known injected disturbance
    u_sat: np.ndarray       # [V] after the +-u_max limit
    u_eff: np.ndarray       # [V] at the end of the actuator chain (torque = k u_eff)
    i: np.ndarray           # [A] motor current = torque at D1 / c_a (k_i u_eff on a voltage rig)
    x: np.ndarray           # mechanical state (phi, phi_dot, psi, psi_dot[, z, z_dot]) [rad, rad/s, m]
    y_meas: np.ndarray      # (delta, phi) as the encoders read them (true + offset, noise and
                            # quantisation when asked for), absolute [rad]: what the controller saw
    h: float                # integration step used [s]
    aborted: bool = False   # the run stopped because |phi - pi| exceeded abort_angle
    u2: np.ndarray | None = None  # [N m] known torque at D2 (zeros if none was given)

    @property
    def phi(self):
        """Lower link angle [rad] (pi = upright)."""
        return self.x[:, 0]

    @property
    def psi(self):
        """Upper link absolute angle [rad]."""
        return self.x[:, 2]

    @property
    def delta(self):
        """Relative angle psi - phi [rad]."""
        return self.x[:, 2] - self.x[:, 0]

    @property
    def phi_meas(self):
        """phi as the encoder reads it [rad]: true + the plant's offset_phi (quantised and noisy only
        if the simulation was asked for that)."""
        return self.y_meas[:, 1]

    @property
    def delta_meas(self):
        """delta as the joint encoder reads it [rad]: true + offset_delta (see :attr:`phi_meas`)."""
        return self.y_meas[:, 0]

    @property
    def z(self):
        """Spring deflection [m] (zeros without the spring)."""
        return self.x[:, 4] if self.x.shape[1] > 4 else np.zeros_like(self.t)


def _check_controller(K) -> ct.StateSpace:
    if K is None:
        return None
    if not isinstance(K, ct.StateSpace):
        try:
            K = ct.ss(K)
        except Exception as exc:  # noqa: BLE001 - re-raised as one clear line
            raise ValueError(f"controller: cannot convert {type(K).__name__} to a StateSpace ({exc})")
    if K.ninputs != 2 or K.noutputs != 1:
        raise ValueError(f"controller: needs 2 inputs (delta, phi) and 1 output (u); "
                         f"got {K.ninputs} inputs, {K.noutputs} outputs")
    if not np.all(np.isfinite(K.A)) or not np.all(np.isfinite(K.D)):
        raise ValueError("controller: matrices contain NaN or inf")
    return K


def _spectral_radius(plant: Plant, K, equilibrium: str) -> float:
    """Largest |eigenvalue| of the loop's linear part (chain, controller, linearised closed loop)."""
    Aa = chain_matrices(plant.actuator.with_(delay=0.0))[0]
    rho = [np.max(np.abs(np.linalg.eigvals(Aa))) if Aa.size else 0.0]
    # friction's regularised Coulomb term: r_c / V_EPS over the smallest inertia
    p = plant.params
    prm = equations.pack(p, plant.config)
    rho.append(max(p.r_phi_c, p.r_psi_c) / V_EPS / min(prm[equations.P_M11], prm[equations.P_M22])
               if plant.friction else 0.0)
    if K is not None and K.isctime() and K.nstates:
        rho.append(np.max(np.abs(np.linalg.eigvals(K.A))))
        try:
            G = plant.with_(delay=0.0).linear(equilibrium)
            cl = ct.feedback(ct.ss(G.A, G.B, G.C, G.D), ct.ss(K.A, K.B, K.C, K.D), sign=+1)
            rho.append(np.max(np.abs(cl.poles())))
        except Exception:  # noqa: BLE001 - a degenerate loop just skips this estimate
            pass
    return float(max(rho))


class Simulator:
    """A stateful simulation that can be advanced in chunks (the simulated rig uses this).

    Parameters
    ----------
    plant : the plant (parameters, configuration, actuator chain, friction).
    sample_time : the base sample time [s]: inputs are held over it and one log row is written per
        sample.
    controller : ``None`` (open loop: inputs come from :meth:`run`'s ``u``) or a StateSpace K with
        inputs (delta, phi) deviations from ``y0`` and output u (u = K y). Continuous (dt = 0) or
        discrete (its dt must be a whole multiple of ``sample_time``... or equal to it).
    x0 : initial mechanical state; default: at rest in ``equilibrium``.
    y0 : operating point subtracted from the measured (delta, phi) (true + encoder offsets) before
        the controller; default: the equilibrium's.
    quantize : encoder quantisation of what the controller sees (and of ``y_meas``).
    noise_std : standard deviation [rad] of white measurement noise added to what the controller sees,
        held over each sample.
    h : integration step [s]; default from the loop's speed (see :data:`H_MAX`).
    abort_angle : stop when |phi - pi| exceeds this [rad] (the pendulum has fallen); None: never.
    """

    def __init__(self, plant: Plant, sample_time: float, controller=None, x0=None,
                 equilibrium: str = "down-down", y0=None, quantize: bool = False,
                 noise_std: float = 0.0, seed=None, h: float | None = None,
                 abort_angle: float | None = None):
        if not (np.isfinite(sample_time) and sample_time > 0):
            raise ValueError(f"sample_time must be a positive number of seconds, got {sample_time!r}")
        if equilibrium not in EQUILIBRIA:
            raise ValueError(f"unknown equilibrium {equilibrium!r}: use one of {', '.join(EQUILIBRIA)}")
        self.plant = plant
        self.K = _check_controller(controller)
        self.ts = float(sample_time)
        nm = 2 * n_dof(plant.config)
        self.nm = nm
        if x0 is None:
            x0 = equilibrium_state(equilibrium, plant.config)
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (nm,) or not np.all(np.isfinite(x0)):
            raise ValueError(f"x0 must be {nm} finite numbers (phi, phi_dot, psi, psi_dot[, z, z_dot])")
        if y0 is None:
            phi_e, delta_e = EQUILIBRIA[equilibrium]
            y0 = (delta_e, phi_e)
        self.y0 = np.asarray(y0, dtype=float)
        Aa, Ba, Ca, Da = chain_matrices(plant.actuator.with_(delay=0.0))
        self.na = Aa.shape[0]
        self.Aa = np.ascontiguousarray(Aa, dtype=float).reshape(self.na, self.na)
        self.Ba = np.ascontiguousarray(Ba, dtype=float).reshape(self.na, 1)
        self.Ca = np.ascontiguousarray(Ca, dtype=float).reshape(1, self.na)
        self.Da = float(Da.ravel()[0])
        K = self.K
        if K is None:
            self.mode, nk = _kernel.MODE_OPEN, 0
            Ak, Bk, Ck, Dk = np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), np.zeros((1, 2))
        else:
            nk = K.nstates
            Ak, Bk, Ck, Dk = (np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))
            self.mode = _kernel.MODE_CONT if K.isctime() else _kernel.MODE_DISC
        self.Ak, self.Bk = Ak.reshape(nk, nk).copy(), Bk.reshape(nk, 2).copy()
        self.Ck, self.Dk = Ck.reshape(1, nk).copy(), Dk.reshape(1, 2).copy()
        self.nk = nk
        # integration step: fast enough for the linear part, dividing the sample times
        if h is None:
            h = min(H_MAX, 1.0 / max(_spectral_radius(plant, K, equilibrium), 1e-9))
        base = self.ts
        if self.mode == _kernel.MODE_DISC:
            ratio = K.dt / self.ts
            if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
                raise ValueError(f"controller dt {K.dt} s must be a whole multiple of the sample time "
                                 f"{self.ts} s")
        self.steps_per_sample = int(np.ceil(base / h - 1e-9))
        self.h = base / self.steps_per_sample
        self.k_every = (int(round(K.dt / self.ts)) * self.steps_per_sample
                        if self.mode == _kernel.MODE_DISC else 1)
        self.X = np.concatenate([x0, np.zeros(nk + self.na)])
        self.prm = equations.pack(plant.params, plant.config, plant.friction)
        self.u_max = np.inf if plant.actuator.u_max is None else float(plant.actuator.u_max)
        self.qres = plant.params.encoder_resolution if quantize else 0.0
        self.noise_std = float(noise_std)
        self.rng = np.random.default_rng(seed)
        self.abort_angle = 0.0 if abort_angle is None else float(abort_angle)
        self.n = 0                       # samples run so far
        # the sampled signals (u, d, u2, noise; _kernel.S_*) per sample and the saturated input per
        # step: buffers grown by doubling (the rig advances one sample at a time; appending would copy
        # them every sample)
        self._cap = 0
        self._signals, self._hist = np.zeros((0, _kernel.N_S)), np.zeros(0)
        self.aborted = False
    @property
    def t(self) -> float:
        """Current time [s]."""
        return self.n * self.ts

    @property
    def u_all(self) -> np.ndarray:
        """Open-loop input per sample so far [V] (read-only view)."""
        return self._signals[:self.n, _kernel.S_U]

    def _reserve(self, n_samples: int) -> None:
        need = self.n + n_samples
        if need <= self._cap:
            return
        cap = max(need, 2 * self._cap, 64)
        sps = self.steps_per_sample
        signals, hist = np.zeros((cap, _kernel.N_S)), np.zeros(cap * sps)
        signals[:self.n] = self._signals[:self.n]
        hist[:self.n * sps] = self._hist[:self.n * sps]
        self._signals, self._hist, self._cap = signals, hist, cap

    def preload(self, u_past) -> None:
        """Start from a past: ``u_past`` [V] becomes the input history of a fresh simulator (one value
        per sample, the last one just before now), so an input delay sees it; the clock moves on by
        ``len(u_past)`` samples. Used by the rig's device when it restarts its simulation."""
        if self.n:
            raise ValueError("preload needs a fresh simulator (no samples run yet)")
        u_past = np.asarray(u_past, dtype=float).ravel()
        self._reserve(u_past.size)
        self._signals[:u_past.size, _kernel.S_U] = u_past
        self.n = u_past.size

    def run(self, n_samples: int, u=None, d=0.0, u2=0.0) -> SimResult:
        """Advance ``n_samples`` samples and return their log (one row per sample, before it).

        ``u``: open-loop input per sample [V, or N m on a torque-input rig] (required without a
        controller, ignored with one); ``d``: input disturbance [V], a number or one value per sample
        (closed loop only; in open loop it is part of ``u``); ``u2``: the known torque at D2 [N m], a
        number or one value per sample (open and closed loop; no actuator chain: it is a torque).
        """
        n_samples = int(n_samples)
        if self.mode == _kernel.MODE_OPEN:
            if u is None:
                raise ValueError("open-loop simulation needs u (one value per sample)")
            u = np.broadcast_to(np.asarray(u, dtype=float), (n_samples,))
        else:
            u = np.zeros(n_samples)
        d = np.broadcast_to(np.asarray(d, dtype=float), (n_samples,))
        u2 = np.broadcast_to(np.asarray(u2, dtype=float), (n_samples,))
        if not (np.all(np.isfinite(u)) and np.all(np.isfinite(d)) and np.all(np.isfinite(u2))):
            raise ValueError("u, d and u2 must be finite numbers (NaN or inf found)")
        self._reserve(n_samples)
        k0, k1 = self.n, self.n + n_samples
        sg = self._signals
        sg[k0:k1, _kernel.S_U], sg[k0:k1, _kernel.S_D], sg[k0:k1, _kernel.S_U2] = u, d, u2
        if self.noise_std > 0:
            sg[k0:k1, _kernel.S_N_DELTA:_kernel.S_N_PHI + 1] = self.rng.normal(
                0.0, self.noise_std, (n_samples, 2))
        n_steps = n_samples * self.steps_per_sample
        log_t = np.zeros(n_samples)
        log_x = np.zeros((n_samples, self.nm))
        log_sig = np.zeros((n_samples, _kernel.N_G))
        rows, aborted = _kernel.run(self.X, self.prm, self._int_settings(n_steps, k0),
                                    self._float_settings(), (self.Ak, self.Bk, self.Ck, self.Dk),
                                    (self.Aa, self.Ba, self.Ca), self.y0, sg[:k1], self._hist,
                                    log_t, log_x, log_sig)
        self.n += rows if aborted else n_samples
        self.aborted = bool(aborted)
        s = log_sig[:rows]
        d_log = d[:rows] if self.mode != _kernel.MODE_OPEN else np.zeros(rows)
        y_meas = s[:, [_kernel.G_Y_DELTA, _kernel.G_Y_PHI]]
        return SimResult(t=log_t[:rows], u=s[:, _kernel.G_U_CMD], d=d_log, u_sat=s[:, _kernel.G_U_SAT],
                         u_eff=s[:, _kernel.G_U_EFF], i=self._current(s[:, _kernel.G_U_EFF]),
                         x=log_x[:rows], y_meas=y_meas, h=self.h, aborted=self.aborted,
                         u2=u2[:rows].copy())

    def _current(self, u_eff: np.ndarray) -> np.ndarray:
        """Motor current [A] = torque k u_eff [N m] / c_a [N m/A]; k = c_a k_i on a voltage rig."""
        p = self.plant.params
        return (p.k / p.c_a) * u_eff

    def _int_settings(self, n_steps: int, k0: int) -> np.ndarray:
        li = np.zeros(_kernel.N_I, dtype=np.int64)
        li[_kernel.I_NSTEPS], li[_kernel.I_LOG_EVERY] = n_steps, self.steps_per_sample
        li[_kernel.I_NM], li[_kernel.I_NK], li[_kernel.I_NA] = self.nm, self.nk, self.na
        li[_kernel.I_MODE], li[_kernel.I_K_EVERY] = self.mode, self.k_every
        li[_kernel.I_HIST_POS] = k0 * self.steps_per_sample
        li[_kernel.I_HIST_INTERP] = self.mode == _kernel.MODE_CONT
        return li

    def _float_settings(self) -> np.ndarray:
        p = self.plant.params
        lf = np.zeros(_kernel.N_F)
        lf[_kernel.F_T0], lf[_kernel.F_H], lf[_kernel.F_TS] = self.t, self.h, self.ts
        lf[_kernel.F_U_MAX], lf[_kernel.F_DELAY] = self.u_max, float(self.plant.actuator.delay)
        lf[_kernel.F_QRES], lf[_kernel.F_ABORT], lf[_kernel.F_DA] = self.qres, self.abort_angle, self.Da
        lf[_kernel.F_OFFSET_PHI], lf[_kernel.F_OFFSET_DELTA] = p.offset_phi, p.offset_delta
        return lf


def simulate(plant: Plant, *, u=None, sample_time: float = 1e-3, t_final: float | None = None,
             controller=None, disturbance=0.0, x0=None, equilibrium: str | None = None, y0=None,
             quantize: bool = False, noise_std: float = 0.0, seed=None, h: float | None = None,
             abort_angle: float | None = None, u2=0.0) -> SimResult:
    """Simulate an experiment from rest (or ``x0``); one log row per ``sample_time``.

    Open loop: give ``u`` (one value per sample, zero-order hold); the run lasts ``len(u)`` samples.
    Closed loop: give ``controller`` (u = K y) and ``t_final`` [s]; ``disturbance`` [V] is a number
    or one value per sample. ``u2`` [N m]: the known torque at D2, a number or one value per sample.
    ``equilibrium`` defaults to ``"down-down"`` in open loop and ``"up-up"`` with a controller.
    """
    if equilibrium is None:
        equilibrium = "down-down" if controller is None else "up-up"
    sim = Simulator(plant, sample_time, controller, x0, equilibrium, y0, quantize, noise_std, seed,
                    h, abort_angle)
    if controller is None:
        if u is None:
            raise ValueError("simulate: give u (open loop) or a controller (closed loop)")
        u = np.asarray(u, dtype=float).ravel()
        return sim.run(u.size, u=u, u2=u2)
    if t_final is None:
        raise ValueError("simulate: a closed-loop run needs t_final [s]")
    n = int(round(t_final / sample_time))
    return sim.run(n, d=disturbance, u2=u2)


START_WINDOW = 0.02
"""[s] Length of the start of a record (``# start: measured``) whose samples give the initial rates."""
START_MIN_SAMPLES = 5
"""At least this many samples enter the initial-rate fit (more than the window when it is short)."""


def _rate_at_start(t, y) -> float:
    """dy/dt at t[0] from a least-squares polynomial of degree min(2, len - 1) over (t, y)."""
    if y.size < 2:
        return 0.0
    tau = t - t[0]
    deg = min(2, y.size - 1)
    V = np.vander(tau / tau[-1], deg + 1, increasing=True)   # scaled: well conditioned
    c = np.linalg.lstsq(V, y, rcond=None)[0]
    return float(c[1] / tau[-1])


def start_state(record, params=None, config: str = "double") -> np.ndarray:
    """The mechanical state a record begins in (true angles: the encoder offsets taken off).

    ``# start: rest`` (the default): at rest in the record's ``equilibrium``.
    ``# start: measured``: the angles phi, psi = phi + delta of the first sample minus the offsets
    ``params.offset_phi``, ``params.offset_delta``; the rates phi_dot, psi_dot are the slope at the first
    sample of a quadratic least-squares fit to the first :data:`START_WINDOW` = 20 ms of phi and psi
    (at least :data:`START_MIN_SAMPLES` = 5 samples, fewer only if the record is shorter; a linear fit
    with 2 samples, zero with 1). With the spring, z and z_dot the same way from a ``z`` column
    (0 without one). Returns (phi, phi_dot, psi, psi_dot[, z, z_dot]) [rad, rad/s, m, m/s].
    """
    from .parameters import NOMINAL

    p = NOMINAL if params is None else params
    x = equilibrium_state(record.equilibrium, config)
    if record.start != "measured":
        return x
    ts = record.sample_time
    n = min(len(record), max(START_MIN_SAMPLES, int(np.floor(START_WINDOW / ts + 1e-9)) + 1))
    t = np.asarray(record.t[:n], float)
    phi = np.asarray(record.phi[:n], float) - p.offset_phi
    psi = phi + np.asarray(record.delta[:n], float) - p.offset_delta
    x[0], x[1], x[2], x[3] = phi[0], _rate_at_start(t, phi), psi[0], _rate_at_start(t, psi)
    if x.size == 6 and "z" in record.columns:
        z = np.asarray(record.columns["z"][:n], float)
        x[4], x[5] = z[0], _rate_at_start(t, z)
    return x


def simulate_record(plant: Plant, record, **kwargs) -> SimResult:
    """Simulate a recorded experiment: the one way every command and notebook replays a record.

    The plant is driven open loop by the record's ``u`` (and ``u2``) columns, zero-order held at its
    ``sample_time``, from :func:`start_state` (rest in its ``equilibrium``, or its measured start);
    one result row per record row. The simulated encoder readings ``phi_meas``, ``delta_meas`` (and
    ``y_meas``) carry the plant's encoder offsets (measured = true + offset), so they compare directly
    with ``record.phi``, ``record.delta``; ``phi``, ``delta``, ``x`` are the true angles.

    ``kwargs`` go to :func:`simulate` (e.g. ``x0`` to override the start, ``h``, ``quantize``,
    ``noise_std``, ``seed``, ``abort_angle``).

    Examples
    --------
    >>> import numpy as np
    >>> from pendcon_course.dataio import Record
    >>> from pendcon_course.plant import Plant
    >>> rec = Record({"experiment": "free", "equilibrium": "down-down", "sample_time": 1e-3,
    ...               "start": "measured"}, {"t": np.arange(50) * 1e-3, "u": np.zeros(50),
    ...               "phi": 0.1 + 0.5 * np.arange(50) * 1e-3, "delta": np.zeros(50)})
    >>> r = simulate_record(Plant(), rec)
    >>> round(float(r.x[0, 1]), 6), round(float(r.phi_meas[0]), 6)     # phi_dot, phi at t = 0
    (0.5, 0.1)
    """
    if record.sample_time <= 0 or len(record) < 1:
        raise ValueError(f"{record.path}: nothing to simulate (no samples)")
    kw = dict(kwargs)
    x0 = kw.pop("x0", None)
    if x0 is None:
        x0 = start_state(record, plant.params, plant.config)
    return simulate(plant, u=np.asarray(record.u, float), u2=np.asarray(record.u2, float),
                    sample_time=record.sample_time, equilibrium=record.equilibrium, x0=x0, **kw)
