"""Conformance checks of sections 3 and 4.2: every frame's answer, duplicates, NAK messages."""
from __future__ import annotations

import time

from .. import protocol as P
from .context import (NAK, CheckSkipped, Context, answer_index, check, f32, fmt, is_ack, is_nak,
                      need)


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


def _samples_after(link, i: int, count: int = 20, timeout: float = 2.0) -> list:
    """The first ``count`` SAMPLEs received after log index ``i`` (fewer only after ``timeout``)."""
    end = time.monotonic() + timeout
    while len(link.samples(i + 1)) < count and time.monotonic() < end:
        link.pump(0.005)
    return link.samples(i + 1)[:count]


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
    us = {s.u for s in _samples_after(link, answer_index(link, seq_a, m))}
    need(us == {f32(0.05)}, f"the output stays 0.05 V after the resend (saw {sorted(us)})")
    m = link.mark()
    link.raw(P.encode(P.SET_VOLTAGE, seq_a, P.pack_setv(0.1, -1)))   # same SEQ, new payload
    need(is_ack(link.answer(seq_a, m)), "same SEQ with a new payload answered ACK")
    us = {s.u for s in _samples_after(link, answer_index(link, seq_a, m))}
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
