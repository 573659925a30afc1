"""The device emulator: the simulated rig behind the wire protocol, on a loopback TCP port.

``python -m pendcon_course rig-emulator --port N`` (or :func:`serve`) listens on 127.0.0.1 only. It is
a device that stays powered: it boots once (disarmed, pendulum hanging at rest) and keeps its state
across connections, as a real device does when its USB cable is pulled and plugged in again. A
connection dropped while armed zeroes the output and latches the fault ``host disconnected`` until
RESET then ARM. One host at a time: a second connection gets NAK 12 to its first frame and is closed.
It implements ``docs/rig-protocol.md`` (protocol version 1); ``rig-conformance`` checks it.

Timing: ``realtime=True`` paces every sample to the wall clock. Otherwise experiments run as fast
as possible (the stream flows as fast as the host reads it) while the idle stream and host loops are
paced to the wall clock; the device clock stands still while no host is connected. The watchdog
always measures host silence on the wall clock (host silence is a wall-clock event), so in a fast
experiment it spans more device time than its nominal value.

Stop it with Ctrl-C, :meth:`Emulator.stop`, or a SHUTDOWN frame from its client.
"""
from __future__ import annotations

import select
import socket
import threading
import time

from ..refrig import ReferenceRig
from . import protocol as P
from .device import Device, DeviceError, SimulatedPendulum
from .experiment import Experiment

__all__ = ["serve", "Emulator", "LOOPBACK"]

LOOPBACK = "127.0.0.1"
_OUT_LIMIT = 1 << 18       # [bytes] queued output beyond which stream frames wait (fast) / drop
_FAST_BATCH = 50           # samples per pass between socket polls in fast mode
_DEDUP_WINDOW = 10.0       # [s] a command equal to one answered this recently is a resend
_DEDUP_SIZE = 256          # answers remembered
_INTRUDER_WAIT = 2.0       # [s] a second host's connection is closed after this, answered or not
_NO_ANSWER = (P.HEARTBEAT,)
_COMMANDS = (P.ARM, P.DISARM, P.ESTOP, P.RESET, P.SET_VOLTAGE, P.LOAD_CONTROLLER, P.START_EXPERIMENT,
             P.STOP_EXPERIMENT, P.SIM_PLACE, P.SHUTDOWN)
NAK_OTHER_HOST = 12


class Emulator:
    """A device emulator on ``127.0.0.1:port`` (port 0: a free one, see :attr:`port`).

    Parameters
    ----------
    port : TCP port on the loopback interface.
    realtime : pace every sample to the wall clock.
    seed : seed of the reference rig (booted once, at the first connection).
    rig_factory : callable returning a :class:`~pendcon_course.refrig.ReferenceRig` (default:
        ``ReferenceRig(seed=seed)``).
    device_factory : callable ``(pendulum, idle_sample_time) -> Device`` (default :class:`Device`;
        the conformance tests pass deliberately broken devices).
    reboot_on_connect : boot a fresh device for every connection (a device that resets when the
        host opens the port; it forgets every latch).
    dedup : remember answers so a resent command is not executed twice (protocol section 3).
    single_host : refuse a second host while one is connected.
    """

    def __init__(self, port: int = 0, realtime: bool = False, seed: int | None = None,
                 rig_factory=None, idle_sample_time: float = 1e-3, device_factory=None,
                 reboot_on_connect: bool = False, dedup: bool = True, single_host: bool = True):
        self.realtime = bool(realtime)
        self.seed = 0 if seed is None else int(seed)
        self.rig_factory = rig_factory or (lambda: ReferenceRig(seed=self.seed))
        self.device_factory = device_factory or (lambda pend, ts: Device(pend, ts))
        self.reboot_on_connect = bool(reboot_on_connect)
        self.dedup = bool(dedup)
        self.single_host = bool(single_host)
        self.idle_ts = idle_sample_time
        self._stop = threading.Event()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self.sock.bind((LOOPBACK, int(port)))
        except OSError as exc:
            self.sock.close()
            raise OSError(f"rig-emulator: cannot listen on {LOOPBACK}:{port} ({exc.strerror})") from None
        self.sock.listen(4)
        self.port = self.sock.getsockname()[1]
        self.thread = None
        self.connections = 0
        self.stats = {}
        self.device = None

    @property
    def url(self) -> str:
        return f"socket://{LOOPBACK}:{self.port}"

    # ----- lifecycle -----
    def start(self) -> "Emulator":
        """Serve in a background thread (tests)."""
        self.warm_up()
        self._warm = True
        self.thread = threading.Thread(target=self.serve_forever, name=f"rig-emulator:{self.port}",
                                       daemon=True)
        self.thread.start()
        return self

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        if self.thread is not None:
            self.thread.join(timeout)
        try:
            self.sock.close()
        except OSError:
            pass

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
        return False

    def warm_up(self) -> None:
        """Compile and load the simulator once, before the first client waits for samples."""
        dev = Device(SimulatedPendulum(self.rig_factory(), self.idle_ts), self.idle_ts)
        for _ in range(3):
            dev.tick(None)

    def boot(self) -> Device:
        """Power on: a new device, disarmed, the pendulum hanging at rest."""
        self.device = self.device_factory(SimulatedPendulum(self.rig_factory(), self.idle_ts),
                                          self.idle_ts)
        return self.device

    def serve_forever(self) -> None:
        if not getattr(self, "_warm", False):
            self.warm_up()
        try:
            while not self._stop.is_set():
                r, _, _ = select.select([self.sock], [], [], 0.05)
                if not r:
                    continue
                try:
                    conn, _ = self.sock.accept()
                except OSError:
                    break
                self.connections += 1
                try:
                    self._session(conn)
                except Exception:  # noqa: BLE001 - say what broke, output off, keep serving
                    import sys
                    import traceback
                    print("rig-emulator: the session failed; output set to 0:", file=sys.stderr)
                    traceback.print_exc()
                    if self.device is not None:
                        self.device.estop(5, "emulator session failed")
                finally:
                    try:
                        conn.close()
                    except OSError:
                        pass
        finally:
            try:
                self.sock.close()
            except OSError:
                pass

    # ----- one connection -----
    def _session(self, conn: socket.socket) -> None:
        conn.setblocking(False)
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        dev = self.device
        if dev is None or self.reboot_on_connect:
            dev = self.boot()
        intruders = []        # [socket, reader, time connected]: second hosts, refused
        reader = P.FrameReader()
        out = bytearray()
        seq = [0]
        replies = {}          # seq -> (reply type, body, (type, payload), time): not re-run when resent
        current = [None]
        st = self.stats = {"crc_errors": 0, "frames_in": 0, "duplicates": 0, "dropped_out": 0,
                           "overruns": 0}
        t0 = time.monotonic()
        dev_t0_wall = t0 - dev.time   # wall time matching dev.time 0 for paced running

        def emit(msg_type, payload=b"", stream=False):
            if stream and len(out) > _OUT_LIMIT:
                st["dropped_out"] += 1
                return
            seq[0] = (seq[0] + 1) & 0xFFFF
            out.extend(P.encode(msg_type, seq[0], payload))

        def reply(cmd_seq, err=None):
            if err is None:
                typ, body = P.ACK, cmd_seq.to_bytes(2, "little") + b"\0"
            else:
                typ, body = P.NAK, (cmd_seq.to_bytes(2, "little") + bytes([err.code])
                                    + str(err).encode()[:400])
            if current[0] is not None:
                replies.pop(cmd_seq, None)
                replies[cmd_seq] = (typ, body, current[0], time.monotonic())
                if len(replies) > _DEDUP_SIZE:
                    replies.pop(next(iter(replies)))
            emit(typ, body)

        def bad(f, what):
            return DeviceError(2, f"bad payload for {P.NAMES.get(f.type, hex(f.type))}: {what}")

        def handle(f: P.Frame, now: float) -> bool:
            """One frame from the host; False: the client asked to shut the emulator down."""
            nonlocal dev_t0_wall
            st["frames_in"] += 1
            dev.contact(now)
            current[0] = None
            try:
                if f.type == P.HEARTBEAT:
                    if f.payload:
                        raise bad(f, f"{len(f.payload)} bytes, expected none")
                    return True
                if f.type == P.HELLO:
                    if f.payload:
                        raise bad(f, f"{len(f.payload)} bytes, expected none")
                    replies.clear()            # a new session: earlier SEQs mean nothing
                    dev.hello()
                    emit(P.INFO, P.pack_info(dev.info()))
                    return True
                if f.type == P.PING:
                    if len(f.payload) != 8:
                        raise bad(f, f"{len(f.payload)} bytes, expected 8")
                    emit(P.PONG, f.payload + (dev.tick_count & 0xFFFFFFFF).to_bytes(4, "little"))
                    return True
                if f.type == P.RESEND:
                    if len(f.payload) != 6:
                        raise bad(f, f"{len(f.payload)} bytes, expected 6")
                    k0 = int.from_bytes(f.payload[:4], "little")
                    count = int.from_bytes(f.payload[4:], "little")
                    for s in dev.resend(k0, count):
                        emit(P.SAMPLE, P.pack_sample(s))
                    return True
            except DeviceError as exc:
                reply(f.seq, exc)
                return True
            seen = replies.get(f.seq) if self.dedup else None
            if seen is not None and seen[2] == (f.type, f.payload) and now - seen[3] < _DEDUP_WINDOW:
                st["duplicates"] += 1                  # a command sent again: answer, don't re-run
                emit(seen[0], seen[1])
                return True
            current[0] = (f.type, f.payload)
            try:
                if f.type == P.ARM:
                    dev.arm(now, *P.unpack_arm(f.payload))
                elif f.type == P.DISARM:
                    dev.disarm()
                    if f.payload:
                        raise bad(f, f"{len(f.payload)} bytes, expected none (disarmed anyway)")
                elif f.type == P.ESTOP:
                    dev.estop(1, "e-stop by the host")   # whatever its payload
                elif f.type == P.RESET:
                    if f.payload:
                        raise bad(f, f"{len(f.payload)} bytes, expected none")
                    dev.reset()
                elif f.type == P.SET_VOLTAGE:
                    try:
                        u, ref = P.unpack_setv(f.payload)
                    except P.ProtocolError:
                        dev.u_cmd = 0.0
                        raise
                    dev.set_voltage(u, ref)
                elif f.type == P.LOAD_CONTROLLER:
                    A, B, C, D, y0 = P.unpack_controller(f.payload)
                    dev.load_controller(A, B, C, D, y0)
                elif f.type == P.START_EXPERIMENT:
                    dev.start(experiment_from_wire(f.payload, dev))
                    dev_t0_wall = now - dev.time
                elif f.type == P.STOP_EXPERIMENT:
                    dev.stop()
                    if f.payload:
                        raise bad(f, f"{len(f.payload)} bytes, expected none (stopped anyway)")
                elif f.type == P.SIM_PLACE:
                    if len(f.payload) != 1:
                        raise P.ProtocolError(f"{len(f.payload)} bytes, expected 1")
                    if f.payload[0] not in P.EQUILIBRIA:
                        raise DeviceError(6, f"SIM_PLACE: unknown equilibrium code {f.payload[0]}")
                    dev.place(P.EQUILIBRIA[f.payload[0]])
                elif f.type == P.SHUTDOWN:
                    dev.disarm()
                    reply(f.seq)
                    return False
                else:
                    raise DeviceError(1, f"unknown message type 0x{f.type:02x}")
            except DeviceError as exc:
                reply(f.seq, exc)
                return True
            except (P.ProtocolError, ValueError, TypeError) as exc:
                reply(f.seq, bad(f, exc))
                return True
            reply(f.seq)
            return True

        def refuse(entry, now):
            """A second host: NAK 12 to its first frame, then closed (after at most 2 s)."""
            sock, rd, t_in = entry
            done = now - t_in > _INTRUDER_WAIT
            try:
                data = sock.recv(65536)
                if data == b"":
                    done = True
                rd.feed(data)
                for f in rd.frames():
                    msg = b"another host is connected; one host at a time"
                    sock.sendall(P.encode(P.NAK, 1, f.seq.to_bytes(2, "little")
                                          + bytes([NAK_OTHER_HOST]) + msg))
                    done = True
                    break
            except (BlockingIOError, InterruptedError):
                pass
            except OSError:
                done = True
            if done:
                try:
                    sock.close()
                except OSError:
                    pass
                intruders.remove(entry)

        def tick(now):
            s = dev.tick(now)
            emit(P.SAMPLE, P.pack_sample(s), stream=not (s.k >= 0 and not self.realtime))
            for code, msg in dev.events:
                emit(P.FAULT, bytes([code]) + dev.tick_count.to_bytes(4, "little") + msg.encode()[:400])
            dev.events.clear()
            end = dev.pop_end()
            if end is not None:
                emit(P.EXP_END, end.n_samples.to_bytes(4, "little") + bytes([end.reason, end.fault]))

        alive = True
        accept_wait = None
        try:
            while alive and not self._stop.is_set():
                now = time.monotonic()
                fast = dev.running and not self.realtime and dev.exp.kind != "host_loop"
                if fast:
                    wait = 0.0
                else:
                    due = dev_t0_wall + dev.time
                    wait = max(0.0, min(0.02, due - now))
                wl = [conn] if out else []
                rl = [conn, self.sock] + [e[0] for e in intruders]
                r, w, _ = select.select(rl, wl, [], wait)
                if conn in r:
                    try:
                        data = conn.recv(65536)
                    except (BlockingIOError, InterruptedError):
                        data = None
                    except OSError:
                        data = b""
                    if data == b"":
                        dev.disconnect()
                        return
                    if data:
                        reader.feed(data)
                        now = time.monotonic()
                        for f in reader.frames():
                            if not handle(f, now):
                                alive = False
                        st["crc_errors"] = reader.crc_errors
                # a new connection right after the served host's last bytes is usually that host
                # coming back: accept only once its EOF had a chance to arrive (50 ms at most)
                if self.sock in r and conn in r and accept_wait is None:
                    accept_wait = time.monotonic()
                if self.sock in r and (conn not in r or time.monotonic() - accept_wait > 0.05):
                    accept_wait = None
                    try:
                        other, _ = self.sock.accept()
                        other.setblocking(False)
                        if self.single_host:
                            intruders.append([other, P.FrameReader(), time.monotonic()])
                        else:                     # a broken device: the newcomer takes over
                            dev.disconnect()
                            conn.close()
                            conn = other
                    except OSError:
                        pass
                for e in list(intruders):
                    if e[0] in r or time.monotonic() - e[2] > _INTRUDER_WAIT:
                        refuse(e, time.monotonic())
                if out:
                    try:
                        n = conn.send(out)
                        del out[:n]
                    except (BlockingIOError, InterruptedError):
                        pass
                    except OSError:
                        dev.disconnect()
                        return
                now = time.monotonic()
                if dev.running and not self.realtime and dev.exp.kind != "host_loop":
                    if len(out) < _OUT_LIMIT:
                        for _ in range(_FAST_BATCH):
                            tick(now)
                            if not dev.running:
                                break
                    dev_t0_wall = now - dev.time
                else:
                    if now - (dev_t0_wall + dev.time) > 0.2:   # far behind the wall clock: skip
                        st["overruns"] += 1
                        dev_t0_wall = now - dev.time
                    for _ in range(20):       # then read the link again (the watchdog needs it)
                        if dev_t0_wall + dev.time > now:
                            break
                        tick(now)
            # flush the last replies (SHUTDOWN's ACK)
            end_t = time.monotonic() + 1.0
            conn.setblocking(True)
            conn.settimeout(1.0)
            while out and time.monotonic() < end_t:
                try:
                    n = conn.send(out)
                    del out[:n]
                except OSError:
                    break
            if not alive:
                self._stop.set()
        finally:
            if self._stop.is_set():
                dev.disarm()
            else:
                dev.disconnect()
            if dev.running:               # the end takes effect in the next period (section 5.4)
                dev.tick(time.monotonic())
                dev.events.clear()
            for e in intruders:
                try:
                    e[0].close()
                except OSError:
                    pass


def experiment_from_wire(payload: bytes, dev: Device) -> Experiment:
    """The Experiment of a START_EXPERIMENT payload, checked in the protocol's order: layout (2),
    then running (7), fault (4), armed (3), finite (5), values (6); :meth:`Device.start` does the rest."""
    import math
    if len(payload) != P._START.size:
        raise P.ProtocolError(f"{len(payload)} bytes, expected {P._START.size}")
    kc, ec, ts, n, a, f, w0, w1, t_step, d, d_start, _dur = P._START.unpack(payload)
    if dev.running:
        raise DeviceError(7, "START refused: an experiment is running")
    if dev.fault:
        raise DeviceError(4, f"START refused: fault latched ({P.FAULTS[dev.fault]}); RESET, ARM")
    if not dev.armed:
        raise DeviceError(3, "START refused: not armed")
    if not all(math.isfinite(v) for v in (ts, a, f, w0, w1, t_step, d, d_start)):
        raise DeviceError(5, "START: a value is not finite")
    if kc not in P.KINDS or ec not in P.EQUILIBRIA:
        raise DeviceError(6, f"START: unknown experiment kind {kc} or equilibrium {ec}")
    if not ts > 0:
        raise DeviceError(6, f"START: sample time {ts} s must be > 0")
    dev.check_limits(ts, n)
    kind, eq = P.KINDS[kc], P.EQUILIBRIA[ec]
    spec = dict(sample_time=ts, amplitude=a, frequency=f, w0=w0, w1=w1, t_step=t_step,
                disturbance=d, d_start=d_start, equilibrium=eq)
    if kind == "closed_loop":
        from .experiment import DiscreteController
        if dev.controller is None:
            raise DeviceError(8, "START refused: closed loop without a loaded controller")
        c = dev.controller
        dev.controller = DiscreteController(c.A, c.B, c.C, c.D, c.y0, ts, "K")
        spec["controller"] = dev.controller
    try:
        return Experiment(kind, n * ts, **spec)
    except ValueError as exc:
        raise DeviceError(6, f"START: {exc}") from None


def serve(port: int, realtime: bool = False, seed: int | None = None) -> None:
    """Serve the emulator on 127.0.0.1:``port`` until Ctrl-C, SIGTERM or a client's SHUTDOWN."""
    import signal

    def _term(signum, frame):
        raise KeyboardInterrupt

    old = None
    if threading.current_thread() is threading.main_thread():
        old = signal.signal(signal.SIGTERM, _term)
    emu = None
    try:
        emu = Emulator(port, realtime=realtime, seed=seed)
        emu.warm_up()                     # before saying so: a client may connect at once
        emu._warm = True
        print(f"rig-emulator: listening on {emu.url} ({'real time' if realtime else 'fast'}, "
              f"seed {emu.seed}); Ctrl-C to stop", flush=True)
        emu.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        if emu is not None:
            emu.stop()
        if old is not None:
            signal.signal(signal.SIGTERM, old)
        print("rig-emulator: stopped", flush=True)
