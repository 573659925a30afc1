"""What every conformance check shares: the registry, the endpoint context and small helpers.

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
from .link import Link

__all__ = ["CHECKS", "Check", "CheckFailed", "CheckSkipped", "Context", "U_SMALL", "U_MOVE", "check", "need",
           "fmt", "is_ack", "is_nak", "f32", "arm_payload", "start_payload", "raw_start", "resend_payload",
           "answer_index", "PI_F32", "ACK", "NAK"]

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


def answer_index(link: Link, seq: int, start: int) -> int:
    """Index in the link's log of the first ACK/NAK to ``seq`` at or after ``start``."""
    for i in range(start, len(link.log)):
        f = link.log[i].frame
        if f.type in (ACK, NAK) and int.from_bytes(f.payload[:2], "little") == seq:
            return i
    raise CheckFailed(f"no answer to SEQ {seq}")
