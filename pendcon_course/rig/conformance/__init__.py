"""``rig-conformance``: check a device endpoint against ``docs/rig-protocol.md``, one requirement at
a time.

>>> from pendcon_course.rig.conformance import CHECKS
>>> len({c.name for c in CHECKS}) == len(CHECKS)
True

:func:`run` connects to ``url`` (``socket://127.0.0.1:PORT`` or a serial port), runs every check of
:data:`CHECKS` (or those named in ``only``) and returns a :class:`Report`: per check its section,
requirement, ``pass`` / ``fail`` / ``skip`` and what was seen. The checks drive only safe outputs
(at most :data:`U_MOVE` V, experiments of at most 2 s, angle limits that trip early), but they do
move the pendulum: it must be free to move.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

from .checks import CHECKS, U_MOVE, U_SMALL, CheckFailed, CheckSkipped, Context
from .link import LinkError

__all__ = ["run", "Report", "Result", "CHECKS", "SAFETY_NOTE", "LinkError", "U_MOVE", "U_SMALL"]

SAFETY_NOTE = (f"rig-conformance moves the pendulum: it must be free to move. The checks apply at "
               f"most {U_MOVE} V, run experiments of at most 2 s and use angle limits of 0.02-0.5 rad "
               f"that trip early.")
_LAST = ("nak-messages", "device-frames-valid")      # summaries of the whole run


@dataclass
class Result:
    section: str
    name: str
    requirement: str
    status: str          # "pass", "fail", "skip"
    seen: str
    seconds: float


@dataclass
class Report:
    url: str
    device: dict | None
    results: list = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return bool(self.results) and all(r.status != "fail" for r in self.results)

    def failed(self) -> list:
        return [r.name for r in self.results if r.status == "fail"]

    def as_dict(self) -> dict:
        return {"url": self.url, "protocol_version": 1, "device": self.device, "passed": self.passed,
                "counts": {s: sum(r.status == s for r in self.results) for s in ("pass", "fail", "skip")},
                "checks": [asdict(r) for r in self.results]}

    def text(self) -> str:
        lines = []
        for r in self.results:
            lines.append(f"{r.status.upper():4}  {r.section:5} {r.name:28} {r.seen}")
        c = self.as_dict()["counts"]
        lines.append(f"{'PASSED' if self.passed else 'FAILED'}: {c['pass']} passed, {c['fail']} failed, "
                     f"{c['skip']} skipped ({self.url})")
        return "\n".join(lines)


def run(url: str, only=None, baudrate: int = 921600, progress=None) -> Report:
    """Run the checks against the device at ``url``; ``only``: names of the checks to run.

    Raises :class:`LinkError` when the endpoint cannot be opened. ``progress(result)`` is called
    after each check.
    """
    names = {c.name for c in CHECKS}
    if only is not None:
        unknown = sorted(set(only) - names)
        if unknown:
            raise ValueError(f"unknown check(s) {', '.join(unknown)}; known: {', '.join(sorted(names))}")
    todo = [c for c in CHECKS if (only is None or c.name in only) and c.name not in _LAST]
    todo += [c for c in CHECKS if c.name in _LAST and (only is None or c.name in only)]
    ctx = Context(url, baudrate)
    report = Report(url, None)
    try:
        for c in todo:
            t0 = time.monotonic()
            try:
                if ctx.link.closed:
                    ctx.reconnect()
                seen, status = c.fn(ctx), "pass"
            except CheckFailed as exc:
                seen, status = str(exc), "fail"
            except CheckSkipped as exc:
                seen, status = f"skipped: {exc}", "skip"
            except LinkError as exc:
                seen, status = f"link: {exc}", "fail"
                try:
                    ctx.reconnect()
                except LinkError:
                    pass
            except Exception as exc:  # noqa: BLE001 - a device answer the check could not parse
                seen, status = f"{type(exc).__name__}: {exc}", "fail"
            if ctx.info is not None and report.device is None:
                i = ctx.info
                report.device = {"version": i.version, "name": i.name, "simulated": bool(i.capabilities & 1),
                                 "counts_per_rev": i.counts_per_rev, "u_max": i.u_max,
                                 "idle_sample_time": i.idle_sample_time,
                                 "min_sample_time": i.min_sample_time, "buffer_samples": i.buffer_samples}
            r = Result(c.section, c.name, c.requirement, status, seen, round(time.monotonic() - t0, 3))
            report.results.append(r)
            if progress is not None:
                progress(r)
            if status == "fail":
                _recover(ctx)
    finally:
        try:
            ctx.link.send(0x04)          # DISARM: leave the device with its output off
            ctx.link.pump(0.02)
        except LinkError:
            pass
        ctx.retire(ctx.link)
    return report


def _recover(ctx: Context) -> None:
    """After a failed check: output off, a clean session for the next check."""
    try:
        ctx.link.feed = True
        ctx.link.send(0x0A)     # STOP_EXPERIMENT
        ctx.link.send(0x04)     # DISARM
        ctx.link.pump(0.05)
    except LinkError:
        try:
            ctx.reconnect()
        except LinkError:
            pass
