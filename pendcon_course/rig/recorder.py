"""Recording to disk as the experiment runs, in the CONTRACT's CSV format, crash-safe.

The file is valid from its first row on (the loader accepts a single row in a file marked
incomplete): the header says ``# complete: false`` and ``# fault: recording did not finish`` until :meth:`Recorder.finish` patches those two fixed-width
lines in place. A run that dies (disconnect, e-stop, watchdog, an exception, even a killed process)
therefore leaves a file :func:`pendcon_course.dataio.load` accepts, with everything recorded so far,
marked incomplete; :meth:`Recorder.fail` writes the fault's one-line reason.

Examples
--------
>>> import os, tempfile
>>> from pendcon_course.rig.recorder import Recorder
>>> from pendcon_course import dataio
>>> path = os.path.join(tempfile.mkdtemp(), "r.csv")
>>> rec = Recorder(path, {"experiment": "free", "equilibrium": "down-down", "sample_time": 0.001})
>>> for k in range(3): rec.write(0.0, 0.0, 0.0, 0.5, 0.0)
>>> rec.fail("watchdog: host silent"); r = dataio.load(path)
>>> r.meta["complete"], r.meta["fault"], len(r)
('false', 'watchdog: host silent', 3)
"""
from __future__ import annotations

import os

__all__ = ["Recorder", "COLUMNS"]

COLUMNS = ("t", "u", "phi", "delta", "i", "d")
_WIDTH = 200
_COMPLETE_FALSE = "# complete: false"
_COMPLETE_TRUE = "# complete: true "


def _fmt(v) -> str:
    return repr(float(v)) if isinstance(v, float) else str(v)


class Recorder:
    """Append samples to a CONTRACT CSV file as they arrive; finish or fail it.

    Parameters
    ----------
    path : the file to write (its folder is created).
    meta : metadata (experiment, equilibrium, sample_time, ...); ``pendcon-data``, ``complete``,
        ``fault`` and ``samples`` are managed here.
    flush_every : rows between flushes to disk.
    """

    def __init__(self, path, meta: dict, flush_every: int = 200):
        self.path = os.fspath(path)
        folder = os.path.dirname(os.path.abspath(self.path))
        os.makedirs(folder, exist_ok=True)
        self.ts = float(meta["sample_time"])
        self.n = 0
        self.flush_every = flush_every
        self.closed = False
        self.complete = False
        self.fault = None
        self.fh = open(self.path, "w", encoding="utf-8", newline="\n")
        self.fh.write("# pendcon-data: 1\n")
        for k, v in meta.items():
            if k in ("pendcon-data", "complete", "fault"):
                continue
            text = _fmt(v).replace("\n", " ")
            self.fh.write(f"# {k}: {text}\n")
        self.fh.flush()
        self._complete_at = self.fh.tell()
        self.fh.write(_COMPLETE_FALSE + "\n")
        self._fault_at = self.fh.tell()
        self.fh.write(self._fault_line("recording did not finish") + "\n")
        self.fh.write(",".join(COLUMNS) + "\n")
        self.fh.flush()

    @staticmethod
    def _fault_line(text: str) -> str:
        line = "# fault: " + " ".join(str(text).split())
        if len(line) > _WIDTH:
            line = line[:_WIDTH - 3] + "..."
        return line.ljust(_WIDTH)

    def write(self, u, phi, delta, i, d) -> None:
        """One sample: u [V], phi, delta [rad], i [A], d [V]; t is k * sample_time."""
        if self.closed:
            raise RuntimeError(f"{self.path}: recording already closed")
        t = self.n * self.ts
        self.fh.write(f"{t!r},{float(u)!r},{float(phi)!r},{float(delta)!r},{float(i)!r},"
                      f"{float(d)!r}\n")
        self.n += 1
        if self.n % self.flush_every == 0:
            self.fh.flush()

    def _patch(self, complete: bool, fault: str) -> None:
        self.fh.flush()
        end = self.fh.tell()
        self.fh.seek(self._complete_at)
        self.fh.write(_COMPLETE_TRUE if complete else _COMPLETE_FALSE)
        self.fh.seek(self._fault_at)
        self.fh.write(self._fault_line(fault))
        self.fh.seek(end)
        self.fh.flush()
        try:
            os.fsync(self.fh.fileno())
        except OSError:  # pragma: no cover - e.g. a pipe
            pass
        self.fh.close()
        self.closed = True

    def finish(self) -> None:
        """The experiment ran to its end: mark the file complete."""
        if not self.closed:
            self.complete = True
            self._patch(True, "none")

    def fail(self, reason: str) -> None:
        """The experiment stopped early: mark the file incomplete with the reason (one line)."""
        if not self.closed:
            self.fault = " ".join(str(reason).split())
            self._patch(False, self.fault)
