"""A minimal host for the conformance checks: raw frames over any pyserial URL, no retries.

The checks need to see exactly what the device sends (every answer, every sample, in order) and
to send what a well-behaved host never would (damaged frames, resent SEQs, silence), so they do not
use :class:`~pendcon_course.rig.serial_rig.SerialRig`. Everything is synchronous: reading happens
inside :meth:`Link.pump`, which also sends a HEARTBEAT every 10 ms unless ``feed`` is off.
"""
from __future__ import annotations

import select
import time
from dataclasses import dataclass

from .. import protocol as P

__all__ = ["Link", "Received", "LinkError"]

HEARTBEAT = 0.01
"""[s] heartbeat period while ``feed`` is on (protocol section 5.6)."""


class LinkError(RuntimeError):
    """The endpoint cannot be opened or the link broke."""


@dataclass
class Received:
    """A frame from the device and the wall-clock time [s] it was parsed."""

    wall: float
    frame: P.Frame
    sample: P.Sample | None = None


class Link:
    """One connection to the device at ``url`` (``socket://host:port`` or a serial port)."""

    def __init__(self, url: str, baudrate: int = 921600):
        import serial
        self.url = url
        try:
            self.port = serial.serial_for_url(url, baudrate=baudrate, timeout=0, write_timeout=2.0)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise LinkError(f"{url}: cannot open ({exc})") from None
        self._fd = getattr(self.port, "_socket", None)
        self.reader = P.FrameReader()
        self.seq = 0
        self.log: list[Received] = []       # every frame received, in order
        self.feed = True
        self.last_tx = 0.0
        self.closed = False
        self.eof = False
        self.lead_in = None       # (CRC errors, bytes skipped) before the first valid frame

    def damage(self):
        """(CRC errors, bytes skipped) in the device's stream after its first valid frame."""
        c0, s0 = self.lead_in or (self.reader.crc_errors, self.reader.skipped_bytes)
        return self.reader.crc_errors - c0, self.reader.skipped_bytes - s0

    # ----- sending -----
    def raw(self, data: bytes) -> None:
        try:
            self.port.write(data)
        except Exception as exc:  # noqa: BLE001 - any link failure
            raise LinkError(f"{self.url}: write failed ({exc})") from None
        self.last_tx = time.monotonic()

    def next_seq(self) -> int:
        self.seq = (self.seq + 1) & 0xFFFF
        return self.seq

    def send(self, msg_type: int, payload: bytes = b"", seq: int | None = None) -> int:
        seq = self.next_seq() if seq is None else seq
        self.raw(P.encode(msg_type, seq, payload))
        return seq

    # ----- receiving -----
    def pump(self, seconds: float = 0.0) -> None:
        """Read and parse for ``seconds`` [s] (at least once), heartbeating if ``feed``."""
        end = time.monotonic() + seconds
        got = False
        while True:
            now = time.monotonic()
            if self.feed and now - self.last_tx >= HEARTBEAT:
                self.send(P.HEARTBEAT)
            wait = max(0.0, min(end - now, HEARTBEAT / 2))
            try:
                if self._fd is not None:
                    select.select([self._fd], [], [], wait)
                elif wait:
                    time.sleep(min(wait, 0.001))
                data = self.port.read(65536)
            except Exception as exc:  # noqa: BLE001
                first, self.eof = not self.eof, True
                if first and got:           # hand over what came before the end; raise next time
                    return
                raise LinkError(f"{self.url}: read failed ({exc})") from None
            if data:
                got = True
                self.reader.feed(data)
                t = time.monotonic()
                for f in self.reader.frames():
                    if self.lead_in is None:      # a port opened mid-stream starts mid-frame
                        self.lead_in = (self.reader.crc_errors, self.reader.skipped_bytes)
                    s = None
                    if f.type == P.SAMPLE:
                        try:
                            s = P.unpack_sample(f.payload)
                        except P.ProtocolError:
                            s = None
                    self.log.append(Received(t, f, s))
            if time.monotonic() >= end:
                return

    def mark(self) -> int:
        """A position in :attr:`log`: what arrives after it is 'new'."""
        self.pump(0)
        return len(self.log)

    def wait_for(self, pred, start: int, timeout: float):
        """The first received item at or after ``start`` with ``pred(item)``, or None."""
        end = time.monotonic() + timeout
        i = start
        while True:
            while i < len(self.log):
                if pred(self.log[i]):
                    return self.log[i]
                i += 1
            if time.monotonic() >= end:
                return None
            self.pump(min(0.005, max(0.0, end - time.monotonic())))

    def answer(self, seq: int, start: int, timeout: float = 1.0):
        """(type, code, message) of the ACK/NAK to ``seq`` received after ``start``; None: none."""
        def is_it(r):
            f = r.frame
            return f.type in (P.ACK, P.NAK) and len(f.payload) >= 3 and \
                int.from_bytes(f.payload[:2], "little") == seq
        r = self.wait_for(is_it, start, timeout)
        if r is None:
            return None
        f = r.frame
        return f.type, f.payload[2], f.payload[3:].decode("utf-8", errors="replace")

    def command(self, msg_type: int, payload: bytes = b"", timeout: float = 1.0, seq=None):
        start = self.mark()
        seq = self.send(msg_type, payload, seq)
        return self.answer(seq, start, timeout)

    def samples(self, start: int, stop: int | None = None):
        return [r.sample for r in self.log[start:stop] if r.sample is not None]

    def next_sample(self, start: int, timeout: float = 0.5):
        r = self.wait_for(lambda r: r.sample is not None, start, timeout)
        return None if r is None else r.sample

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            sock = getattr(self.port, "_socket", None)
            if sock is not None:
                # pyserial's socket close sleeps 0.3 s after closing; the other link's watchdog
                # must not starve meanwhile, so close the socket here and skip that
                import socket
                try:
                    sock.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass
                sock.close()
                self.port._socket = None
                self.port.is_open = False
                return
            try:
                self.port.close()
            except Exception:  # noqa: BLE001
                pass
