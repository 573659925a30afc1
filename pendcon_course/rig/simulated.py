"""The simulated rig: the reference rig driven in-process by the device logic.

The same :class:`~pendcon_course.rig.device.Device` as behind the emulator, called directly, so the
simulated rig and the emulator behave alike sample for sample. ``realtime=False`` (default) runs as
fast as possible: the simulated clock advances only in experiments, :meth:`SimulatedRig.wait` and
:meth:`SimulatedRig.read` (one sample per read), and the host can never be silent, so the watchdog
never trips. ``realtime=True`` paces the clock to the wall clock: the device catches up on every
call, and a host silent longer than the watchdog time trips it at the right sample.
"""
from __future__ import annotations

import math
import time

import numpy as np

from ..refrig import ReferenceRig
from . import protocol as P
from .base import Measurement, Rig, RigError, Status, measurement_from_sample
from .device import DEFAULT_ANGLE_LIMIT, DEFAULT_WATCHDOG, Device, DeviceError, SimulatedPendulum
from .experiment import Experiment, discretise
from .hostloop import HostLoopReport, check_latency, delay_margin

__all__ = ["SimulatedRig"]

_CATCH_UP_MAX = 2.0
"""[s] most simulated time a realtime catch-up runs (a longer idle gap is skipped at rest)."""


class SimulatedRig(Rig):
    """The reference rig behind the rig interface.

    Parameters
    ----------
    seed : seed of the reference rig's encoder jitter.
    realtime : pace the simulation to the wall clock.
    rig : a :class:`~pendcon_course.refrig.ReferenceRig` (hidden effect, deviations) to use instead.
    """

    def __init__(self, seed: int = 0, realtime: bool = False, rig: ReferenceRig | None = None,
                 idle_sample_time: float = 1e-3):
        self.seed = seed
        self.realtime = bool(realtime)
        self._refrig = rig
        self.idle_ts = idle_sample_time
        self.dev: Device | None = None
        self.url = f"sim://reference-rig?seed={seed}" + ("&realtime" if realtime else "")
        self._last = None

    # ----- lifecycle -----
    def open(self):
        rig = self._refrig or ReferenceRig(seed=self.seed)
        self.dev = Device(SimulatedPendulum(rig, self.idle_ts), self.idle_ts)
        self._t0 = time.monotonic()
        self._last = self.dev.tick(self._now())
        self._last_wall = time.monotonic()
        return self

    def close(self):
        if self.dev is not None:
            self.dev.disarm()
            self.dev = None

    def _need(self) -> Device:
        if self.dev is None:
            raise RigError("the simulated rig is not open (use 'with connect() as rig:' or .open())")
        return self.dev

    def _now(self):
        return (time.monotonic() - self._t0) if self.realtime else None

    def _catch_up(self):
        """Realtime: simulate idle periods up to the wall clock (watchdog on the sample's time)."""
        dev = self._need()
        if not self.realtime:
            return
        wall = time.monotonic() - self._t0
        if wall - dev.time > _CATCH_UP_MAX:
            dev.time = wall - _CATCH_UP_MAX
        while dev.time + dev.sample_time <= wall:
            self._last = dev.tick(dev.time)
            self._last_wall = time.monotonic()

    def _contact(self):
        self._catch_up()
        self.dev.contact(self._now() if self.realtime else 0.0)

    def _do(self, fn, *a):
        try:
            return fn(*a)
        except DeviceError as exc:
            raise RigError(str(exc)) from None

    # ----- primitives -----
    def info(self) -> P.Info:
        return self._need().info()

    def arm(self, watchdog=DEFAULT_WATCHDOG, u_limit=None, angle_limit=DEFAULT_ANGLE_LIMIT):
        self._contact()
        self._do(self.dev.arm, self._now() if self.realtime else 0.0, watchdog, u_limit, angle_limit)
        self.u_limit, self.angle_limit, self.watchdog = self.dev.u_limit, angle_limit, watchdog

    def disarm(self):
        self._contact()
        self.dev.disarm()

    def estop(self):
        self._need().estop(1)

    def reset(self):
        self._contact()
        self._do(self.dev.reset)

    def write(self, u):
        self._contact()
        u = self._check_u(u)
        self._do(self.dev.set_voltage, u, -1)

    def read(self) -> Measurement:
        dev = self._need()
        if self.realtime:
            self._contact()
        else:
            self._last = dev.tick(None)
            self._last_wall = time.monotonic()
        age = time.monotonic() - self._last_wall if self.realtime else 0.0
        return measurement_from_sample(self._last, dev.res, age)

    def wait(self, seconds: float) -> None:
        """Let ``seconds`` [s] of rig time pass (sleeping in realtime mode)."""
        dev = self._need()
        if self.realtime:
            time.sleep(seconds)
            self._catch_up()
            return
        for _ in range(int(round(seconds / dev.sample_time))):
            self._last = dev.tick(None)

    def _pass(self, seconds: float) -> None:
        self.wait(seconds)

    def place(self, equilibrium: str) -> None:
        """Put the simulated pendulum at rest at ``equilibrium`` (simulation only; the device
        refuses it while armed, so an armed rig is disarmed first)."""
        self._contact()
        self.dev.disarm()
        self._do(self.dev.place, equilibrium)

    def status(self) -> Status:
        dev = self._need()
        return Status(dev.armed, P.FAULTS[dev.fault], dev.watchdog_latched, dev.running)

    # ----- experiments -----
    def _prepare(self, exp: Experiment):
        dev = self._need()
        self._contact()
        if exp.equilibrium != "down-down" or exp.kind in ("closed_loop", "host_loop"):
            dev.disarm()                  # the device refuses SIM_PLACE while armed
            self._do(dev.place, exp.equilibrium)
        # ARM right before START: it takes the angle reference where the pendulum is now
        self._do(dev.arm, self._now() if self.realtime else 0.0, self.watchdog, self.u_limit,
                 self.angle_limit)
        if exp.kind == "closed_loop":
            c = exp.controller
            self._do(dev.load_controller, c.A, c.B, c.C, c.D, c.y0, c.sample_time)
        self._do(dev.start, exp)

    def _execute(self, exp: Experiment, sink):
        dev = self._need()
        self._prepare(exp)
        batch = []
        t_wall0 = time.monotonic()
        chunk = max(1, int(0.01 / exp.sample_time))
        while True:
            s = dev.tick(self._now() if self.realtime else None)
            self._last = s
            if s.k >= 0:
                batch.append(s)
            if len(batch) >= chunk or not dev.running:
                sink(batch)
                batch = []
                if self.realtime:
                    lag = s.k * exp.sample_time - (time.monotonic() - t_wall0)
                    if lag > 0:
                        time.sleep(lag)
                    dev.contact(self._now())
            if not dev.running:
                break
        self._last_wall = time.monotonic()
        end = dev.pop_end()
        fault = None
        if end.reason == 2 or dev.events:
            fault = "; ".join(m for _, m in dev.events) or P.FAULTS.get(end.fault, "fault")
            dev.events.clear()
        elif end.reason == 1:
            fault = "stopped by the host"
        return end.n_samples, fault

    def host_loop(self, controller, duration: float, sample_time: float = 1e-2,
                  equilibrium: str = "down-down", name: str | None = None, path=None,
                  disturbance: float = 0.0, d_start: float = 0.0, max_latency: float | None = None,
                  **kw) -> HostLoopReport:
        """Close the loop in Python: each sample's command is applied at the next sample.

        ``controller``: a continuous StateSpace K (u = K y; its delay margin decides) or a callable
        ``f(t, y) -> u`` with ``max_latency`` [s] the loop tolerates. The in-process rig's round
        trip is the controller's compute time.
        """
        dev = self._need()
        step, dm, crossovers = _host_controller(controller, sample_time, equilibrium, max_latency)
        rtts = []
        for _ in range(20):
            t0 = time.perf_counter()
            step(0.0, np.zeros(2), probe=True)
            rtts.append(time.perf_counter() - t0)
        check = check_latency(rtts, sample_time, dm, crossovers)
        report = HostLoopReport(check)
        if not check.accepted:
            raise RigError(check.reason)
        exp = Experiment("host_loop", duration, sample_time, disturbance=disturbance,
                         d_start=d_start, equilibrium=equilibrium)
        ks, refs = [], []
        misses = [0]

        def execute(exp_, sink):
            self._prepare(exp_)
            while dev.running:
                s = dev.tick(self._now() if self.realtime else None)
                self._last = s
                if s.k < 0:
                    continue
                ks.append(s.k)
                refs.append(s.ref)
                if s.k > 0 and s.ref < s.k - 1:
                    misses[0] += 1
                sink([s])
                if not dev.running:
                    break
                y = np.array([s.delta, s.phi]) * dev.res
                t0 = time.perf_counter()
                u = step(s.k * exp_.sample_time, y)
                if self.realtime and time.perf_counter() - t0 > exp_.sample_time:
                    misses[0] += 1
                if not (isinstance(u, (int, float, np.floating)) and math.isfinite(u)):
                    dev.estop(4, f"host controller output {u!r} at sample {s.k} (not finite)")
                    continue
                u = max(-dev.u_limit, min(dev.u_limit, float(u)))
                self._do(dev.set_voltage, u, s.k)
            end = dev.pop_end()
            fault = ("; ".join(m for _, m in dev.events) or "fault") if end.reason == 2 else None
            dev.events.clear()
            return end.n_samples, fault

        rec = self.run(exp, path, controller_name=name or "host_loop", executor=execute, **kw)
        return report.finish(rec, ks, refs, sample_time, misses[0])


def _host_controller(controller, sample_time, equilibrium, max_latency):
    """(step(t, y) -> u, delay margin [s], crossovers) for a StateSpace or a callable."""
    import control as ct
    from ..mechanics import EQUILIBRIA
    phi_e, delta_e = EQUILIBRIA[equilibrium]
    y0 = np.array([delta_e, phi_e])
    if isinstance(controller, ct.StateSpace) or hasattr(controller, "A"):
        dm, crossovers = delay_margin(controller, equilibrium=equilibrium)
        Kd = discretise(controller, sample_time, equilibrium)
        x = [np.zeros(Kd.nstates)]

        def step(t, y, probe=False):
            e = np.asarray(y) - (0 if probe else y0)
            u = float((Kd.C @ x[0])[0] + (Kd.D @ e)[0]) if Kd.nstates else float((Kd.D @ e)[0])
            if not probe:
                x[0] = Kd.A @ x[0] + Kd.B @ e
            return u
        return step, dm, crossovers
    if callable(controller):
        if max_latency is None:
            raise ValueError("a callable host-loop controller needs max_latency [s] (the loop delay "
                             "it tolerates); give a StateSpace K to have it computed")
        dm = 2.0 * float(max_latency)

        def step(t, y, probe=False):
            if probe:
                return 0.0
            return controller(t, np.asarray(y) - y0)
        return step, dm, []
    raise ValueError(f"controller must be a StateSpace or a callable f(t, y) -> u, got "
                     f"{type(controller).__name__}")
