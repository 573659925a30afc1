"""Conformance checks of section 7: the safety rules."""
from __future__ import annotations

from .. import protocol as P
from .context import (U_MOVE, CheckFailed, CheckSkipped, Context, arm_payload, check, f32, fmt,
                      is_ack, is_nak, need, start_payload)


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
