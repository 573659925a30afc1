"""Conformance checks of section 5: the period, the stream, experiments, RESEND, their end, the laws."""
from __future__ import annotations

import math
import time

import numpy as np

from .. import protocol as P
from .context import (Context, answer_index, check, f32, fmt, is_ack, is_nak, need, resend_payload,
                      start_payload)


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
    s = link.next_sample(answer_index(link, seq, m) + 1)
    need(s is not None and s.u == f32(0.1), f"the first SAMPLE after the ACK has u = 0.1 V (got "
                                            f"{None if s is None else s.u})")
    m = link.mark()
    seq = link.send(P.ESTOP)
    need(is_ack(link.answer(seq, m)), "ESTOP answered ACK")
    s2 = link.next_sample(answer_index(link, seq, m) + 1)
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
    n, ts = min(1000, ctx.info.buffer_samples), 2e-3      # 2 s: the command arrives long before
    link = ctx.link

    def during():                  # the command once the experiment's samples flow
        link.wait_for(lambda r: r.sample is not None and r.sample.k >= 5, m, 2.0)
        link.send(msg_type)
    m = link.mark()
    got, end = ctx.experiment(start_payload("step", n=n, sample_time=ts, amplitude=0.1), n,
                              during=during)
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
