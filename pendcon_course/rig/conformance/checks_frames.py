"""Conformance checks of section 2: the device's frame reader resynchronises."""
from __future__ import annotations

import struct
import time

import numpy as np

from .. import protocol as P
from .context import (Context, check, need)
from .link import Link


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
