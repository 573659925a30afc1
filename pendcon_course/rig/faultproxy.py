"""A loopback TCP proxy that damages the rig's link on purpose (fault-injection tests).

Put it between a host and the emulator (or a firmware's TCP bridge) and ask for faults per direction
(``"up"``: host -> device, ``"down"``: device -> host), optionally per message type: ``corrupt``
(one payload/CRC bit flipped: the CRC fails), ``drop_bytes`` (three bytes cut out of the frame),
``duplicate`` (the frame sent twice), ``dup_bytes`` (its first bytes sent twice), ``truncate`` (only its
first half sent), ``drop`` (the whole frame lost); plus ``latency`` [s] on every frame, ``silence``
(the host's frames are swallowed: the device's watchdog must trip), ``mute_device`` (the device's
frames are swallowed: the host must declare the device silent) and :meth:`FaultProxy.disconnect`.

>>> from pendcon_course.rig.faultproxy import FaultProxy
>>> FaultProxy.ACTIONS
('corrupt', 'drop_bytes', 'duplicate', 'dup_bytes', 'truncate', 'drop')
"""
from __future__ import annotations

import select
import socket
import threading
import time
from dataclasses import dataclass

from . import protocol as P

__all__ = ["FaultProxy"]


@dataclass
class _Rule:
    direction: str
    action: str
    msg_type: int | None
    count: int
    skip: int
    done: int = 0


class FaultProxy:
    """Proxy ``127.0.0.1:port`` -> ``127.0.0.1:target_port``, one client at a time."""

    ACTIONS = ("corrupt", "drop_bytes", "duplicate", "dup_bytes", "truncate", "drop")

    def __init__(self, target_port: int, port: int = 0):
        self.target = ("127.0.0.1", int(target_port))
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind(("127.0.0.1", int(port)))
        self.sock.listen(1)
        self.port = self.sock.getsockname()[1]
        self.rules: list[_Rule] = []
        self.latency = 0.0
        self.silence = False
        self.mute_device = False
        self.applied = {a: 0 for a in self.ACTIONS}
        self.swallowed = 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._kill = threading.Event()
        self.thread = threading.Thread(target=self._serve, daemon=True, name=f"faultproxy:{self.port}")
        self.thread.start()

    @property
    def url(self) -> str:
        return f"socket://127.0.0.1:{self.port}"

    def inject(self, direction: str, action: str, msg_type: int | None = None, count: int = 1,
               skip: int = 0) -> None:
        """Damage the next ``count`` frames (after ``skip``) of ``msg_type`` going ``direction``."""
        if direction not in ("up", "down") or action not in self.ACTIONS:
            raise ValueError(f"direction 'up'/'down' and action one of {self.ACTIONS}")
        with self._lock:
            self.rules.append(_Rule(direction, action, msg_type, count, skip))

    def disconnect(self) -> None:
        """Cut both connections now."""
        self._kill.set()

    def close(self) -> None:
        self._stop.set()
        self._kill.set()
        self.thread.join(5.0)
        try:
            self.sock.close()
        except OSError:
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def _mangle(self, direction: str, f: P.Frame) -> bytes:
        raw = P.encode(f.type, f.seq, f.payload)
        with self._lock:
            for r in self.rules:
                if r.direction != direction or r.done >= r.count:
                    continue
                if r.msg_type is not None and r.msg_type != f.type:
                    continue
                if r.skip > 0:
                    r.skip -= 1
                    continue
                r.done += 1
                self.applied[r.action] += 1
                b = bytearray(raw)
                if r.action == "corrupt":
                    b[len(b) // 2] ^= 0x10
                    return bytes(b)
                if r.action == "drop_bytes":
                    m = len(b) // 2
                    return bytes(b[:m] + b[m + 3:])
                if r.action == "duplicate":
                    return raw + raw
                if r.action == "dup_bytes":
                    return raw[:4] + raw
                if r.action == "truncate":
                    return raw[:len(raw) // 2]
                if r.action == "drop":
                    return b""
        return raw

    def _serve(self) -> None:
        while not self._stop.is_set():
            r, _, _ = select.select([self.sock], [], [], 0.05)
            if not r:
                continue
            try:
                client, _ = self.sock.accept()
            except OSError:
                return
            try:
                dev = socket.create_connection(self.target, timeout=2.0)
            except OSError:
                client.close()
                continue
            self._kill.clear()
            self._pump(client, dev)
            for s in (client, dev):
                try:
                    s.close()
                except OSError:
                    pass

    def _pump(self, client, dev) -> None:
        """One thread per direction, so a full buffer one way never stalls the other."""
        done = threading.Event()
        threads = [threading.Thread(target=self._one_way, args=(client, dev, "up", done), daemon=True),
                   threading.Thread(target=self._one_way, args=(dev, client, "down", done), daemon=True)]
        for t in threads:
            t.start()
        while not (self._kill.is_set() or done.is_set()):
            time.sleep(0.002)
        done.set()
        for s in (client, dev):
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        for t in threads:
            t.join(2.0)

    def _one_way(self, src, dst, direction, done) -> None:
        reader = P.FrameReader()
        queue = []    # (release time, bytes)
        try:
            while not done.is_set():
                r, _, _ = select.select([src], [], [], 0.002)
                now = time.monotonic()
                if r:
                    data = src.recv(65536)
                    if not data:
                        return
                    reader.feed(data)
                    for f in reader.frames():
                        if (self.silence if direction == "up" else self.mute_device):
                            self.swallowed += 1
                            continue
                        out = self._mangle(direction, f)
                        if out:
                            queue.append((now + self.latency, out))
                while queue and queue[0][0] <= time.monotonic():
                    dst.sendall(queue.pop(0)[1])
        except OSError:
            return
        finally:
            done.set()
