"""The real rig (or its emulator) over the wire protocol: a serial device or ``socket://host:port``.

pyserial's :func:`serial.serial_for_url` opens both, so USB-serial and TCP are one code path. A
reader thread parses the stream (resynchronising after damage), keeps the newest measurement, feeds
the device's watchdog with a heartbeat every :data:`HEARTBEAT` seconds and answers the commands'
waiters. Commands are acknowledged; an unanswered one is sent again with the same sequence number
(the device executes it once). An experiment's samples are numbered: a sample lost on the link is
fetched again from the device's buffer (RESEND), so the recording has every sample the device took.
"""
from __future__ import annotations

import math
import select
import threading
import time

import numpy as np

from . import protocol as P
from .base import Measurement, Rig, RigError, Status, measurement_from_sample
from .device import DEFAULT_ANGLE_LIMIT, DEFAULT_WATCHDOG
from .experiment import Experiment
from .hostloop import HostLoopReport, check_latency

__all__ = ["SerialRig", "HEARTBEAT"]

HEARTBEAT = 0.01
"""[s] period of the host's heartbeat (the default watchdog is ten of them)."""
_RESEND_CHUNK = 100


class SerialRig(Rig):
    """A rig behind the binary protocol of ``docs/rig-protocol.md``.

    Parameters
    ----------
    url : serial device (``/dev/ttyUSB0``, ``COM3``) or ``socket://127.0.0.1:PORT``.
    baudrate : [bit/s] (serial devices).
    timeout : [s] to wait for each command's answer (sent up to ``retries`` + 1 times).
    silence : [s] without any frame from the device after which it is considered lost.
    """

    def __init__(self, url: str, baudrate: int = 921600, timeout: float = 2.0, retries: int = 3,
                 silence: float = 1.0):
        self.url = url
        self.baudrate = baudrate
        self.timeout = float(timeout)
        self.retries = int(retries)
        self.silence = float(silence)
        self.port = None
        self._info = None
        self._lock = threading.Lock()         # serialises writes and shared state
        self._cv = threading.Condition(self._lock)
        self._seq = 0
        self._hello_seq = None
        self._replies = {}
        self._pending = set()
        self._samples = {}
        self._end = None
        self._pong = {}
        self._last = None
        self._last_wall = 0.0
        self._last_rx = 0.0
        self._last_tx = 0.0
        self._error = None
        self._events = []
        self._stop = threading.Event()
        self._thread = None
        self._on_sample = None
        self.reader = P.FrameReader()

    # ----- link -----
    def open(self):
        import serial
        try:
            self.port = serial.serial_for_url(self.url, baudrate=self.baudrate, timeout=0.002,
                                              write_timeout=self.timeout)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise RigError(f"{self.url}: cannot open ({exc})") from None
        self._stop.clear()
        self._error = None
        self._last_rx = time.monotonic()
        self._thread = threading.Thread(target=self._reader, name=f"rig-reader {self.url}",
                                        daemon=True)
        self._thread.start()
        self._hb = threading.Thread(target=self._heartbeat, name=f"rig-heartbeat {self.url}",
                                    daemon=True)
        self._hb.start()
        try:
            r = self._command(P.HELLO)
        except RigError as exc:
            self.close()
            raise RigError(f"{self.url}: {exc}") from None
        try:
            self._info = P.unpack_info(r)
        except P.ProtocolError as exc:
            self.close()
            raise RigError(f"{self.url}: bad INFO from the device ({exc})") from None
        if self._info.version != P.PROTOCOL_VERSION:     # protocol section 8: never guess
            self.close()
            raise RigError(f"{self.url}: device speaks protocol version {self._info.version}, this "
                           f"host version {P.PROTOCOL_VERSION}; not armed, disconnected")
        self.u_limit = self._info.u_max
        return self

    def close(self):
        if self.port is None:
            return
        if self._error is None:
            try:
                self._send(P.DISARM)
            except Exception:  # noqa: BLE001 - closing anyway
                pass
        self._stop.set()
        for th in (self._thread, getattr(self, "_hb", None)):
            if th is not None:
                th.join(timeout=2.0)
        try:
            self.port.close()
        except Exception:  # noqa: BLE001
            pass
        self.port = None

    def _send(self, msg_type, payload=b"", seq=None, track=False) -> int:
        with self._lock:
            if self._error is not None:
                raise RigError(f"{self.url}: {self._error}")
            if seq is None:
                self._seq = (self._seq + 1) & 0xFFFF
                seq = self._seq
            if track:
                self._pending.add(seq)      # only answers to commands waited for are kept
            frame = P.encode(msg_type, seq, payload)
            try:
                self.port.write(frame)
            except Exception as exc:  # noqa: BLE001 - any link failure is a disconnect
                self._error = f"disconnected while sending ({exc})"
                self._cv.notify_all()
                raise RigError(f"{self.url}: {self._error}") from None
            self._last_tx = time.monotonic()
            return seq

    def _reader(self):
        port = self.port
        fd = getattr(port, "_socket", None)
        if fd is None and hasattr(port, "fileno"):
            try:
                fd = port.fileno()
            except Exception:  # noqa: BLE001 - a handler without a file descriptor: poll
                fd = None
        port.timeout = 0          # non-blocking reads; waiting happens in select
        while not self._stop.is_set():
            try:
                if fd is not None:
                    select.select([fd], [], [], HEARTBEAT / 2)
                else:
                    time.sleep(0.0005)
                data = port.read(8192)
            except Exception as exc:  # noqa: BLE001 - serial and socket errors alike
                with self._lock:
                    if not self._stop.is_set():
                        self._error = f"disconnected ({exc})"
                    self._cv.notify_all()
                return
            now = time.monotonic()
            if data:
                self.reader.feed(data)
                for f in self.reader.frames():
                    self._dispatch(f, now)

    def _heartbeat(self):
        """Keep the device's watchdog fed while the link is up (own thread: never behind parsing)."""
        while not self._stop.wait(HEARTBEAT / 2):
            if time.monotonic() - self._last_tx >= HEARTBEAT:
                try:
                    self._send(P.HEARTBEAT)
                except RigError:
                    return

    def _dispatch(self, f: P.Frame, now: float):
        with self._lock:
            self._last_rx = now
            if f.type == P.SAMPLE:
                try:
                    s = P.unpack_sample(f.payload)
                except P.ProtocolError:
                    return
                # the newest measurement is the one with the newest device tick: a SAMPLE that arrives
                # late (answering a RESEND after the experiment ended) must not pose as the newest
                if self._last is None or ((s.tick - self._last.tick) & 0xFFFFFFFF) < 0x80000000:
                    self._last, self._last_wall = s, now
                if s.k >= 0:
                    self._samples[s.k] = s
                    if self._on_sample is not None:
                        self._on_sample(s)
                self._cv.notify_all()
            elif f.type in (P.ACK, P.NAK, P.INFO):
                if f.type == P.INFO:
                    self._replies[("info",)] = (P.INFO, f.payload)
                elif len(f.payload) >= 2:
                    seq = f.payload[0] | (f.payload[1] << 8)
                    if seq in self._pending:
                        self._replies[seq] = (f.type, f.payload[2:])
                        if seq == self._hello_seq:      # HELLO refused (another host, bad frame)
                            self._replies[("info",)] = (f.type, f.payload[2:])
                self._cv.notify_all()
            elif f.type == P.EXP_END and len(f.payload) == 6:
                n = int.from_bytes(f.payload[:4], "little")
                self._end = (n, f.payload[4], f.payload[5])
                self._cv.notify_all()
            elif f.type == P.PONG and len(f.payload) == 12:
                t_host = float(np.frombuffer(f.payload[:8], "<f8")[0])
                self._pong[t_host] = now
                self._cv.notify_all()
            elif f.type == P.FAULT and len(f.payload) >= 5:
                self._events.append((f.payload[0], f.payload[5:].decode(errors="replace")))
                self._cv.notify_all()

    def _command(self, msg_type, payload=b"", timeout=None) -> bytes:
        """Send, wait for the ACK (returns its payload) or NAK (raises RigError); resend on
        silence with the same sequence number."""
        timeout = self.timeout if timeout is None else timeout
        seq = self._send(msg_type, payload, track=True)
        key = ("info",) if msg_type == P.HELLO else seq
        if msg_type == P.HELLO:
            self._hello_seq = seq
        try:
            return self._await(msg_type, payload, seq, key, timeout)
        finally:
            with self._lock:
                self._pending.discard(seq)
                self._replies.pop(key, None)

    def _await(self, msg_type, payload, seq, key, timeout) -> bytes:
        for attempt in range(self.retries + 1):
            deadline = time.monotonic() + timeout / (self.retries + 1)
            with self._cv:
                while key not in self._replies and self._error is None:
                    left = deadline - time.monotonic()
                    if left <= 0:
                        break
                    self._cv.wait(left)
                if key in self._replies:
                    typ, body = self._replies.pop(key)
                    if typ == P.NAK:
                        code = body[0] if body else 0
                        raise RigError(body[1:].decode(errors="replace")
                                       or P.ERRORS.get(code, f"error {code}"))
                    return body
                if self._error is not None:
                    raise RigError(f"{self.url}: {self._error}")
            if attempt < self.retries:
                self._send(msg_type, payload, seq=seq)
        raise RigError(f"{self.url}: no answer to {P.NAMES.get(msg_type, msg_type)} within "
                       f"{timeout:g} s")

    # ----- primitives -----
    def info(self) -> P.Info:
        if self._info is None:
            raise RigError(f"{self.url}: not open (use 'with connect(url) as rig:')")
        return self._info

    def arm(self, watchdog=DEFAULT_WATCHDOG, u_limit=None, angle_limit=DEFAULT_ANGLE_LIMIT):
        u_limit = self.info().u_max if u_limit is None else float(u_limit)
        self._command(P.ARM, P.pack_arm(watchdog, u_limit, angle_limit))
        self.u_limit, self.angle_limit, self.watchdog = u_limit, angle_limit, watchdog

    def disarm(self):
        self._command(P.DISARM)

    def estop(self):
        self._command(P.ESTOP, timeout=min(self.timeout, 1.0))

    def reset(self):
        self._command(P.RESET)

    def write(self, u):
        u = self._check_u(u)
        self._command(P.SET_VOLTAGE, P.pack_setv(u, -1))

    def read(self, timeout: float = 1.0, fresh: bool = False) -> Measurement:
        """The newest measurement; ``fresh=True`` waits for one taken after this call."""
        self.info()
        t_call = time.monotonic()
        deadline = t_call + timeout
        with self._cv:
            while ((self._last is None or (fresh and self._last_wall <= t_call))
                   and self._error is None and time.monotonic() < deadline):
                self._cv.wait(0.01)
            if self._last is None:
                raise RigError(f"{self.url}: no measurement received"
                               + (f" ({self._error})" if self._error else ""))
            return measurement_from_sample(self._last, 2 * math.pi / self._info.counts_per_rev,
                                           time.monotonic() - self._last_wall)

    def status(self) -> Status:
        m = self.read(fresh=True)
        return Status(m.armed, m.fault, m.watchdog, bool(m.flags & P.FLAG["running"]))

    def place(self, equilibrium: str) -> None:
        """Emulator only: put the simulated pendulum at rest at ``equilibrium`` (the device refuses
        SIM_PLACE while armed, so an armed rig is disarmed first)."""
        code = {v: k for k, v in P.EQUILIBRIA.items()}[equilibrium]
        if self.status().armed:
            self.disarm()
        self._command(P.SIM_PLACE, bytes([code]))

    def shutdown_emulator(self) -> None:
        """Ask the emulator to stop serving (emulator only)."""
        self._command(P.SHUTDOWN)

    def ping(self, n: int = 20, spacing: float = 0.002) -> list:
        """Round-trip times [s] of ``n`` PINGs."""
        out = []
        for _ in range(n):
            t = time.monotonic()
            self._send(P.PING, np.float64(t).tobytes())
            with self._cv:
                end = t + 0.5
                while t not in self._pong and self._error is None and time.monotonic() < end:
                    self._cv.wait(0.005)
                if t in self._pong:
                    out.append(self._pong.pop(t) - t)
            time.sleep(spacing)
        return out

    # ----- experiments -----
    def _prepare(self, exp: Experiment):
        st = self.status()
        if st.fault != "none" and st.fault != P.FAULTS[3]:
            raise RigError(f"{self.url}: fault latched ({st.fault}); call reset() then arm()")
        sim = bool(self.info().capabilities & 1)
        if sim and (exp.equilibrium != "down-down" or exp.kind in ("closed_loop", "host_loop")):
            self.place(exp.equilibrium)
        # ARM right before START: it takes the angle reference where the pendulum is now
        self.arm(self.watchdog, self.u_limit, self.angle_limit)
        if exp.kind == "closed_loop":
            c = exp.controller
            self._command(P.LOAD_CONTROLLER, P.pack_controller(c.A, c.B, c.C, c.D, c.y0))
        with self._lock:
            self._samples, self._end = {}, None
            self._events.clear()
        self._command(P.START_EXPERIMENT, P.pack_start(
            exp.kind, exp.equilibrium, exp.sample_time, exp.n_samples, exp.amplitude, exp.frequency,
            exp.w0, exp.w1, exp.t_step, exp.disturbance, exp.d_start, exp.duration))

    def _execute(self, exp: Experiment, sink, on_sample=None):
        res = 2 * math.pi / self.info().counts_per_rev
        from ..mechanics import EQUILIBRIA
        phi_e, delta_e = EQUILIBRIA[exp.equilibrium]
        self._prepare(exp)
        self._on_sample = on_sample
        next_k, n = 0, exp.n_samples
        gap_since, resend_rounds, host_stop = None, 0, None
        deadline = time.monotonic() + 3.0 * exp.duration + 10.0     # a device that never ends
        try:
            while True:
                if time.monotonic() > deadline:
                    try:
                        self._send(P.ESTOP)
                    except RigError:
                        pass
                    return next_k, (f"the experiment did not end within {3 * exp.duration + 10:.0f} s "
                                    f"(device sent no EXP_END); e-stop sent")
                with self._cv:
                    self._cv.wait(0.02)
                    batch = []
                    while next_k in self._samples:
                        batch.append(self._samples.pop(next_k))
                        next_k += 1
                    end, err, silent = self._end, self._error, time.monotonic() - self._last_rx
                    ahead = any(k > next_k for k in self._samples) if gap_since is None else True
                for s in batch:   # host-side angle check, again
                    if host_stop is None and s.flags & P.FLAG["armed"] and (
                            abs(s.phi * res - phi_e) > self.angle_limit
                            or abs(s.delta * res - delta_e) > self.angle_limit):
                        host_stop = f"angle limit seen by the host at sample {s.k}"
                        try:
                            self._command(P.ESTOP, timeout=0.5)
                        except RigError:
                            pass
                sink(batch)
                if err is not None:
                    return next_k, f"{err}: {next_k} samples received before"
                if silent > self.silence:
                    try:
                        self._send(P.ESTOP)
                    except RigError:
                        pass
                    return next_k, f"device silent for {silent:.2f} s (link lost)"
                target = end[0] if end is not None else None
                if target is not None and next_k >= target:
                    reason, fault = end[1], end[2]
                    if reason == 2 or fault:
                        msgs = "; ".join(m for _, m in self._events)
                        return target, host_stop or msgs or P.FAULTS.get(fault, f"fault {fault}")
                    if reason == 1:
                        return target, host_stop or "stopped by the host"
                    return target, None
                if ahead or (target is not None and next_k < target):
                    now = time.monotonic()
                    if gap_since is None:
                        gap_since = now
                    elif now - gap_since > 0.05:
                        hi = target if target is not None else max(self._samples, default=next_k)
                        count = max(1, min(_RESEND_CHUNK, hi - next_k))
                        self._send(P.RESEND, int(next_k).to_bytes(4, "little")
                                   + int(count).to_bytes(2, "little"))
                        resend_rounds += 1
                        gap_since = now
                        if resend_rounds > 50 + n // _RESEND_CHUNK:
                            return next_k, f"samples from {next_k} on lost on the link"
                else:
                    gap_since = None
        finally:
            self._on_sample = None

    def host_loop(self, controller, duration: float, sample_time: float = 1e-2,
                  equilibrium: str = "down-down", name: str | None = None, path=None,
                  disturbance: float = 0.0, d_start: float = 0.0, max_latency: float | None = None,
                  pings: int = 50, **kw) -> HostLoopReport:
        """Close the loop in Python over the link (slow loops only; see :mod:`.hostloop`).

        Measures the round trip first and refuses (RigError naming the numbers) when the loop delay
        would cost more than half the phase margin at a crossover. During the run, every applied
        command's delay is measured; one above the delay margin e-stops.
        """
        from .simulated import _host_controller
        step, dm, crossovers = _host_controller(controller, sample_time, equilibrium, max_latency)
        check = check_latency(self.ping(pings), sample_time, dm, crossovers)
        report = HostLoopReport(check)
        if not check.accepted:
            raise RigError(check.reason)
        res = 2 * math.pi / self.info().counts_per_rev
        exp = Experiment("host_loop", duration, sample_time, disturbance=disturbance,
                         d_start=d_start, equilibrium=equilibrium)
        ks, refs, misses, bad, estop_sent, last_k = [], [], [0], [], [], [-1]

        def on_sample(s):   # runs in the reader thread, the lock held: compute and answer at once
            if s.k <= last_k[0]:
                return      # a duplicate or a resent sample: answered already
            last_k[0] = s.k
            ks.append(s.k)
            refs.append(s.ref)
            if s.k > 0 and s.ref < s.k - 1:
                misses[0] += 1
            if s.ref >= 0 and (s.k - s.ref) * sample_time > dm and not bad:
                bad.append(f"loop delay {(s.k - s.ref) * sample_time * 1e3:.1f} ms above the delay "
                           f"margin {dm * 1e3:.1f} ms at sample {s.k}")
            if bad or not (s.flags & P.FLAG["armed"]):
                u = None
            else:
                try:
                    u = step(s.k * sample_time, np.array([s.delta, s.phi]) * res)
                except Exception as exc:  # noqa: BLE001 - user code: e-stop, reported
                    bad.append(f"{type(exc).__name__} in the host controller: {exc}")
                    u = None
                if u is not None and not (isinstance(u, (int, float, np.floating))
                                          and math.isfinite(u)):
                    bad.append(f"host controller output {u!r} at sample {s.k} (not finite)")
                    u = None
            if bad:
                if estop_sent:
                    return
                estop_sent.append(True)
                frame_t, payload = P.ESTOP, b""
            elif u is None:
                return
            else:
                frame_t = P.SET_VOLTAGE
                payload = P.pack_setv(max(-self.u_limit, min(self.u_limit, float(u))), s.k)
            self._seq = (self._seq + 1) & 0xFFFF
            try:
                self.port.write(P.encode(frame_t, self._seq, payload))
                self._last_tx = time.monotonic()
            except Exception:  # noqa: BLE001 - the reader sees the disconnect
                pass

        def execute(exp_, sink):
            n, fault = self._execute(exp_, sink, on_sample)
            if bad:
                fault = "; ".join(bad)
            return n, fault

        rec = self.run(exp, path, controller_name=name or "host_loop", executor=execute, **kw)
        return report.finish(rec, ks, refs, sample_time, misses[0])
