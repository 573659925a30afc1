"""Conformance checks of section 4.4 (and 7.2): each command's checks and their NAK codes."""
from __future__ import annotations

import math

import numpy as np

from .. import protocol as P
from .context import (PI_F32, U_SMALL, Context, arm_payload, check, fmt, is_ack, is_nak, need,
                      raw_start, start_payload)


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
