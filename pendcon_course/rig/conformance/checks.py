"""The conformance checks: one per requirement of ``docs/rig-protocol.md``, named by its section.

Each check starts from a known state (a new session: HELLO, RESET, the pendulum at rest hanging),
drives only safe outputs (at most :data:`U_MOVE` V, experiments of at most 2 s, angle limits that
trip early) and returns what it saw; a failed requirement raises :class:`CheckFailed` naming it.
"""
from __future__ import annotations

import math
import struct
import time
from dataclasses import dataclass

import numpy as np

from .. import protocol as P
from .link import Link, LinkError

__all__ = ["CHECKS", "Check", "CheckFailed", "CheckSkipped", "Context", "U_SMALL", "U_MOVE"]

U_SMALL = 0.2
"""[V] the voltage most checks apply."""
U_MOVE = 1.5
"""[V] the largest voltage any check applies (the angle-limit check, with a 0.02 rad limit)."""
ACK, NAK = P.ACK, P.NAK
PI_F32 = float(np.float32(math.pi))


class CheckFailed(Exception):
    """A requirement not met: the message says what was seen."""


class CheckSkipped(Exception):
    """A requirement this endpoint cannot be checked for (the reason)."""


@dataclass
class Check:
    section: str
    name: str
    requirement: str
    fn: object


CHECKS: list[Check] = []


def check(section: str, name: str, requirement: str):
    def deco(fn):
        CHECKS.append(Check(section, name, requirement, fn))
        return fn
    return deco


def f32(v: float) -> float:
    return float(np.float32(v))


def fmt(ans) -> str:
    if ans is None:
        return "no answer"
    typ, code, msg = ans
    if typ == ACK:
        return "ACK"
    return f"NAK {code} ({msg})" if msg else f"NAK {code}"


def is_ack(ans) -> bool:
    return ans is not None and ans[0] == ACK


def is_nak(ans, code) -> bool:
    return ans is not None and ans[0] == NAK and ans[1] == code


def arm_payload(watchdog=0.5, u_limit=U_SMALL, angle_limit=0.5) -> bytes:
    return P.pack_arm(watchdog, u_limit, angle_limit)


def start_payload(kind="step", equilibrium="down-down", sample_time=1e-3, n=50, amplitude=0.0,
                  frequency=0.0, w0=0.0, w1=0.0, t_step=0.0, disturbance=0.0, d_start=0.0) -> bytes:
    return P.pack_start(kind, equilibrium, sample_time, n, amplitude, frequency, w0, w1, t_step,
                        disturbance, d_start, n * sample_time)


def raw_start(kc, ec, ts, n, *rest) -> bytes:
    vals = list(rest) + [0.0] * (8 - len(rest))
    return P._START.pack(kc, ec, ts, n, *vals)


def resend_payload(k0, count) -> bytes:
    return struct.pack("<IH", k0, count)


class Context:
    """The endpoint under test, the current link and what every check shares."""

    def __init__(self, url: str, baudrate: int = 921600):
        self.url = url
        self.baudrate = baudrate
        self.socket = url.startswith("socket://")
        self.link = Link(url, baudrate)
        self.info: P.Info | None = None
        self.naks: list = []          # (type name, message bytes) of every NAK seen
        self.crc_errors = 0
        self.skipped = 0

    # ----- sessions -----
    def reconnect(self) -> Link:
        self.retire(self.link)
        self.link = Link(self.url, self.baudrate)
        return self.link

    def retire(self, link: Link) -> None:
        crc, skipped = link.damage()
        self.crc_errors += crc
        self.skipped += skipped
        for r in link.log:
            if r.frame.type == NAK:
                self.naks.append(r.frame.payload[3:])
        link.log.clear()
        link.close()

    def hello(self) -> P.Info:
        link = self.link
        start = link.mark()
        seq = link.send(P.HELLO)
        r = link.wait_for(lambda r: r.frame.type == P.INFO or (
            r.frame.type == NAK and int.from_bytes(r.frame.payload[:2], "little") == seq), start, 2.0)
        if r is None or r.frame.type != P.INFO:
            raise CheckFailed(f"HELLO answered {'nothing' if r is None else 'NAK'}, expected INFO")
        self.info = P.unpack_info(r.frame.payload)
        return self.info

    @property
    def simulated(self) -> bool:
        return bool(self.info.capabilities & 1)

    @property
    def res(self) -> float:
        return 2 * math.pi / self.info.counts_per_rev

    def cmd(self, msg_type, payload=b"", timeout=1.0, seq=None):
        return self.link.command(msg_type, payload, timeout, seq)

    def sample(self, timeout=0.5) -> P.Sample:
        s = self.link.next_sample(self.link.mark(), timeout)
        if s is None:
            raise CheckFailed(f"no SAMPLE within {timeout} s")
        return s

    def fresh(self) -> None:
        """A new session, no latch, the pendulum at rest hanging (SIM_PLACE or waiting)."""
        self.link.feed = True
        self.hello()
        need(is_ack(self.cmd(P.RESET)), "RESET after HELLO answered ACK")
        if self.simulated:
            need(is_ack(self.cmd(P.SIM_PLACE, bytes([0]))), "SIM_PLACE down-down answered ACK")
            self.link.pump(0.005)
            return
        end = time.monotonic() + 30.0
        while time.monotonic() < end:                 # a real pendulum: wait until it rests
            m = self.link.mark()
            self.link.pump(0.2)
            ss = self.link.samples(m)
            if ss and all(abs(s.phi) <= 2 and abs(s.delta) <= 2 for s in ss):
                return
        raise CheckSkipped("the pendulum did not come to rest hanging within 30 s")

    def arm(self, **kw):
        ans = self.cmd(P.ARM, arm_payload(**kw))
        need(is_ack(ans), f"ARM {kw or ''} answered ACK (got {fmt(ans)})")

    def experiment(self, payload: bytes, n: int, timeout: float = 5.0, during=None):
        """START, collect every sample (RESEND for gaps) and the EXP_END: ({k: Sample}, end)."""
        link = self.link
        start = link.mark()
        ans = self.cmd(P.START_EXPERIMENT, payload)
        need(is_ack(ans), f"START answered ACK (got {fmt(ans)})")
        if during is not None:
            during()
        r = link.wait_for(lambda r: r.frame.type == P.EXP_END, start, timeout)
        need(r is not None, f"EXP_END within {timeout} s")
        end = (int.from_bytes(r.frame.payload[:4], "little"), r.frame.payload[4], r.frame.payload[5])
        got = {s.k: s for s in link.samples(start) if s.k >= 0}
        missing = [k for k in range(end[0]) if k not in got]
        k0 = 0
        while missing and k0 < end[0]:
            k0 = missing[0]
            m = link.mark()
            link.send(P.RESEND, resend_payload(k0, min(1000, end[0] - k0)))
            link.pump(0.2)
            for s in link.samples(m):
                if s.k >= 0:
                    got.setdefault(s.k, s)
            missing = [k for k in range(end[0]) if k not in got]
            if missing and missing[0] == k0:
                break
        return got, end


def need(cond, what: str) -> None:
    if not cond:
        raise CheckFailed(what)


# =====================================================================================
# 1. Transport and sessions
# =====================================================================================

@check("1.3", "hello-info", "HELLO is answered by INFO (48 bytes, version 1) and starts a session "
                            "disarmed with the output at 0")
def _hello(ctx: Context) -> str:
    ctx.link.feed = True
    i = ctx.hello()
    need(i.version == 1, f"INFO version 1 (got {i.version})")
    need(i.counts_per_rev > 0 and i.u_max > 0 and i.idle_sample_time > 0 and i.min_sample_time > 0
         and i.buffer_samples >= 100, f"INFO fields sane (got {i})")
    ctx.link.pump(0.02)
    s = ctx.sample()
    need(not s.flags & P.FLAG["armed"] and s.u == 0.0, f"disarmed, u = 0 after HELLO (flags "
                                                       f"0x{s.flags:02x}, u {s.u})")
    return (f"INFO version {i.version}, {i.name!r}, {i.counts_per_rev} counts/rev, u_max {i.u_max} V, "
            f"idle {i.idle_sample_time} s, min {i.min_sample_time} s, buffer {i.buffer_samples}")


@check("1.2", "single-host", "a second host connecting while one is served gets NAK 12 (or is "
                             "closed) and changes nothing for the first")
def _single_host(ctx: Context) -> str:
    if not ctx.socket:
        raise CheckSkipped("only a network endpoint (socket://) can have a second host")
    ctx.fresh()
    ctx.arm()
    other = Link(ctx.url, ctx.baudrate)
    seen = "closed"
    try:
        other.feed = False
        start = other.mark()
        seq = other.send(P.HELLO)
        r, end = None, time.monotonic() + 2.5
        while r is None and time.monotonic() < end and not other.eof:
            ctx.link.pump(0.005)                      # the first host keeps heartbeating
            r = other.wait_for(lambda r: r.frame.type in (P.INFO, NAK), start, 0.005)
        if r is not None:
            need(r.frame.type == NAK, "the second host got INFO: it was served")
            code = r.frame.payload[2]
            need(code == 12 and int.from_bytes(r.frame.payload[:2], "little") == seq,
                 f"the second host's HELLO answered NAK 12 with its SEQ (got NAK {code})")
            seen = "NAK 12"
    except LinkError:
        pass
    finally:
        other.close()
    try:
        ctx.link.pump(0.05)
        ans = ctx.cmd(P.SET_VOLTAGE, P.pack_setv(0.0, -1))
        s = ctx.sample()
    except LinkError:
        raise CheckFailed("the first host's connection was dropped when a second host connected")
    need(is_ack(ans) and s.flags & P.FLAG["armed"] and s.fault == 0,
         f"the first host still armed and served (SET_VOLTAGE {fmt(ans)}, flags 0x{s.flags:02x}, "
         f"fault {s.fault})")
    ctx.cmd(P.DISARM)
    return f"second host: {seen}; the first still armed, fault 0"


@check("1.4", "latch-survives-reconnect", "a connection lost while armed latches fault 5 (the "
                                          "watchdog's 3 on a link that cannot tell), which a new "
                                          "connection still sees: ARM NAK 4 until RESET; the "
                                          "experiment buffer is kept")
def _reconnect(ctx: Context) -> str:
    ctx.fresh()
    ctx.arm()
    got, end = ctx.experiment(start_payload("step", n=20, amplitude=0.1), 20)
    need(end[:2] == (20, 0), f"the step ended normally (EXP_END {end})")
    ctx.arm(watchdog=0.1)
    ctx.link.close()                                # abruptly: no DISARM
    time.sleep(0.4)                                 # longer than the watchdog (links that cannot tell)
    ctx.reconnect()
    ctx.hello()
    ctx.link.pump(0.02)
    s = ctx.sample()
    allowed = (5,) if ctx.socket else (3, 5)
    need(s.fault in allowed and not s.flags & P.FLAG["armed"],
         f"after reconnecting: fault {allowed} latched, disarmed (got fault {s.fault}, flags "
         f"0x{s.flags:02x})")
    if s.fault == 5:
        ans = ctx.cmd(P.ARM, arm_payload())
        need(is_nak(ans, 4), f"ARM with the disconnect latched answered NAK 4 (got {fmt(ans)})")
    m = ctx.link.mark()
    ctx.link.send(P.RESEND, resend_payload(0, 5))
    ctx.link.pump(0.2)
    old = [x for x in ctx.link.samples(m) if x.k >= 0]
    need([x.k for x in old] == [0, 1, 2, 3, 4] and all(old[j].u == got[j].u for j in range(5)),
         f"RESEND after reconnecting serves the last experiment (got k {[x.k for x in old]})")
    need(is_ack(ctx.cmd(P.RESET)), "RESET answered ACK")
    ctx.arm()
    ctx.cmd(P.DISARM)
    return f"fault {s.fault} latched across the reconnection; RESEND served the old buffer"


# =====================================================================================
# 2. Frames
# =====================================================================================

def _ping(link: Link, value: float, raw=None, before=b""):
    start = link.mark()
    frame = raw if raw is not None else P.encode(P.PING, link.next_seq(), struct.pack("<d", value))
    link.raw(before + frame)
    r = link.wait_for(lambda r: r.frame.type == P.PONG and r.frame.payload[:8] == struct.pack(
        "<d", value), start, 0.5)
    return r


@check("2.3", "bad-crc-skipped", "a frame with a bad CRC is ignored and the valid frame right "
                                 "behind it is answered")
def _bad_crc(ctx: Context) -> str:
    ctx.fresh()
    link = ctx.link
    bad = bytearray(P.encode(P.PING, link.next_seq(), struct.pack("<d", 1.25)))
    bad[-1] ^= 0x01
    start = link.mark()
    r = _ping(link, 2.5, before=bytes(bad))
    need(r is not None, "the good PING behind a damaged one answered")
    link.pump(0.05)
    pongs = [x for x in link.log[start:] if x.frame.type == P.PONG]
    need(all(x.frame.payload[:8] != struct.pack("<d", 1.25) for x in pongs),
         "the damaged PING was not answered")
    return "damaged PING ignored, the next answered"


@check("2.3", "truncated-skipped", "a truncated frame (its LEN larger than what follows) does not "
                                   "hold up the complete frame behind it")
def _truncated(ctx: Context) -> str:
    ctx.fresh()
    link = ctx.link
    big = P.encode(P.LOAD_CONTROLLER, link.next_seq(), bytes(4000))
    t0 = time.monotonic()
    r = _ping(link, 3.5, before=big[:40])
    need(r is not None, "the PING behind a truncated 4000-byte frame answered within 0.5 s")
    return f"answered after {1e3 * (r.wall - t0):.1f} ms"


@check("2.3", "garbage-skipped", "bytes that are not frames (including stray 0xA5) are skipped")
def _garbage(ctx: Context) -> str:
    ctx.fresh()
    rng = np.random.default_rng(7)
    junk = bytes(rng.integers(0, 256, 300, dtype=np.uint8)) + b"\xa5\x00\x00\xa5\xff\xff"
    r = _ping(ctx.link, 4.5, before=junk)
    need(r is not None, "a PING after 306 bytes of garbage answered")
    return "answered"


# =====================================================================================
# 3. Answers
# =====================================================================================

@check("3.1", "unknown-type-nak1", "a command of an unknown type gets NAK 1 with its SEQ")
def _unknown(ctx: Context) -> str:
    ctx.fresh()
    ans = ctx.cmd(0x55, b"\x01\x02")
    need(is_nak(ans, 1), f"type 0x55 answered NAK 1 (got {fmt(ans)})")
    return fmt(ans)


@check("3.1", "malformed-nak2", "a frame whose payload does not fit its type gets NAK 2 (any type; "
                                "ESTOP is executed whatever its payload)")
def _malformed(ctx: Context) -> str:
    ctx.fresh()
    cases = [(P.HELLO, b"\x00"), (P.HEARTBEAT, b"\x00"), (P.ARM, bytes(11)), (P.DISARM, b"\x00"),
             (P.RESET, b"\x00"), (P.SET_VOLTAGE, bytes(7)), (P.LOAD_CONTROLLER, b"\x01"),
             (P.START_EXPERIMENT, bytes(77)), (P.STOP_EXPERIMENT, b"\x00"), (P.RESEND, bytes(5)),
             (P.PING, bytes(7)), (P.SIM_PLACE, b"")]
    seen, bad = [], []
    for typ, payload in cases:
        ans = ctx.cmd(typ, payload)
        name = P.NAMES.get(typ, hex(typ))
        seen.append(f"{name}: {fmt(ans)[:6]}")
        if not is_nak(ans, 2):
            bad.append(f"{name} with {len(payload)} bytes: {fmt(ans)}")
    need(not bad, "NAK 2 expected: " + "; ".join(bad))
    ans = ctx.cmd(P.ESTOP, b"\x00\x01")
    ctx.link.pump(0.01)
    s = ctx.sample()
    need(is_ack(ans) and s.fault == 1, f"ESTOP with a payload: ACK and fault 1 (got {fmt(ans)}, "
                                       f"fault {s.fault})")
    ctx.cmd(P.RESET)
    return ", ".join(seen) + "; ESTOP with payload: ACK, latched"


def _answer_index(link: Link, seq: int, start: int) -> int:
    """Index in the link's log of the first ACK/NAK to ``seq`` at or after ``start``."""
    for i in range(start, len(link.log)):
        f = link.log[i].frame
        if f.type in (ACK, NAK) and int.from_bytes(f.payload[:2], "little") == seq:
            return i
    raise CheckFailed(f"no answer to SEQ {seq}")


@check("3.2", "duplicate-not-rerun", "a command resent with the same SEQ, TYPE and PAYLOAD is "
                                     "answered again but not executed again; a new payload is")
def _duplicates(ctx: Context) -> str:
    ctx.fresh()
    ctx.arm()
    link = ctx.link
    frame_a = P.encode(P.SET_VOLTAGE, link.next_seq(), P.pack_setv(0.15, -1))
    seq_a = link.seq
    m = link.mark()
    link.raw(frame_a)
    need(is_ack(link.answer(seq_a, m)), "SET_VOLTAGE 0.15 V answered ACK")
    need(is_ack(ctx.cmd(P.SET_VOLTAGE, P.pack_setv(0.05, -1))), "SET_VOLTAGE 0.05 V answered ACK")
    m = link.mark()
    link.raw(frame_a)                                         # the first one again
    ans = link.answer(seq_a, m)
    need(is_ack(ans), f"the resent SET_VOLTAGE answered ACK again (got {fmt(ans)})")
    link.pump(0.03)
    us = {s.u for s in link.samples(_answer_index(link, seq_a, m) + 1)}
    need(us == {f32(0.05)}, f"the output stays 0.05 V after the resend (saw {sorted(us)})")
    m = link.mark()
    link.raw(P.encode(P.SET_VOLTAGE, seq_a, P.pack_setv(0.1, -1)))   # same SEQ, new payload
    need(is_ack(link.answer(seq_a, m)), "same SEQ with a new payload answered ACK")
    link.pump(0.03)
    us = {s.u for s in link.samples(_answer_index(link, seq_a, m) + 1)}
    need(us == {f32(0.1)}, f"same SEQ, new payload executed: 0.1 V (saw {sorted(us)})")
    ctx.cmd(P.DISARM)
    return "resent command answered, not re-run; new payload run"


@check("4.2", "nak-messages", "every NAK carries the command's SEQ, a code and a one-line UTF-8 "
                              "message of at most 400 bytes")
def _nak_messages(ctx: Context) -> str:
    msgs = list(ctx.naks) + [r.frame.payload[3:] for r in ctx.link.log if r.frame.type == NAK]
    bad = []
    for m in msgs:
        try:
            text = m.decode("utf-8")
        except UnicodeDecodeError:
            bad.append(repr(m[:40]))
            continue
        if len(m) > 400 or "\n" in text or "\r" in text:
            bad.append(text[:40])
    if not msgs:
        raise CheckSkipped("no NAK seen (run the other checks first)")
    need(not bad, f"{len(bad)} bad messages: {bad[:3]}")
    return f"{len(msgs)} NAKs, all one-line UTF-8 <= 400 bytes"


# =====================================================================================
# 4. Command checks and their order
# =====================================================================================

@check("4.4", "set-voltage-answers", "SET_VOLTAGE: NAK 3 disarmed, NAK 4 with a fault latched, "
                                     "NAK 7 during a waveform experiment, NAK 6 beyond u_limit")
def _setv_answers(ctx: Context) -> str:
    ctx.fresh()
    a3 = ctx.cmd(P.SET_VOLTAGE, P.pack_setv(0.1, -1))
    need(is_nak(a3, 3), f"disarmed: NAK 3 (got {fmt(a3)})")
    ctx.arm()
    a6 = ctx.cmd(P.SET_VOLTAGE, P.pack_setv(U_SMALL * 2, -1))
    need(is_nak(a6, 6), f"beyond u_limit: NAK 6 (got {fmt(a6)})")
    ans = ctx.cmd(P.START_EXPERIMENT, start_payload("step", n=500, amplitude=0.05))
    need(is_ack(ans), f"START step answered ACK (got {fmt(ans)})")
    a7 = ctx.cmd(P.SET_VOLTAGE, P.pack_setv(0.1, -1))
    ctx.cmd(P.STOP_EXPERIMENT)
    need(is_nak(a7, 7), f"during a step: NAK 7 (got {fmt(a7)})")
    ctx.link.pump(0.02)
    ctx.cmd(P.ESTOP)
    a4 = ctx.cmd(P.SET_VOLTAGE, P.pack_setv(0.1, -1))
    need(is_nak(a4, 4), f"fault latched: NAK 4 (got {fmt(a4)})")
    ctx.cmd(P.RESET)
    return f"disarmed {fmt(a3)[:5]}, range {fmt(a6)[:5]}, running {fmt(a7)[:5]}, latched {fmt(a4)[:5]}"


@check("4.4", "start-answers", "START: NAK 3 disarmed, 4 latched, 5 not finite, 6 out of range "
                               "(kind, sample time, samples), 8 no controller, 9 not at the "
                               "equilibrium")
def _start_answers(ctx: Context) -> str:
    ctx.fresh()
    got = {}
    got[3] = ctx.cmd(P.START_EXPERIMENT, start_payload("step", n=20, amplitude=0.05))
    ctx.arm()
    info = ctx.info
    cases = {
        "NaN sample time": (5, raw_start(1, 0, float("nan"), 20)),
        "inf amplitude": (5, raw_start(1, 0, 1e-3, 20, float("inf"))),
        "kind 9": (6, raw_start(9, 0, 1e-3, 20)),
        "equilibrium 7": (6, raw_start(1, 7, 1e-3, 20)),
        "sample time below min": (6, raw_start(1, 0, info.min_sample_time / 2, 20)),
        "1 sample": (6, raw_start(1, 0, 1e-3, 1)),
        "more samples than the buffer": (6, raw_start(1, 0, 1e-3, info.buffer_samples + 1)),
        "closed loop, no controller": (8, start_payload("closed_loop", n=20)),
        "up-up while hanging": (9, start_payload("free", "up-up", n=20)),
    }
    bad = [] if is_nak(got[3], 3) else [f"disarmed: {fmt(got[3])}"]
    for what, (code, payload) in cases.items():
        ans = ctx.cmd(P.START_EXPERIMENT, payload)
        if not is_nak(ans, code):
            bad.append(f"{what}: expected NAK {code}, got {fmt(ans)}")
            if is_ack(ans):
                ctx.cmd(P.STOP_EXPERIMENT)
                ctx.link.pump(0.05)
                ctx.arm()
    ctx.cmd(P.ESTOP)
    ans = ctx.cmd(P.START_EXPERIMENT, start_payload("step", n=20, amplitude=0.05))
    if not is_nak(ans, 4):
        bad.append(f"latched: expected NAK 4, got {fmt(ans)}")
    ctx.cmd(P.RESET)
    need(not bad, "; ".join(bad))
    return f"{len(cases) + 2} refusals with the documented codes"


@check("4.4", "arm-answers", "ARM: NAK 5 not finite, NAK 6 watchdog outside [3 idle periods, 10 s], "
                             "u_limit outside (0, u_max], angle_limit outside (0, pi]; pi as f32 "
                             "accepted")
def _arm_answers(ctx: Context) -> str:
    ctx.fresh()
    idle = ctx.info.idle_sample_time
    above_pi = float(np.nextafter(np.float32(math.pi), np.float32(4)))
    cases = [("NaN watchdog", 5, (float("nan"), 0.1, 0.5)), ("inf u_limit", 5, (0.1, float("inf"), 0.5)),
             ("watchdog 2 idle periods", 6, (2 * idle, 0.1, 0.5)), ("watchdog 11 s", 6, (11.0, 0.1, 0.5)),
             ("u_limit 0", 6, (0.1, 0.0, 0.5)), ("u_limit above u_max", 6, (0.1, 2 * ctx.info.u_max, 0.5)),
             ("angle_limit 0", 6, (0.1, 0.1, 0.0)), ("angle_limit next f32 above pi", 6, (0.1, 0.1, above_pi))]
    bad = []
    for what, code, args in cases:
        ans = ctx.cmd(P.ARM, P.pack_arm(*args))
        if not is_nak(ans, code):
            bad.append(f"{what}: expected NAK {code}, got {fmt(ans)}")
    ans = ctx.cmd(P.ARM, P.pack_arm(0.1, 0.1, PI_F32))
    if not is_ack(ans):
        bad.append(f"angle_limit = pi as f32 (3.1415927): expected ACK, got {fmt(ans)}")
    ans = ctx.cmd(P.ARM, P.pack_arm(3 * idle, 0.1, 0.5))
    if not is_ack(ans):
        bad.append(f"watchdog of 3 idle periods: expected ACK, got {fmt(ans)}")
    ctx.link.pump(0)
    ctx.cmd(P.DISARM)
    need(not bad, "; ".join(bad))
    return f"{len(cases)} refusals, pi (f32) and 3 idle periods accepted"


@check("7.2", "arm-while-running", "ARM during a running experiment is refused with NAK 7 (its "
                                   "limits cannot change mid-run)")
def _arm_running(ctx: Context) -> str:
    ctx.fresh()
    ctx.arm(u_limit=0.1)
    ans = ctx.cmd(P.START_EXPERIMENT, start_payload("step", n=1000, amplitude=0.05))
    need(is_ack(ans), f"START answered ACK (got {fmt(ans)})")
    a = ctx.cmd(P.ARM, arm_payload(u_limit=U_SMALL))
    ctx.cmd(P.STOP_EXPERIMENT)
    ctx.link.pump(0.02)
    need(is_nak(a, 7), f"ARM while running: NAK 7 (got {fmt(a)})")
    return fmt(a)


# =====================================================================================
# 5. Timing
# =====================================================================================

@check("5.2", "idle-stream", "outside experiments one SAMPLE per idle period: tick +1, t + "
                             "idle_sample_time, k = -1, at the idle rate in real time")
def _idle_stream(ctx: Context) -> str:
    ctx.fresh()
    link = ctx.link
    m = link.mark()
    t0 = time.monotonic()
    link.pump(0.8)
    ss = link.samples(m)
    wall = time.monotonic() - t0
    ts = ctx.info.idle_sample_time
    need(len(ss) > 10, f"samples streamed ({len(ss)})")
    ticks = np.diff([s.tick for s in ss])
    dts = np.diff([s.t for s in ss])
    need(np.all(ticks == 1), f"consecutive ticks (steps {sorted(set(ticks.tolist()))[:5]})")
    need(np.allclose(dts, ts, rtol=1e-6, atol=1e-9), f"t steps by {ts} s (saw {dts.min()}..{dts.max()})")
    need(all(s.k == -1 for s in ss), "k = -1 outside experiments")
    rate = len(ss) / wall
    need(0.5 / ts <= rate <= 1.5 / ts, f"about {1 / ts:.0f} samples/s in real time (saw {rate:.0f})")
    return f"{len(ss)} samples in {wall:.2f} s ({rate:.0f}/s), ticks and t consecutive"


@check("5.1", "command-effect", "a command takes effect at the next period: the first SAMPLE after "
                                "its ACK shows it (SET_VOLTAGE's u, ESTOP's u = 0 and latch)")
def _command_effect(ctx: Context) -> str:
    ctx.fresh()
    ctx.arm()
    link = ctx.link
    m = link.mark()
    seq = link.send(P.SET_VOLTAGE, P.pack_setv(0.1, -1))
    need(is_ack(link.answer(seq, m)), "SET_VOLTAGE answered ACK")
    s = link.next_sample(_answer_index(link, seq, m) + 1)
    need(s is not None and s.u == f32(0.1), f"the first SAMPLE after the ACK has u = 0.1 V (got "
                                            f"{None if s is None else s.u})")
    m = link.mark()
    seq = link.send(P.ESTOP)
    need(is_ack(link.answer(seq, m)), "ESTOP answered ACK")
    s2 = link.next_sample(_answer_index(link, seq, m) + 1)
    need(s2 is not None and s2.u == 0.0 and s2.fault == 1 and s2.flags & P.FLAG["estop"]
         and not s2.flags & P.FLAG["armed"], f"the first SAMPLE after ESTOP's ACK: u 0, fault 1, "
                                             f"disarmed (got {s2})")
    ctx.cmd(P.RESET)
    return "SET_VOLTAGE and ESTOP visible in the first SAMPLE after their ACK"


@check("5.3", "step-experiment", "a step experiment: ACK, every sample k = 0..n-1 (stream or "
                                 "RESEND), u per the waveform, EXP_END (n, 0, 0), then disarmed")
def _step(ctx: Context) -> str:
    ctx.fresh()
    ctx.arm()
    n, ts, a, t_step = 60, 1e-3, 0.15, 0.02
    got, end = ctx.experiment(start_payload("step", n=n, sample_time=ts, amplitude=a, t_step=t_step), n)
    need(end == (n, 0, 0), f"EXP_END ({n}, 0, 0) (got {end})")
    need(sorted(got) == list(range(n)), f"samples 0..{n - 1} (got {len(got)})")
    want = [f32(a) if k * ts >= t_step - 1e-12 else 0.0 for k in range(n)]
    us = [got[k].u for k in range(n)]
    need(us == want, f"u per the step (first differing k: "
                     f"{next((k for k in range(n) if us[k] != want[k]), None)})")
    need(all(got[k].flags & P.FLAG["running"] for k in range(n)), "running flag on every sample")
    s = ctx.sample()
    need(s.k == -1 and not s.flags & P.FLAG["armed"], f"after EXP_END: k -1, disarmed (got k {s.k}, "
                                                      f"flags 0x{s.flags:02x})")
    return f"{n} samples, EXP_END {end}, disarmed after"


@check("5.5", "waveforms", "sine and chirp samples are a sin(w t) and a sin(w0 (e^(c t) - 1) / c), "
                           "t = k sample_time, rounded to f32")
def _waveforms(ctx: Context) -> str:
    ctx.fresh()
    n, ts, a = 100, 1e-3, 0.1
    worst = 0.0
    for kind, kw in (("sine", dict(frequency=60.0)), ("chirp", dict(w0=10.0, w1=200.0))):
        ctx.arm()
        got, end = ctx.experiment(start_payload(kind, n=n, sample_time=ts, amplitude=a, **kw), n)
        need(end == (n, 0, 0) and len(got) == n, f"{kind}: {n} samples, EXP_END (n, 0, 0) (got {end})")
        for k in range(n):
            t = k * ts
            if kind == "sine":
                w = a * math.sin(kw["frequency"] * t)
            else:
                c = math.log(kw["w1"] / kw["w0"]) / (n * ts)
                w = a * math.sin(kw["w0"] * (math.exp(c * t) - 1) / c)
            err = abs(got[k].u - f32(w))
            worst = max(worst, err)
            need(err <= 1e-6, f"{kind} sample {k}: u {got[k].u} vs {f32(w)}")
    return f"sine and chirp within {worst:.1e} V of the formulas"


@check("5.3", "resend", "RESEND serves the buffered samples again; NAK 6 for a range outside the "
                        "buffer or a count outside 1..1000")
def _resend(ctx: Context) -> str:
    ctx.fresh()
    ctx.arm()
    n = 30
    got, end = ctx.experiment(start_payload("step", n=n, amplitude=0.1), n)
    link = ctx.link
    m = link.mark()
    link.send(P.RESEND, resend_payload(0, n))
    link.pump(0.15)
    again = [s for s in link.samples(m) if s.k >= 0]
    need([s.k for s in again] == list(range(n)) and all(s == got[s.k] for s in again),
         f"RESEND 0..{n - 1} returned the same samples (got {len(again)})")
    m = link.mark()
    link.send(P.RESEND, resend_payload(25, 10))
    link.pump(0.1)
    part = [s.k for s in link.samples(m) if s.k >= 0]
    need(part == [25, 26, 27, 28, 29], f"RESEND 25+10 returned 25..29 (got {part})")
    bad = []
    for what, pl in (("k0 = n", resend_payload(n, 1)), ("count 0", resend_payload(0, 0)),
                     ("count 1001", resend_payload(0, 1001))):
        ans = ctx.cmd(P.RESEND, pl)
        if not is_nak(ans, 6):
            bad.append(f"{what}: {fmt(ans)}")
    need(not bad, "NAK 6 expected: " + "; ".join(bad))
    return "RESEND exact; out of range NAK 6"


def _end_early(ctx: Context, msg_type: int, reason: int, fault: int) -> str:
    ctx.fresh()
    ctx.arm()
    n = 1500
    link = ctx.link

    def during():
        link.pump(0.05)
        link.send(msg_type)
    got, end = ctx.experiment(start_payload("step", n=n, amplitude=0.1), n, during=during)
    need(end[1:] == (reason, fault) and end[0] < n, f"EXP_END (n < {n}, {reason}, {fault}) (got {end})")
    need(sorted(got) == list(range(end[0])), f"samples 0..{end[0] - 1} (got {len(got)})")
    last = got[end[0] - 1]
    need(last.u == 0.0 and last.fault == fault, f"the last buffered sample has u = 0, fault {fault} "
                                                f"(got u {last.u}, fault {last.fault})")
    need(all(got[k].u == f32(0.1) for k in range(end[0] - 1)), "every earlier sample u = 0.1 V")
    s = ctx.sample()
    need(not s.flags & P.FLAG["armed"] and s.u == 0.0, "disarmed after")
    ctx.cmd(P.RESET)
    return f"EXP_END {end}; sample {end[0] - 1} (the last) has u = 0"


@check("5.4", "estop-ends-with-zero-sample", "ESTOP during an experiment: EXP_END reason 2 fault 1; "
                                             "the last buffered sample has u = 0 and fault 1")
def _estop_mid(ctx: Context) -> str:
    return _end_early(ctx, P.ESTOP, 2, 1)


@check("5.4", "stop-ends-with-zero-sample", "STOP during an experiment: EXP_END reason 1; the last "
                                            "buffered sample has u = 0; then disarmed")
def _stop_mid(ctx: Context) -> str:
    return _end_early(ctx, P.STOP_EXPERIMENT, 1, 0)


@check("5.5", "controller-law", "closed loop: u[k] = C x[k] + D e[k], x[k+1] = A x[k] + B e[k], "
                                "e = (delta, phi) - y0 from the same sample's counts (no delay)")
def _controller_law(ctx: Context) -> str:
    ctx.fresh()
    A, B, C, D, y0 = [[0.5]], [[1.0, 0.0]], [[1.0]], [[0.0, 2.0]], [0.01, 0.02]
    need(is_ack(ctx.cmd(P.LOAD_CONTROLLER, P.pack_controller(A, B, C, D, y0))),
         "LOAD_CONTROLLER answered ACK")
    ctx.arm()
    n = 80
    got, end = ctx.experiment(start_payload("closed_loop", n=n), n)
    need(end == (n, 0, 0), f"EXP_END ({n}, 0, 0) (got {end})")
    x, worst = 0.0, 0.0
    for k in range(n):
        s = got[k]
        e_d, e_p = s.delta * ctx.res - y0[0], s.phi * ctx.res - y0[1]
        u = x + 2.0 * e_p
        x = 0.5 * x + e_d
        worst = max(worst, abs(s.u - f32(u)))
        need(abs(s.u - f32(u)) <= 1e-6, f"sample {k}: u {s.u} vs {f32(u)} from its own counts")
    return f"{n} samples within {worst:.1e} V of the law"


@check("5.6", "host-loop", "host loop: the device applies the last SET_VOLTAGE from the next "
                           "sample on and reports its ref")
def _host_loop(ctx: Context) -> str:
    ctx.fresh()
    ctx.arm()
    link = ctx.link
    n, ts = 30, 0.01
    answered = set()

    def during():
        end = time.monotonic() + n * ts + 1.0
        while time.monotonic() < end:
            link.pump(0.002)
            for r in link.log[-20:]:
                s = r.sample
                if s is not None and s.k >= 0 and s.k not in answered and s.k < n - 2:
                    answered.add(s.k)
                    link.send(P.SET_VOLTAGE, P.pack_setv(0.05, s.k))
            if any(r.frame.type == P.EXP_END for r in link.log[-5:]):
                return
    got, end = ctx.experiment(start_payload("host_loop", n=n, sample_time=ts), n, during=during)
    need(end == (n, 0, 0), f"EXP_END ({n}, 0, 0) (got {end})")
    bad = [k for k, s in got.items() if s.ref >= 0 and not (s.ref < k and s.u == f32(0.05))]
    need(not bad, f"samples with ref >= 0 have ref < k and u = 0.05 V (bad: {bad[:5]})")
    need(got[0].ref == -1 and got[0].u == 0.0, "sample 0: ref -1, u 0")
    late = [k - got[k].ref for k in got if got[k].ref >= 0]
    need(late, "some SET_VOLTAGE applied")
    return f"{len(late)} samples applied a host command, delay {min(late)}..{max(late)} samples"


# =====================================================================================
# 7. Safety
# =====================================================================================

@check("7.3", "nan-zeroes-output", "a SET_VOLTAGE that is not finite gets NAK 5 and sets the output "
                                   "to 0")
def _nan(ctx: Context) -> str:
    ctx.fresh()
    ctx.arm()
    seen = []
    for bad in (float("nan"), float("inf"), float("-inf")):
        need(is_ack(ctx.cmd(P.SET_VOLTAGE, P.pack_setv(0.1, -1))), "SET_VOLTAGE 0.1 V answered ACK")
        ans = ctx.cmd(P.SET_VOLTAGE, P.pack_setv(bad, -1))
        ctx.link.pump(0.01)
        s = ctx.sample()
        need(is_nak(ans, 5) and s.u == 0.0, f"SET_VOLTAGE {bad}: NAK 5 and u = 0 (got {fmt(ans)}, "
                                            f"u {s.u})")
        seen.append(f"{bad}: NAK 5, u 0")
    ctx.cmd(P.DISARM)
    return "; ".join(seen)


@check("7.3", "range-zeroes-output", "a SET_VOLTAGE beyond +-u_limit gets NAK 6 and sets the output "
                                     "to 0; waveforms are clamped to +-u_limit (flag 0x10)")
def _range(ctx: Context) -> str:
    ctx.fresh()
    ctx.arm(u_limit=0.1)
    need(is_ack(ctx.cmd(P.SET_VOLTAGE, P.pack_setv(0.05, -1))), "SET_VOLTAGE 0.05 V answered ACK")
    ans = ctx.cmd(P.SET_VOLTAGE, P.pack_setv(-0.3, -1))
    ctx.link.pump(0.01)
    s = ctx.sample()
    need(is_nak(ans, 6) and s.u == 0.0, f"-0.3 V beyond 0.1 V: NAK 6, u 0 (got {fmt(ans)}, u {s.u})")
    ctx.arm(u_limit=0.1)
    got, end = ctx.experiment(start_payload("step", n=20, amplitude=0.3), 20)
    bad = [k for k in range(end[0]) if not (got[k].u == f32(0.1) and got[k].flags & P.FLAG["clamped"])]
    need(end == (20, 0, 0) and not bad, f"step 0.3 V clamped to 0.1 V, flag 0x10 (bad k {bad[:5]})")
    return "NAK 6 zeroed the output; step clamped"


@check("7.4", "angle-limit", "armed, a joint beyond angle_limit of its reference latches fault 2: "
                             "output 0 in that sample, disarmed, ARM NAK 4 until RESET")
def _angle_limit(ctx: Context) -> str:
    ctx.fresh()
    ctx.arm(u_limit=U_MOVE, angle_limit=0.02)
    link = ctx.link
    m = link.mark()
    need(is_ack(ctx.cmd(P.SET_VOLTAGE, P.pack_setv(U_MOVE, -1))), f"SET_VOLTAGE {U_MOVE} V answered ACK")
    r = link.wait_for(lambda r: r.sample is not None and r.sample.fault != 0, m, 2.0)
    if r is None:
        ctx.cmd(P.DISARM)
        raise CheckFailed(f"no fault within 2 s at {U_MOVE} V with a 0.02 rad limit")
    s = r.sample
    res = ctx.res
    need(s.fault == 2 and s.u == 0.0 and not s.flags & P.FLAG["armed"] and s.flags & P.FLAG["estop"],
         f"fault 2, u 0, disarmed in the tripping sample (got fault {s.fault}, u {s.u})")
    before = [x for x in link.samples(m) if x.tick < s.tick]
    over = [x for x in before if x.flags & P.FLAG["armed"] and max(abs(x.phi), abs(x.delta)) * res > 0.02]
    need(not over, f"no armed sample beyond the limit before the trip ({len(over)})")
    ans = ctx.cmd(P.ARM, arm_payload())
    need(is_nak(ans, 4), f"ARM after the trip: NAK 4 (got {fmt(ans)})")
    need(is_ack(ctx.cmd(P.RESET)), "RESET answered ACK")
    ctx.arm()
    ctx.cmd(P.DISARM)
    return (f"tripped at phi {s.phi * res:.4f}, delta {s.delta * res:.4f} rad; ARM NAK 4 until RESET")


@check("7.4", "up-up-reference", "ARM takes each joint's reference as the multiple of pi nearest its "
                                 "reading: armed upright it does not trip, and START up-up runs")
def _up_up(ctx: Context) -> str:
    ctx.fresh()
    if not ctx.simulated:
        raise CheckSkipped("needs SIM_PLACE (a simulated device): on a real rig, hold it upright")
    need(is_ack(ctx.cmd(P.SIM_PLACE, bytes([1]))), "SIM_PLACE up-up answered ACK")
    ctx.arm(angle_limit=0.3)
    ctx.link.pump(0.02)
    s = ctx.sample()
    need(s.fault == 0 and s.flags & P.FLAG["armed"], f"armed upright without a trip (fault {s.fault})")
    got, end = ctx.experiment(start_payload("free", "up-up", n=20), 20)
    need(end == (20, 0, 0), f"a free experiment at up-up ran to its end (EXP_END {end})")
    phi = [got[k].phi * ctx.res for k in range(20)]
    ctx.cmd(P.SIM_PLACE, bytes([0]))
    return f"armed and ran at up-up, phi {min(phi):.3f}..{max(phi):.3f} rad"


@check("7.5", "controller-checks", "LOAD_CONTROLLER with NaN gets NAK 5; a controller output that "
                                   "is not finite latches fault 4 (last sample u = 0)")
def _controller(ctx: Context) -> str:
    ctx.fresh()
    nan = ctx.cmd(P.LOAD_CONTROLLER, P.pack_controller([[float("nan")]], [[1, 1]], [[0.0]], [[0, 0]],
                                                       [0, 0]))
    need(is_nak(nan, 5), f"a NaN matrix: NAK 5 (got {fmt(nan)})")
    # x grows 5000x per sample from e = -0.002 rad and overflows; u = 0 * x is 0 until it is NaN
    div = P.pack_controller([[5000.0]], [[1.0, 1.0]], [[0.0]], [[0.0, 0.0]], [0.001, 0.001])
    need(is_ack(ctx.cmd(P.LOAD_CONTROLLER, div)), "LOAD_CONTROLLER answered ACK")
    ctx.arm(u_limit=0.1)
    got, end = ctx.experiment(start_payload("closed_loop", n=1000), 1000)
    need(end[1:] == (2, 4) and end[0] < 1000, f"EXP_END (n, 2, 4) (got {end})")
    last = got[end[0] - 1]
    need(last.u == 0.0 and last.fault == 4 and all(got[k].u == 0.0 for k in got),
         f"u = 0 throughout, fault 4 in the last sample (got {last})")
    ctx.cmd(P.RESET)
    return f"NaN matrix NAK 5; diverging controller latched fault 4 at sample {end[0] - 1}"


@check("7.6", "watchdog", "armed and no valid frame for longer than the ARM's watchdog: output 0, "
                          "disarmed, fault 3 and flag 0x04 until the next ARM (no RESET needed)")
def _watchdog(ctx: Context) -> str:
    ctx.fresh()
    wd = 0.05
    ctx.arm(watchdog=wd)
    need(is_ack(ctx.cmd(P.SET_VOLTAGE, P.pack_setv(0.05, -1))), "SET_VOLTAGE answered ACK")
    link = ctx.link
    link.feed = False
    m = link.mark()
    t_silent = link.last_tx
    r = link.wait_for(lambda r: r.sample is not None and r.sample.flags & P.FLAG["watchdog"], m, 1.0)
    link.feed = True
    if r is None:
        ctx.cmd(P.DISARM)
        raise CheckFailed(f"no watchdog trip within 1 s of silence (watchdog {wd} s)")
    s, after = r.sample, r.wall - t_silent
    need(s.u == 0.0 and s.fault == 3 and not s.flags & P.FLAG["armed"],
         f"u 0, fault 3, disarmed (got u {s.u}, fault {s.fault}, flags 0x{s.flags:02x})")
    need(wd - 0.005 <= after <= wd + 0.25, f"tripped {after * 1e3:.0f} ms after the last frame "
                                           f"(watchdog {wd * 1e3:.0f} ms)")
    before = [x for x in link.samples(m) if x.tick < s.tick]
    need(all(x.u == f32(0.05) for x in before), "the output stayed on until the trip")
    ans = ctx.cmd(P.ARM, arm_payload())
    link.pump(0.01)
    s2 = ctx.sample()
    need(is_ack(ans) and not s2.flags & P.FLAG["watchdog"] and s2.fault == 0,
         f"ARM clears the watchdog latch (got {fmt(ans)}, flags 0x{s2.flags:02x})")
    ctx.cmd(P.DISARM)
    return f"tripped {after * 1e3:.0f} ms after the last frame (watchdog {wd * 1e3:.0f} ms); ARM cleared it"


@check("7.7", "estop-latch", "ESTOP latches fault 1: output 0, disarmed; ARM and SET_VOLTAGE NAK 4 "
                             "until RESET, then ARM")
def _estop(ctx: Context) -> str:
    ctx.fresh()
    ctx.arm()
    need(is_ack(ctx.cmd(P.ESTOP)), "ESTOP answered ACK")
    ctx.link.pump(0.01)
    s = ctx.sample()
    a1 = ctx.cmd(P.ARM, arm_payload())
    a2 = ctx.cmd(P.SET_VOLTAGE, P.pack_setv(0.05, -1))
    r1 = ctx.cmd(P.RESET)
    ctx.link.pump(0.01)
    s2 = ctx.sample()
    a3 = ctx.cmd(P.ARM, arm_payload())
    ctx.cmd(P.DISARM)
    need(s.fault == 1 and s.u == 0.0 and s.flags & P.FLAG["estop"], f"fault 1 latched (got {s})")
    need(is_nak(a1, 4) and is_nak(a2, 4), f"ARM / SET_VOLTAGE NAK 4 (got {fmt(a1)}, {fmt(a2)})")
    need(is_ack(r1) and s2.fault == 0 and not s2.flags & P.FLAG["armed"], "RESET clears, stays disarmed")
    need(is_ack(a3), f"ARM after RESET: ACK (got {fmt(a3)})")
    return "latched until RESET, then ARM"


@check("7.10", "sim-place", "SIM_PLACE: NAK 10 on a real device; on a simulated one NAK 11 while "
                            "armed, ACK disarmed")
def _sim_place(ctx: Context) -> str:
    ctx.fresh()
    if not ctx.simulated:
        ans = ctx.cmd(P.SIM_PLACE, bytes([0]))
        need(is_nak(ans, 10), f"SIM_PLACE on a real device: NAK 10 (got {fmt(ans)})")
        return fmt(ans)
    ctx.arm()
    ans = ctx.cmd(P.SIM_PLACE, bytes([1]))
    ctx.link.pump(0.01)
    s = ctx.sample()
    need(is_nak(ans, 11), f"SIM_PLACE while armed: NAK 11 (got {fmt(ans)})")
    need(abs(s.phi * ctx.res) < 0.1, "the pendulum was not moved")
    ctx.cmd(P.DISARM)
    ans2 = ctx.cmd(P.SIM_PLACE, bytes([0]))
    need(is_ack(ans2), f"SIM_PLACE disarmed: ACK (got {fmt(ans2)})")
    return f"armed: {fmt(ans)}; disarmed: ACK"


@check("2.2", "device-frames-valid", "every frame the device sent had a valid CRC and nothing "
                                     "between frames (over the whole run, after each connection's "
                                     "first frame)")
def _frames_valid(ctx: Context) -> str:
    crc, skipped = ctx.link.damage()
    crc, skipped = crc + ctx.crc_errors, skipped + ctx.skipped
    need(crc == 0 and skipped == 0, f"{crc} CRC errors, {skipped} bytes between frames")
    return "0 CRC errors, 0 stray bytes"
