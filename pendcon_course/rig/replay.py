"""The replay rig: a recorded CSV file behind the rig interface (no hardware, no simulation).

``read()`` steps through the recording (paced to its sample time with ``realtime=True``); running
the experiment the file holds (same kind and sample time) copies the recording sample by sample to
the new file, through the same recorder as a live run. Anything the file cannot answer -- driving the
rig, another experiment -- is refused with a one-line :class:`~pendcon_course.rig.RigError`.
"""
from __future__ import annotations

import time

from .. import dataio
from . import protocol as P
from .base import Measurement, Rig, RigError, Status
from .experiment import Experiment

__all__ = ["ReplayRig"]


class ReplayRig(Rig):
    """A recorded experiment (``path``: a CONTRACT CSV file) replayed.

    Parameters
    ----------
    path : the recording (read with :func:`pendcon_course.dataio.load`).
    realtime : pace :meth:`read` to the recording's sample time.
    """

    def __init__(self, path, realtime: bool = False):
        self.path = str(path)
        self.url = f"replay://{self.path}"
        self.realtime = realtime
        self.rec = None
        self.pos = 0

    def open(self):
        try:
            self.rec = dataio.load(self.path)
        except dataio.DataError as exc:
            raise RigError(f"replay: {exc}") from None
        self.pos = 0
        self._t0 = time.monotonic()
        return self

    def close(self):
        self.rec = None

    def _need(self):
        if self.rec is None:
            raise RigError("the replay rig is not open (use 'with connect(path) as rig:')")
        return self.rec

    def info(self) -> P.Info:
        r = self._need()
        return P.Info(P.PROTOCOL_VERSION, 0, 8192, 10.0, r.sample_time, r.sample_time, len(r),
                      "replay")

    def settle(self, *a, **k):
        return self.read()

    def _res(self) -> float:
        return 1.0      # replayed samples carry angles in rad, not counts

    def _refuse(self, what):
        raise RigError(f"{what}: a replay rig only plays back {self.path}; it cannot be driven")

    def arm(self, *a, **k):
        self._refuse("arm")

    def disarm(self):
        pass

    def estop(self):
        pass

    def reset(self):
        pass

    def write(self, u):
        self._check_u(u)
        self._refuse("write")

    def read(self) -> Measurement:
        r = self._need()
        if self.realtime:
            self.pos = min(len(r) - 1, int((time.monotonic() - self._t0) / r.sample_time))
        j = min(self.pos, len(r) - 1)
        self.pos += 0 if self.realtime else 1
        i = float(r.columns["i"][j]) if "i" in r.columns else 0.0
        d = float(r.columns["d"][j]) if "d" in r.columns else 0.0
        return Measurement(float(r.t[j]), float(r.phi[j]), float(r.delta[j]), i, float(r.u[j]), d,
                           0.0, j, 0, "none")

    def status(self) -> Status:
        self._need()
        return Status(False, "none", False, False)

    def _execute(self, exp: Experiment, sink):
        r = self._need()
        if exp.csv_experiment != r.experiment or abs(exp.sample_time - r.sample_time) > 1e-12:
            raise RigError(f"replay: {self.path} holds a {r.experiment} at {r.sample_time} s, not a "
                           f"{exp.csv_experiment} at {exp.sample_time} s")
        n = min(exp.n_samples, len(r))
        i = r.columns.get("i")
        d = r.columns.get("d")
        batch = []
        for k in range(n):
            batch.append(P.Sample(k, float(r.t[k]), k, -1, float(r.phi[k]),
                                  float(r.delta[k]), float(r.u[k]),
                                  0.0 if i is None else float(i[k]), 0.0 if d is None else float(d[k]),
                                  0, 0))
            if len(batch) == 1000:
                sink(batch)
                batch = []
        sink(batch)
        return n, None if n == exp.n_samples else f"the recording holds only {n} samples"
