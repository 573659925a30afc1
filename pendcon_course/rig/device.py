"""The rig's device logic (what the firmware does), running the reference rig as its pendulum.

This is the Python device side of ``docs/rig-protocol.md`` (protocol version 1): the simulated rig
calls it directly and the emulator puts it behind the wire protocol. Commands are handled between
periods; one call of :meth:`Device.tick` is one sample period:

1. watchdog: armed and the host silent for longer than the watchdog time -> latch, output 0;
2. read both encoders (counts);
3. armed: |phi - phi_eq| or |delta - delta_eq| above the angle limit -> latch the e-stop, output 0;
4. the output: 0 unless armed and no fault latched; else the experiment's waveform, the loaded
   controller (a non-finite output latches the e-stop), the host's last command (host loop) or the
   last SET_VOLTAGE; clamped to +-u_limit (the ``clamped`` flag says so), rounded to float32;
5. apply it for one period; the sample (with the current) goes to the stream and, during an
   experiment, to the experiment buffer (RESEND serves it again).

The device boots disarmed; an experiment's end (done, stopped or fault) disarms it. An experiment
ended by a command (ESTOP, STOP, DISARM, HELLO) or a disconnect between periods ends in the next
period: that sample, with u = 0, is the last one in the experiment buffer (as for a fault found in
a period). ARM sets the angle reference: each joint's multiple of pi nearest its reading.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..mechanics import EQUILIBRIA, equilibrium_state
from ..refrig import ReferenceRig
from . import protocol as P
from .experiment import DiscreteController, Experiment, disturbance, waveform

__all__ = ["Device", "SimulatedPendulum", "DeviceError", "DEFAULT_WATCHDOG", "DEFAULT_ANGLE_LIMIT",
           "PI_F32", "RESEND_MAX", "START_WINDOW", "reference_angle"]

DEFAULT_WATCHDOG = 0.1
"""[s] host silence after which the device zeroes its output (ten 10 ms heartbeat periods: a Python
host on a loaded machine misses a few; ARM can set it as low as three sample periods)."""
DEFAULT_ANGLE_LIMIT = 1.0
"""[rad] largest |phi - phi_eq| and |delta - delta_eq| while armed."""
PI_F32 = float(np.float32(math.pi))
"""[rad] pi rounded to float32 (3.14159274 > pi): the largest angle_limit ARM accepts."""
RESEND_MAX = 1000
"""Most samples one RESEND asks for."""
START_WINDOW = 0.1
"""[rad] START needs both joints this close to the experiment's equilibrium (or the angle limit,
if smaller)."""
_SEGMENT = 2000
"""Samples per simulator segment (bounds the per-sample cost of the chunked simulator)."""


def _f32(v: float) -> float:
    return float(np.float32(v))


def reference_angle(angle: float) -> float:
    """The multiple of pi [rad] nearest ``angle`` [rad]: a joint's equilibrium as ARM sees it
    (even multiples hang, odd ones stand)."""
    return math.pi * round(angle / math.pi)


def _eq_name(phi_ref: float, delta_ref: float) -> str:
    up = (round(phi_ref / math.pi) % 2, round(delta_ref / math.pi) % 2)
    return {(0, 0): "down-down", (1, 0): "up-up", (0, 1): "down-up", (1, 1): "up-down"}[up]


class DeviceError(Exception):
    """A command the device refuses: ``code`` from :data:`protocol.ERRORS`, one-line message."""

    def __init__(self, code: int, message: str):
        super().__init__(message)
        self.code = code


class SimulatedPendulum:
    """The reference rig's pendulum advanced one sample at a time (state kept across rate changes).

    Parameters
    ----------
    rig : the :class:`~pendcon_course.refrig.ReferenceRig` (its hidden effect, deviations, jitter).
    sample_time : initial sample period [s].
    """

    def __init__(self, rig: ReferenceRig, sample_time: float = 1e-3):
        self.rig = rig
        self.res = rig.resolution
        self.sim = None
        self._open(sample_time, None)

    def _open(self, ts, X):
        old = self.sim
        self.sim = self.rig.simulator(ts, equilibrium="down-down")
        self.ts = ts
        self.used = 0
        if X is not None:
            self.sim.X[:] = X
            delay = float(self.rig.plant.actuator.delay)
            m = int(math.ceil(delay / ts)) + 2 if delay > 0 else 0
            if m and old is not None:
                tail = np.full(m, old.u_all[-1] if old.u_all.size else 0.0)
                if old.ts == ts and old.u_all.size >= m:
                    tail = old.u_all[-m:].copy()
                self.sim.preload(tail)

    def set_sample_time(self, ts: float) -> None:
        if ts != self.ts:
            self._open(ts, self.sim.X.copy())

    def place(self, equilibrium: str) -> None:
        """Put the pendulum at rest at an equilibrium (simulation only)."""
        X = np.zeros_like(self.sim.X)
        X[:4] = equilibrium_state(equilibrium, self.rig.plant.config)[:4]
        self._open(self.ts, X)

    def counts(self):
        """Encoder readings (phi, delta) [counts] now."""
        x = self.sim.X
        m = self.rig.measure(np.array([x[0], x[2] - x[0]]))
        return int(round(m[0] / self.res)), int(round(m[1] / self.res))

    def apply(self, u: float) -> float:
        """Hold u [V] for one period; returns the motor current [A] at the period's start."""
        if self.used >= _SEGMENT:
            self._open(self.ts, self.sim.X.copy())
        r = self.sim.run(1, u=np.array([u]))
        self.used += 1
        return float(r.i[0])


@dataclass
class _End:
    n_samples: int
    reason: int
    fault: int


class Device:
    """The device state machine (see the module docstring for one period's order).

    Parameters
    ----------
    pendulum : what the device drives (:class:`SimulatedPendulum`).
    idle_sample_time : [s] period outside experiments.
    u_max : [V] the amplifier's limit; u_limit (ARM) can only lower it.
    buffer_samples : capacity of the experiment buffer [samples].
    simulated : whether SIM_PLACE is supported.
    """

    def __init__(self, pendulum: SimulatedPendulum, idle_sample_time: float = 1e-3,
                 u_max: float = 10.0, buffer_samples: int = 2_000_000, simulated: bool = True,
                 min_sample_time: float = 1e-5):
        self.pend = pendulum
        self.res = pendulum.res
        self.idle_ts = idle_sample_time
        self.u_max = u_max
        self.buffer_samples = buffer_samples
        self.simulated = simulated
        self.min_ts = min_sample_time
        self.tick_count = 0
        self.time = 0.0
        self.armed = False
        self.fault = 0            # latched fault code (0: none)
        self.watchdog_latched = False
        self.watchdog = DEFAULT_WATCHDOG
        self.u_limit = u_max
        self.angle_limit = DEFAULT_ANGLE_LIMIT
        self.u_cmd = 0.0          # last SET_VOLTAGE
        self.ref = -1             # its sample reference
        self.controller: DiscreteController | None = None
        self.xk = None
        self.exp: Experiment | None = None
        self.k = -1
        self.buffer: list = []
        self.eq = "down-down"
        self.ref_phi, self.ref_delta = 0.0, 0.0   # [rad] angle reference (set by ARM and START)
        self.last_contact = None
        self._pending = None      # (reason, fault) of an experiment ended between periods
        self._in_tick = False
        self.ended: _End | None = None
        self.events: list = []    # (fault code, message) to report
        self.last_u = 0.0

    # ----- info -----
    def info(self) -> P.Info:
        return P.Info(P.PROTOCOL_VERSION, 1 if self.simulated else 0,
                      int(round(2 * math.pi / self.res)), self.u_max, self.idle_ts, self.min_ts,
                      self.buffer_samples, "pendcon-sim" if self.simulated else "pendcon")

    @property
    def sample_time(self) -> float:
        """The current sample period [s]."""
        return self.exp.sample_time if self.exp is not None else self.idle_ts

    @property
    def running(self) -> bool:
        """An experiment is running (or ends in the next period)."""
        return self.exp is not None

    def _stop_output(self) -> None:
        self.armed = False
        self.u_cmd = 0.0
        self.last_u = 0.0         # the amplifier gets 0 at once, not at the next period

    def _finish(self, reason: int, fault: int) -> None:
        """End the running experiment: at once inside a period, else in the next period."""
        if self._in_tick:
            self._end(reason, fault)
        elif self._pending is None:
            self._pending = (reason, fault)

    # ----- commands -----
    def contact(self, now: float) -> None:
        """Any valid frame from the host feeds the watchdog."""
        self.last_contact = now

    def arm(self, now: float, watchdog: float = DEFAULT_WATCHDOG, u_limit: float | None = None,
            angle_limit: float = DEFAULT_ANGLE_LIMIT) -> None:
        """ARM: checks in the order of the protocol (7, 5, 6, 4); sets the angle reference."""
        u_limit = self.u_max if u_limit is None else u_limit
        if self.running:
            raise DeviceError(7, "ARM refused: an experiment is running")
        if not P.finite(watchdog, u_limit, angle_limit):
            raise DeviceError(5, "ARM: watchdog, u_limit and angle_limit must be finite")
        if not (_f32(3 * self.idle_ts) <= watchdog <= 10.0):
            raise DeviceError(6, f"ARM: watchdog {watchdog} s outside [{3 * self.idle_ts}, 10] s")
        if not (0 < u_limit <= _f32(self.u_max)):
            raise DeviceError(6, f"ARM: u_limit {u_limit} V outside (0, {self.u_max}] V")
        if not (0 < angle_limit <= PI_F32):
            raise DeviceError(6, f"ARM: angle_limit {angle_limit} rad outside (0, pi]")
        if self.fault:
            raise DeviceError(4, f"ARM refused: fault latched ({P.FAULTS[self.fault]}); send RESET first")
        self.watchdog, self.u_limit, self.angle_limit = watchdog, u_limit, angle_limit
        self.watchdog_latched = False
        self.u_cmd, self.ref = 0.0, -1
        phi_c, delta_c = self.pend.counts()
        self.ref_phi, self.ref_delta = reference_angle(phi_c * self.res), reference_angle(delta_c * self.res)
        self.eq = _eq_name(self.ref_phi, self.ref_delta)
        self.last_contact = now
        self.armed = True

    def disarm(self) -> None:
        self._stop_output()
        if self.running:
            self._finish(1, 0)

    def estop(self, code: int = 1, message: str = "") -> None:
        """Latch the e-stop: output 0, disarmed, until RESET."""
        self._stop_output()
        if not self.fault:
            self.fault = code
            self.events.append((code, message or P.FAULTS.get(code, "fault")))
        if self.running:
            self._finish(2, code)

    def disconnect(self) -> None:
        """The transport says the host is gone: armed (or running), latch fault 5; else nothing."""
        if self.armed or self.running:
            self.estop(5, "host disconnected")

    def hello(self) -> None:
        """HELLO starts a session: disarm (a running experiment ends, reason 1), forget the
        controller and the last SET_VOLTAGE; latches and the experiment buffer are kept."""
        self.disarm()
        self.controller = None
        self.ref = -1

    def reset(self) -> None:
        """Clear latched faults (the device stays disarmed)."""
        if self.running:
            raise DeviceError(7, "RESET refused: an experiment is running")
        self.fault = 0
        self.watchdog_latched = False

    def set_voltage(self, u: float, ref: int = -1) -> None:
        """SET_VOLTAGE: checks in the order 5, 4, 3, 7, 6; refused for its value (5, 6) it also
        sets the commanded output to 0."""
        if not math.isfinite(u):
            self.u_cmd = 0.0
            raise DeviceError(5, "SET_VOLTAGE: value not finite; output set to 0")
        if self.fault:
            raise DeviceError(4, f"SET_VOLTAGE refused: fault latched ({P.FAULTS[self.fault]})")
        if not self.armed:
            raise DeviceError(3, "SET_VOLTAGE refused: not armed")
        if self.running and self.exp.kind != "host_loop":
            raise DeviceError(7, "SET_VOLTAGE refused: an experiment is running")
        if abs(u) > self.u_limit:
            self.u_cmd = 0.0
            raise DeviceError(6, f"SET_VOLTAGE: {u:g} V outside +-{self.u_limit:g} V; output set to 0")
        self.u_cmd, self.ref = _f32(u), int(ref)

    def load_controller(self, A, B, C, D, y0, sample_time: float | None = None) -> None:
        if self.running:
            raise DeviceError(7, "LOAD_CONTROLLER refused: an experiment is running")
        if not all(np.all(np.isfinite(M)) for M in (A, B, C, D, y0)):
            raise DeviceError(5, "LOAD_CONTROLLER: matrices contain NaN or inf")
        self.controller = DiscreteController(np.array(A, float), np.array(B, float),
                                             np.array(C, float), np.array(D, float),
                                             np.array(y0, float), sample_time or 0.0)

    def start(self, exp: Experiment) -> None:
        """START (the layout, finiteness and values are checked by whoever built ``exp``):
        checks 7, 4, 3, then the device's limits (6), the controller (8), the equilibrium (9)."""
        if self.running:
            raise DeviceError(7, "START refused: an experiment is running")
        if self.fault:
            raise DeviceError(4, f"START refused: fault latched ({P.FAULTS[self.fault]}); RESET, ARM")
        if not self.armed:
            raise DeviceError(3, "START refused: not armed")
        self.check_limits(exp.sample_time, exp.n_samples)
        if exp.kind == "closed_loop":
            if self.controller is None:
                raise DeviceError(8, "START refused: closed loop without a loaded controller")
            exp.controller = self.controller
        phi_c, delta_c = self.pend.counts()
        phi_e, delta_e = EQUILIBRIA[exp.equilibrium]
        window = min(START_WINDOW, self.angle_limit)
        if abs(phi_c * self.res - phi_e) > window or abs(delta_c * self.res - delta_e) > window:
            raise DeviceError(9, f"START refused: the pendulum is not within {window} rad of "
                                 f"{exp.equilibrium} (phi = {phi_c * self.res:.3f}, delta = "
                                 f"{delta_c * self.res:.3f} rad)")
        self.exp, self.k, self.buffer, self.ended = exp, 0, [], None
        self.eq = exp.equilibrium
        self.ref_phi, self.ref_delta = phi_e, delta_e
        self.xk = np.zeros(self.controller.nstates) if exp.kind == "closed_loop" else None
        if exp.kind == "host_loop":
            self.u_cmd, self.ref = 0.0, -1
        self.pend.set_sample_time(exp.sample_time)

    def check_limits(self, sample_time: float, n_samples: int) -> None:
        """NAK 6 unless min_sample_time <= sample_time and 2 <= n_samples <= buffer_samples."""
        if sample_time < self.min_ts:
            raise DeviceError(6, f"START: sample time {sample_time} s below {self.min_ts} s")
        if not 2 <= n_samples <= self.buffer_samples:
            raise DeviceError(6, f"START: {n_samples} samples outside [2, {self.buffer_samples}] "
                                 f"(the buffer)")

    def stop(self) -> None:
        if self.running:
            self._stop_output()
            self._finish(1, 0)

    def place(self, equilibrium: str) -> None:
        if not self.simulated:
            raise DeviceError(10, "SIM_PLACE: not a simulated device")
        if self.running:
            raise DeviceError(7, "SIM_PLACE refused: an experiment is running")
        if self.armed:
            raise DeviceError(11, "SIM_PLACE refused while armed: DISARM first")
        self.pend.place(equilibrium)

    def resend(self, k0: int, count: int):
        """Samples k0 .. k0 + count - 1 of the current or last experiment (those it has):
        NAK 6 for count outside 1 .. RESEND_MAX or k0 beyond the samples buffered."""
        if not 1 <= count <= RESEND_MAX:
            raise DeviceError(6, f"RESEND: count {count} outside 1 .. {RESEND_MAX}")
        if k0 >= len(self.buffer):
            raise DeviceError(6, f"RESEND: sample {k0} not in the buffer ({len(self.buffer)} samples)")
        return self.buffer[k0:k0 + count]

    def _end(self, reason: int, fault: int) -> None:
        self.ended = _End(len(self.buffer), reason, fault)
        self.exp = None
        self._pending = None
        self.armed = False
        self.u_cmd = 0.0
        self.pend.set_sample_time(self.idle_ts)

    def pop_end(self):
        e, self.ended = self.ended, None
        return e

    # ----- one period -----
    def tick(self, now: float) -> P.Sample:
        """One sample period at watchdog-clock time ``now`` [s]; returns the sample."""
        self._in_tick = True
        try:
            return self._tick(now)
        finally:
            self._in_tick = False

    def _tick(self, now: float) -> P.Sample:
        exp = self.exp
        if (self.armed and self.last_contact is not None and now is not None
                and now - self.last_contact > self.watchdog):
            self.watchdog_latched = True
            self.armed = False
            self.u_cmd = 0.0
            self.events.append((3, f"watchdog: host silent for {now - self.last_contact:.3f} s "
                                   f"(limit {self.watchdog} s)"))
            if exp is not None:
                self._end(2, 3)
        phi_c, delta_c = self.pend.counts()
        fault_now = self.fault
        if self.armed:
            dphi, ddelta = phi_c * self.res - self.ref_phi, delta_c * self.res - self.ref_delta
            if abs(dphi) > self.angle_limit or abs(ddelta) > self.angle_limit:
                self.estop(2, f"angle limit: |phi - phi_eq| = {abs(dphi):.3f} rad, |delta - delta_eq| "
                              f"= {abs(ddelta):.3f} rad > {self.angle_limit} rad")
        exp_k = self.k if exp is not None else -1
        u, d, clamped = 0.0, 0.0, False
        if self.armed and not self.fault:
            if exp is None:
                u = self.u_cmd
            elif exp.kind == "closed_loop":
                c = exp.controller
                e = np.array([delta_c * self.res, phi_c * self.res]) - c.y0
                with np.errstate(all="ignore"):      # a diverging controller is caught below
                    uc = (float((c.C @ self.xk)[0] + (c.D @ e)[0]) if c.nstates
                          else float((c.D @ e)[0]))
                    if math.isfinite(uc):
                        self.xk = c.A @ self.xk + c.B @ e
                if not math.isfinite(uc):
                    self.estop(4, f"controller output {uc} at sample {self.k} (not finite)")
                else:
                    d = disturbance(exp, self.k)
                    u = uc + d
            elif exp.kind == "host_loop":
                d = disturbance(exp, self.k)
                u = self.u_cmd + d
            else:
                u = waveform(exp, self.k)
            if not self.armed:
                u, d = 0.0, 0.0
        if abs(u) > self.u_limit:
            u, clamped = math.copysign(self.u_limit, u), True
        u = _f32(u)
        i = self.pend.apply(u)
        flags = ((P.FLAG["armed"] if self.armed else 0) | (P.FLAG["estop"] if self.fault else 0)
                 | (P.FLAG["watchdog"] if self.watchdog_latched else 0)
                 | (P.FLAG["running"] if exp_k >= 0 else 0) | (P.FLAG["clamped"] if clamped else 0)
                 | (P.FLAG["host_loop"] if exp is not None and exp.kind == "host_loop" else 0)
                 | (P.FLAG["simulated"] if self.simulated else 0))
        fault_code = self.fault or (3 if self.watchdog_latched else 0) or fault_now
        s = P.Sample(self.tick_count, self.time, exp_k, self.ref, phi_c, delta_c, u, _f32(i), _f32(d),
                     flags, fault_code)
        self.last_u = u
        self.tick_count += 1
        self.time += self.sample_time if exp is None else exp.sample_time
        if exp_k >= 0:
            self.buffer.append(s)           # the sample of a fault (u = 0) is the recording's last
            self.k += 1
            if self._pending is not None:
                self._end(*self._pending)
            elif self.exp is exp and self.k >= exp.n_samples:
                self._end(0, 0)
            elif self.ended is not None:
                self.ended.n_samples = len(self.buffer)
        return s
