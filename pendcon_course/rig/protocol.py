"""The rig's binary wire protocol: frames, CRC, message layouts (specified in ``docs/rig-protocol.md``,
protocol version 1).

Frame (all multi-byte fields little-endian)::

    0xA5 | LEN (u16) | SEQ (u16) | TYPE (u8) | PAYLOAD (LEN bytes) | CRC32 (u32)

``CRC32`` is the CRC-32 of IEEE 802.3 / zlib (polynomial 0x04C11DB7, reflected, init and final XOR
0xFFFFFFFF) over LEN, SEQ, TYPE and PAYLOAD; the check value of ``b"123456789"`` is 0xCBF43926.
``SEQ`` counts the frames each side sends (wrapping at 65536).

Examples
--------
>>> from pendcon_course.rig import protocol as p
>>> f = p.encode(p.HEARTBEAT, 7)
>>> f.hex()
'a50000070002b480632d'
>>> r = p.FrameReader(); r.feed(f); [(m.type, m.seq) for m in r.frames()]
[(2, 7)]
"""
from __future__ import annotations

import math
import struct
import zlib
from dataclasses import dataclass

__all__ = ["START", "MAX_PAYLOAD", "crc32", "encode", "Frame", "FrameReader", "Sample", "Info",
           "ProtocolError", "pack_sample", "unpack_sample", "pack_info", "unpack_info", "pack_arm",
           "unpack_arm", "pack_start", "unpack_start", "pack_controller", "unpack_controller",
           "FLAG", "FAULTS", "ERRORS", "KINDS", "EQUILIBRIA", "END_REASONS", "PROTOCOL_VERSION"]

PROTOCOL_VERSION = 1
START = 0xA5
MAX_PAYLOAD = 4096
_HDR = struct.Struct("<BHHB")        # start, len, seq, type
_CRC = struct.Struct("<I")

# ----- message types: host -> device -----
HELLO = 0x01          # -> INFO
HEARTBEAT = 0x02      # no reply; keeps the watchdog fed
ARM = 0x03            # f32 watchdog [s], f32 u_limit [V], f32 angle_limit [rad] -> ACK/NAK
DISARM = 0x04         # -> ACK
ESTOP = 0x05          # -> ACK (latches)
RESET = 0x06          # clear latched faults, stay disarmed -> ACK
SET_VOLTAGE = 0x07    # f32 u [V], i32 ref (sample index it was computed from, -1: none) -> ACK/NAK
LOAD_CONTROLLER = 0x08  # discrete-time controller matrices -> ACK/NAK
START_EXPERIMENT = 0x09  # experiment description -> ACK/NAK
STOP_EXPERIMENT = 0x0A   # -> ACK
RESEND = 0x0B         # u32 k0, u16 count -> SAMPLE frames of the experiment buffer
PING = 0x0C           # f64 host time -> PONG
SIM_PLACE = 0x70      # emulator only: u8 equilibrium; put the simulated pendulum there at rest
SHUTDOWN = 0x7F       # emulator only: ACK, then the emulator stops serving
# ----- device -> host -----
INFO = 0x81
ACK = 0x82            # u16 seq of the command, u8 detail (0)
NAK = 0x83            # u16 seq, u8 error code, utf-8 message
SAMPLE = 0x84         # one measurement (see :class:`Sample`)
EXP_END = 0x85        # u32 n_samples, u8 reason, u8 fault
PONG = 0x86           # f64 host time echoed, u32 device tick
FAULT = 0x87          # u8 fault code, u32 tick, utf-8 message

NAMES = {v: k for k, v in dict(globals()).items()
         if isinstance(v, int) and k.isupper() and k not in ("START", "MAX_PAYLOAD", "PROTOCOL_VERSION")
         and (0 < v < 0x100)}

FLAG = {"armed": 0x01, "estop": 0x02, "watchdog": 0x04, "running": 0x08, "clamped": 0x10,
        "host_loop": 0x20, "simulated": 0x40}
"""Bits of a sample's ``flags`` byte."""

FAULTS = {0: "none", 1: "e-stop by the host", 2: "angle limit exceeded", 3: "watchdog: host silent",
          4: "controller output not finite", 5: "host disconnected", 6: "e-stop on the device"}
"""Fault codes (latched until RESET, the watchdog until ARM)."""

ERRORS = {1: "unknown message type", 2: "bad payload", 3: "not armed", 4: "fault latched",
          5: "value not finite", 6: "value out of range", 7: "busy: an experiment is running",
          8: "no controller loaded", 9: "not at the equilibrium", 10: "unsupported on this device",
          11: "refused while armed", 12: "another host is connected"}
"""NAK error codes."""

KINDS = {1: "step", 2: "sine", 3: "chirp", 4: "closed_loop", 5: "free", 6: "host_loop"}
EQUILIBRIA = {0: "down-down", 1: "up-up", 2: "down-up", 3: "up-down"}
END_REASONS = {0: "done", 1: "stopped by the host", 2: "fault"}


class ProtocolError(ValueError):
    """A payload that does not match its message layout."""


def crc32(data: bytes) -> int:
    """CRC-32 (IEEE 802.3, zlib): ``crc32(b"123456789") == 0xCBF43926``."""
    return zlib.crc32(data) & 0xFFFFFFFF


def encode(msg_type: int, seq: int, payload: bytes = b"") -> bytes:
    """One frame: start byte, length, sequence number, type, payload, CRC-32."""
    if len(payload) > MAX_PAYLOAD:
        raise ProtocolError(f"payload of {len(payload)} bytes exceeds the maximum {MAX_PAYLOAD}")
    body = _HDR.pack(START, len(payload), seq & 0xFFFF, msg_type)[1:] + payload
    return bytes([START]) + body + _CRC.pack(crc32(body))


@dataclass
class Frame:
    """A received, CRC-checked frame."""

    type: int
    seq: int
    payload: bytes


class FrameReader:
    """Incremental frame parser that resynchronises after any damage.

    Bytes are fed as they arrive; :meth:`frames` yields every complete frame whose CRC checks. On a
    bad CRC or an impossible length only the start byte is discarded and the search for the next
    start byte resumes, so a damaged or truncated frame never swallows the valid frame after it.
    Counters ``crc_errors`` and ``skipped_bytes`` say what was thrown away.
    """

    def __init__(self):
        self.buf = bytearray()
        self.crc_errors = 0
        self.skipped_bytes = 0

    def feed(self, data: bytes) -> None:
        self.buf.extend(data)

    def frames(self):
        buf = self.buf
        while True:
            i = buf.find(START)
            if i < 0:
                self.skipped_bytes += len(buf)
                buf.clear()
                return
            if i:
                self.skipped_bytes += i
                del buf[:i]
            if len(buf) < 6:
                return
            n = buf[1] | (buf[2] << 8)
            if n > MAX_PAYLOAD:
                self.skipped_bytes += 1
                del buf[:1]
                continue
            total = 6 + n + 4
            if len(buf) < total:
                # incomplete: if a complete, valid frame starts later in the buffer, this one was
                # truncated -- drop it now instead of letting it hold up the frames behind it
                j = self._later_frame(buf)
                if j is None:
                    return
                self.crc_errors += 1
                self.skipped_bytes += j
                del buf[:j]
                continue
            body = bytes(buf[1:6 + n])
            (crc,) = _CRC.unpack_from(buf, 6 + n)
            if crc != crc32(body):
                self.crc_errors += 1
                self.skipped_bytes += 1
                del buf[:1]
                continue
            seq = body[2] | (body[3] << 8)
            typ = body[4]
            del buf[:total]
            yield Frame(typ, seq, body[5:])


    @staticmethod
    def _later_frame(buf):
        j = buf.find(START, 1)
        while j >= 0:
            if len(buf) - j >= 10:
                n = buf[j + 1] | (buf[j + 2] << 8)
                end = j + 6 + n + 4
                if n <= MAX_PAYLOAD and end <= len(buf):
                    (crc,) = _CRC.unpack_from(buf, j + 6 + n)
                    if crc == crc32(bytes(buf[j + 1:j + 6 + n])):
                        return j
            j = buf.find(START, j + 1)
        return None


# ----- payload layouts -----
_SAMPLE = struct.Struct("<IdiiiifffBB")
_INFO = struct.Struct("<BBHdddI16s")
_ARM = struct.Struct("<fff")
_START = struct.Struct("<BBdIdddddddd")
_SETV = struct.Struct("<fi")


@dataclass
class Sample:
    """One measurement as the device sends it.

    tick : device sample counter since boot; t : device clock [s] at this sample; k : index within the running experiment (-1: none);
    ref : sample index the last applied host command was computed from (-1: none);
    phi, delta : encoder counts; u [V] applied amplifier input; i [A] motor current; d [V]
    injected disturbance; flags : :data:`FLAG` bits; fault : :data:`FAULTS` code.
    """

    tick: int
    t: float
    k: int
    ref: int
    phi: int
    delta: int
    u: float
    i: float
    d: float
    flags: int
    fault: int


def pack_sample(s: Sample) -> bytes:
    return _SAMPLE.pack(s.tick & 0xFFFFFFFF, s.t, s.k, s.ref, s.phi, s.delta, s.u, s.i, s.d, s.flags,
                        s.fault)


def unpack_sample(b: bytes) -> Sample:
    if len(b) != _SAMPLE.size:
        raise ProtocolError(f"SAMPLE payload must be {_SAMPLE.size} bytes, got {len(b)}")
    return Sample(*_SAMPLE.unpack(b))


@dataclass
class Info:
    """What the device says about itself (reply to HELLO)."""

    version: int
    capabilities: int          # bit 0: simulated (SIM_PLACE supported)
    counts_per_rev: int        # encoder counts per revolution (both joints)
    u_max: float               # [V] largest |u| the device accepts
    idle_sample_time: float    # [s] stream period outside experiments
    min_sample_time: float     # [s] fastest experiment sample time
    buffer_samples: int        # experiment buffer capacity [samples]
    name: str


def pack_info(i: Info) -> bytes:
    return _INFO.pack(i.version, i.capabilities, i.counts_per_rev, i.u_max, i.idle_sample_time,
                      i.min_sample_time, i.buffer_samples, i.name.encode()[:16])


def unpack_info(b: bytes) -> Info:
    if len(b) != _INFO.size:
        raise ProtocolError(f"INFO payload must be {_INFO.size} bytes, got {len(b)}")
    v = _INFO.unpack(b)
    return Info(*v[:7], v[7].rstrip(b"\0").decode(errors="replace"))


def pack_arm(watchdog: float, u_limit: float, angle_limit: float) -> bytes:
    return _ARM.pack(watchdog, u_limit, angle_limit)


def unpack_arm(b: bytes):
    if len(b) != _ARM.size:
        raise ProtocolError(f"ARM payload must be {_ARM.size} bytes, got {len(b)}")
    return _ARM.unpack(b)


def pack_setv(u: float, ref: int = -1) -> bytes:
    return _SETV.pack(u, ref)


def unpack_setv(b: bytes):
    if len(b) != _SETV.size:
        raise ProtocolError(f"SET_VOLTAGE payload must be {_SETV.size} bytes, got {len(b)}")
    return _SETV.unpack(b)


def pack_start(kind: str, equilibrium: str, sample_time: float, n_samples: int, amplitude=0.0,
               frequency=0.0, w0=0.0, w1=0.0, t_step=0.0, disturbance=0.0, d_start=0.0,
               duration=0.0) -> bytes:
    kc = {v: k for k, v in KINDS.items()}[kind]
    ec = {v: k for k, v in EQUILIBRIA.items()}[equilibrium]
    return _START.pack(kc, ec, sample_time, n_samples, amplitude, frequency, w0, w1, t_step,
                       disturbance, d_start, duration)


def unpack_start(b: bytes) -> dict:
    if len(b) != _START.size:
        raise ProtocolError(f"START payload must be {_START.size} bytes, got {len(b)}")
    kc, ec, ts, n, a, f, w0, w1, t_step, d, d_start, dur = _START.unpack(b)
    if kc not in KINDS or ec not in EQUILIBRIA:
        raise ProtocolError(f"START: unknown experiment kind {kc} or equilibrium {ec}")
    return dict(kind=KINDS[kc], equilibrium=EQUILIBRIA[ec], sample_time=ts, n_samples=n,
                amplitude=a, frequency=f, w0=w0, w1=w1, t_step=t_step, disturbance=d,
                d_start=d_start, duration=dur)


def pack_controller(A, B, C, D, y0) -> bytes:
    """u8 n (states), u8 2 (inputs), then A (n x n), B (n x 2), C (1 x n), D (1 x 2), y0 (2),
    float64, row-major."""
    import numpy as np
    A, B, C, D = (np.asarray(M, dtype="<f8") for M in (A, B, C, D))
    n = A.shape[0] if A.size else 0
    vals = np.concatenate([A.ravel(), B.ravel(), C.ravel(), D.ravel(),
                           np.asarray(y0, dtype="<f8").ravel()])
    return struct.pack("<BB", n, 2) + vals.tobytes()


def unpack_controller(b: bytes):
    import numpy as np
    if len(b) < 2:
        raise ProtocolError("LOAD_CONTROLLER payload too short")
    n, ny = struct.unpack_from("<BB", b)
    if ny != 2:
        raise ProtocolError(f"LOAD_CONTROLLER: the controller must have 2 inputs, got {ny}")
    count = n * n + 2 * n + n + 2 + 2
    if len(b) != 2 + 8 * count:
        raise ProtocolError(f"LOAD_CONTROLLER payload for {n} states must be {2 + 8 * count} bytes, "
                            f"got {len(b)}")
    v = np.frombuffer(b, dtype="<f8", offset=2).astype(float)
    o = 0
    A = v[o:o + n * n].reshape(n, n); o += n * n
    B = v[o:o + 2 * n].reshape(n, 2); o += 2 * n
    C = v[o:o + n].reshape(1, n); o += n
    D = v[o:o + 2].reshape(1, 2); o += 2
    y0 = v[o:o + 2]
    return A, B, C, D, y0


def finite(*vals) -> bool:
    """All values finite numbers."""
    return all(math.isfinite(v) for v in vals)
