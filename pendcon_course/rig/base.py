"""The one interface of every rig (simulated, real over a serial link or socket, replayed).

A :class:`Rig` is a context manager. ``arm`` / ``disarm`` / ``estop`` / ``reset``, ``write(u)``,
``read()`` (the newest :class:`Measurement` and its age) and the experiments ``step``, ``sine``,
``chirp``, ``free``, ``closed_loop`` (the controller runs on the device) and ``host_loop`` (it runs
in Python, for slow loops only) -- each experiment streams to a CONTRACT CSV file as it runs and
returns a :class:`Recording`. A fault (e-stop, angle limit, watchdog, disconnect, an exception in
user code) leaves the file valid and marked ``complete: false`` with the ``fault``.

Safety on the host, in front of the device's own: ``write`` refuses NaN and |u| above ``u_limit``;
each experiment checks the angle limit on every sample it receives and e-stops the device.

Examples
--------
>>> from pendcon_course.rig import connect
>>> with connect() as rig:                       # the simulated rig, as fast as possible
...     rec = rig.step(1.0, duration=0.2, path=None)
>>> rec.complete, len(rec.record), rec.record.experiment
(True, 200, 'step')
"""
from __future__ import annotations

import abc
import datetime
import math
import os
import tempfile
import warnings
from dataclasses import dataclass, field

from .. import dataio
from . import protocol as P
from .device import DEFAULT_ANGLE_LIMIT, DEFAULT_WATCHDOG
from .experiment import Experiment, discretise
from .recorder import Recorder

__all__ = ["Rig", "Measurement", "Recording", "RigError", "RigFault", "RigWarning", "Status"]


class RigError(RuntimeError):
    """The rig refused a command or cannot be reached (one-line message)."""


class RigFault(RigError):
    """An experiment ended early because of a fault; ``recording`` holds what was recorded."""

    def __init__(self, message, recording=None):
        super().__init__(message)
        self.recording = recording


class RigWarning(UserWarning):
    """An experiment stopped early (the recording is kept, marked incomplete)."""


@dataclass
class Measurement:
    """The newest measurement: t [s] device clock, phi, delta [rad], i [A], u [V] applied, d [V],
    age [s] since the host received it, k (experiment sample index, -1 outside), flags."""

    t: float
    phi: float
    delta: float
    i: float
    u: float
    d: float
    age: float
    k: int = -1
    flags: int = 0
    fault: str = "none"

    @property
    def armed(self) -> bool:
        return bool(self.flags & P.FLAG["armed"])

    @property
    def estopped(self) -> bool:
        return bool(self.flags & P.FLAG["estop"])

    @property
    def watchdog(self) -> bool:
        return bool(self.flags & P.FLAG["watchdog"])


@dataclass
class Status:
    """armed, the latched fault (``"none"`` if none), watchdog latched, experiment running."""

    armed: bool
    fault: str
    watchdog: bool
    running: bool


@dataclass
class Recording:
    """What an experiment left: the file, whether it finished, the fault, and its sample count."""

    path: str
    complete: bool
    fault: str | None
    n_samples: int
    info: dict = field(default_factory=dict)

    @property
    def record(self) -> dataio.Record | None:
        """The file read back by :func:`pendcon_course.dataio.load` (None below 2 samples)."""
        if self.n_samples < 2:
            return None
        return dataio.load(self.path)


def measurement_from_sample(s: P.Sample, res: float, age: float) -> Measurement:
    return Measurement(s.t, s.phi * res, s.delta * res, s.i, s.u, s.d, age, s.k, s.flags,
                       P.FAULTS.get(s.fault, f"fault {s.fault}"))


class Rig(abc.ABC):
    """The interface of every rig. Units: s, rad, V, A.

    Subclasses implement the primitives (``open`` ... ``_execute``); the experiments, recording and
    host-side safety are here, shared by all.
    """

    url = "?"
    u_limit = 10.0
    angle_limit = DEFAULT_ANGLE_LIMIT
    watchdog = DEFAULT_WATCHDOG

    # ----- context manager -----
    def __enter__(self):
        self.open()
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    # ----- primitives -----
    @abc.abstractmethod
    def open(self) -> "Rig":
        """Connect and start a session: the device is disarmed (the simulated rig boots afresh; a
        device over the wire keeps its latches across connections: ``reset()`` then ``arm()``)."""

    @abc.abstractmethod
    def close(self) -> None:
        """Output 0, disarm and disconnect (safe to call twice)."""

    @abc.abstractmethod
    def arm(self, watchdog: float = DEFAULT_WATCHDOG, u_limit: float | None = None,
            angle_limit: float = DEFAULT_ANGLE_LIMIT) -> None:
        """Enable the output. ``watchdog`` [s]: host silence that zeroes the output and latches;
        ``u_limit`` [V] clamp; ``angle_limit`` [rad] largest deviation from the equilibrium."""

    @abc.abstractmethod
    def disarm(self) -> None:
        """Output 0, disabled (not latched)."""

    @abc.abstractmethod
    def estop(self) -> None:
        """Emergency stop: output 0, latched until :meth:`reset`."""

    @abc.abstractmethod
    def reset(self) -> None:
        """Clear a latched e-stop / fault; the rig stays disarmed."""

    @abc.abstractmethod
    def write(self, u: float) -> None:
        """Set the amplifier voltage u [V] (armed, no experiment running)."""

    @abc.abstractmethod
    def read(self) -> Measurement:
        """The newest measurement and its age."""

    @abc.abstractmethod
    def status(self) -> Status:
        """The device's state."""

    @abc.abstractmethod
    def _execute(self, exp: Experiment, sink) -> tuple[int, str | None]:
        """Run ``exp`` on the device, calling ``sink(samples)`` with every sample in order (k = 0, 1,
        ...); return (samples the device recorded, fault text or None)."""

    # ----- host-side safety -----
    def _check_u(self, u) -> float:
        try:
            u = float(u)
        except (TypeError, ValueError):
            raise ValueError(f"u must be a number of volts, got {u!r}") from None
        if not math.isfinite(u):
            raise ValueError(f"u must be finite, got {u!r} (refused; output left at 0)")
        if abs(u) > self.u_limit:
            raise ValueError(f"u = {u:g} V outside +-{self.u_limit:g} V (refused)")
        return u

    def _pass(self, seconds: float) -> None:
        """Let ``seconds`` of rig time pass (real time on a device)."""
        import time
        time.sleep(seconds)

    def settle(self, equilibrium: str = "down-down", timeout: float = 60.0, still: float = 0.2,
               window: float = 0.1) -> Measurement:
        """Wait until the pendulum rests (both encoders within one count for ``still`` [s]) within
        ``window`` [rad] of ``equilibrium``; RigError after ``timeout`` [s] of rig time.

        A simulated device is put at exact rest instead (SIM_PLACE): its recordings start from rest
        as the model's simulations do, where a real pendulum stops anywhere in its stiction band.
        """
        from ..mechanics import EQUILIBRIA
        if self.info().capabilities & 1 and hasattr(self, "place"):
            self.place(equilibrium)
            return self.read()
        phi_e, delta_e = EQUILIBRIA[equilibrium]
        res = self._res()
        step = 0.01
        m = self.read()
        ref, quiet, waited = m, 0.0, 0.0
        while waited <= timeout:
            self._pass(step)
            waited += step
            m = self.read()
            if abs(m.phi - ref.phi) <= 1.5 * res and abs(m.delta - ref.delta) <= 1.5 * res:
                quiet += step
            else:
                ref, quiet = m, 0.0
            if (quiet >= still and abs(m.phi - phi_e) <= window
                    and abs(m.delta - delta_e) <= window):
                return m
        raise RigError(f"the pendulum is not at rest at {equilibrium} after {timeout:g} s "
                       f"(phi = {m.phi:.3f} rad, delta = {m.delta:.3f} rad)")

    # ----- experiments -----
    def run(self, exp: Experiment, path=None, controller_name: str | None = None, callback=None,
            description: str | None = None, strict: bool = False, executor=None,
            settle: bool = True) -> Recording:
        """Run an experiment and record it to ``path`` (``None``: a new temporary folder).

        ``settle``: first wait until the pendulum rests (experiments at down-down start from rest).
        ``callback(measurements)`` is called with each batch of new samples (live display); an
        exception in it stops the experiment safely (e-stop), marks the file and is re-raised.
        A device fault ends the experiment: the file is kept, marked incomplete; a
        :class:`RigWarning` says why (``strict=True`` raises :class:`RigFault` instead).
        """
        if settle and exp.equilibrium == "down-down":
            self.settle("down-down")          # experiments start from rest
        if path is None:
            path = os.path.join(tempfile.mkdtemp(prefix="pendcon-rig-"), f"{exp.csv_experiment}.csv")
        meta = exp.metadata()
        if exp.csv_experiment == "closed_loop":
            meta["controller"] = controller_name or (exp.controller.name if exp.controller else "K")
        meta["description"] = description or f"recorded on {self.url}"
        meta["rig"] = self.url
        meta["started"] = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
        meta["samples"] = exp.n_samples
        rec = Recorder(path, meta)
        res = self._res()

        def sink(samples):
            for s in samples:
                rec.write(s.u, s.phi * res, s.delta * res, s.i, s.d)
            if callback is not None and samples:
                callback([measurement_from_sample(s, res, 0.0) for s in samples])

        try:
            n, fault = (executor or self._execute)(exp, sink)
        except BaseException as exc:  # noqa: BLE001 - safe the rig, keep the file, re-raise
            self._safe_after_exception()
            text = f"{type(exc).__name__} in user code or host: {exc}".strip()
            if isinstance(exc, RigError):
                text = str(exc)
            rec.fail(text)
            raise
        if fault is None and rec.n == exp.n_samples:
            rec.finish()
        else:
            fault = fault or f"recorded {rec.n} of {exp.n_samples} samples"
            rec.fail(fault)
        recording = Recording(rec.path, rec.complete, rec.fault, rec.n,
                              {"expected": exp.n_samples, "device_samples": n})
        if not rec.complete:
            msg = f"{exp.kind} stopped early: {fault}; {rec.n} samples kept in {rec.path}"
            if strict:
                raise RigFault(msg, recording)
            warnings.warn(msg, RigWarning, stacklevel=3)
        return recording

    def _safe_after_exception(self) -> None:
        try:
            self.estop()
        except Exception:  # noqa: BLE001 - the link may be gone; the device's watchdog covers it
            pass

    def _res(self) -> float:
        return 2 * math.pi / self.info().counts_per_rev

    @abc.abstractmethod
    def info(self) -> P.Info:
        """What the device says about itself."""

    def step(self, amplitude: float, duration: float, sample_time: float = 1e-3, t_step: float = 0.0,
             path=None, equilibrium: str = "down-down", **kw) -> Recording:
        """A voltage step of ``amplitude`` [V] at ``t_step`` [s] from rest."""
        return self.run(Experiment("step", duration, sample_time, amplitude=amplitude, t_step=t_step,
                                   equilibrium=equilibrium), path, **kw)

    def sine(self, amplitude: float, frequency: float, duration: float, sample_time: float = 5e-5,
             path=None, equilibrium: str = "down-down", **kw) -> Recording:
        """u = amplitude sin(frequency t) [V], frequency [rad/s]."""
        return self.run(Experiment("sine", duration, sample_time, amplitude=amplitude,
                                   frequency=frequency, equilibrium=equilibrium), path, **kw)

    def chirp(self, amplitude: float, w0: float, w1: float, duration: float,
              sample_time: float = 1e-4, path=None, equilibrium: str = "down-down",
              **kw) -> Recording:
        """A logarithmic chirp from w0 to w1 [rad/s] over ``duration`` [s]."""
        return self.run(Experiment("chirp", duration, sample_time, amplitude=amplitude, w0=w0, w1=w1,
                                   equilibrium=equilibrium), path, **kw)

    def free(self, duration: float, sample_time: float = 1e-3, path=None,
             equilibrium: str = "down-down", **kw) -> Recording:
        """Record with u = 0."""
        return self.run(Experiment("free", duration, sample_time, equilibrium=equilibrium), path,
                        **kw)

    def closed_loop(self, K, duration: float, name: str | None = None, disturbance: float = 0.0,
                    d_start: float = 0.0, sample_time: float = 1e-3, equilibrium: str = "up-up",
                    path=None, **kw) -> Recording:
        """Run ``u = K y`` on the device (K discretised at ``sample_time``, Tustin) with the input
        disturbance ``disturbance`` [V] from ``d_start`` [s]."""
        name = name or getattr(K, "name", None) or "K"
        Kd = discretise(K, sample_time, equilibrium, name)
        exp = Experiment("closed_loop", duration, sample_time, disturbance=disturbance,
                         d_start=d_start, equilibrium=equilibrium, controller=Kd)
        return self.run(exp, path, controller_name=name, **kw)
