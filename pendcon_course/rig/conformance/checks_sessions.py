"""Conformance checks of section 1: one host, sessions, what survives a reconnection."""
from __future__ import annotations

import time

from .. import protocol as P
from .context import (NAK, CheckFailed, CheckSkipped, Context, arm_payload, check, fmt, is_ack,
                      is_nak, need, resend_payload, start_payload)
from .link import Link, LinkError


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


@check("1.2", "reconnect-served", "a host that closes its connection and connects again at once "
                                  "is served (it is not a second host)")
def _reconnect_served(ctx: Context) -> str:
    if not ctx.socket:
        raise CheckSkipped("only a network endpoint (socket://) can have a second host")
    ctx.fresh()
    for i in range(5):
        ctx.link.send(P.DISARM)
        ctx.reconnect()
        try:
            ctx.hello()
        except (CheckFailed, LinkError) as exc:
            raise CheckFailed(f"reconnection {i + 1} of 5 right after closing: {exc}") from None
    return "5 immediate reconnections served"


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
