"""Randomly drawn rigs and their foreign logs for the calibration tests (the truth stays here).

Every draw is seeded by (purpose, draw number): a rig around the course's parameters
(:func:`pendcon_course.calibration.foreign.draw_rig`), logs in the foreign lab's format (other column
names, the elbow angle's sign flipped, jittered time stamps, torque or voltage commands, a second
torque column, every record starting in motion), turned into the course's format by the ``import``
step, and a START that knows what an instructor knows before calibrating: the course's masses,
lengths, inertias and friction, but the rig's gear ratios, input kind, torque limit and encoder.
"""
from __future__ import annotations

import os

import numpy as np

from pendcon_course.calibration import base_from_named, foreign
from pendcon_course.calibration.base import named_start
from pendcon_course.logimport import import_log
from pendcon_course.parameters import COURSE

__all__ = ["Draw", "make_draw", "truth_base", "covered", "import_foreign"]


class Draw:
    """One drawn rig: ``truth`` (named), ``start`` (named), ``records`` (course format), ``logs``."""

    def __init__(self, truth, start, records, logs, paths):
        self.truth, self.start, self.records, self.logs, self.paths = truth, start, records, logs, paths


def import_foreign(path, log):
    """The `import` step on a foreign log written by `foreign.write_foreign`."""
    return import_log(path, foreign.import_map(), sample_time=log.sample_time, start="measured")


def make_draw(purpose: str, draw: int, tmpdir, kind: str | None = None, n_logs: int = 4,
              duration: float = 5.0, u2_on: bool = True) -> Draw:
    """Draw a rig and record ``n_logs`` logs of ``duration`` [s] at 2.5-6 ms through ``import``."""
    kind = kind or ("torque" if draw % 2 else "voltage")
    truth = foreign.draw_rig((purpose, draw), COURSE, kind)
    rng = np.random.default_rng([draw, 7])
    records, logs, paths = [], [], []
    for i in range(n_logs):
        ts = float(rng.choice([2.5e-3, 4e-3, 6e-3])) if i else 2.5e-3
        log = foreign.record_log(truth, (purpose, draw, i), duration=duration, sample_time=ts, u2_on=u2_on)
        path = os.path.join(str(tmpdir), f"{purpose}_{draw}_{i}.csv")
        foreign.write_foreign(path, log)
        records.append(import_foreign(path, log))
        logs.append(log)
        paths.append(path)
    start = named_start(COURSE)
    start.update(gear1=truth["gear1"], gear2=truth["gear2"], input=kind, u_max=truth["u_max"])
    return Draw(truth, start, records, logs, paths)


def truth_base(d: Draw) -> dict:
    """The drawn rig's base parameters (what calibration must recover)."""
    return base_from_named(d.truth)


def covered(cal, d: Draw) -> dict:
    """{base name: truth inside the reported 95 % interval} for every base parameter with one."""
    tb = truth_base(d)
    return {n: bool(cal.intervals[n][0] <= tb[n] <= cal.intervals[n][1]) for n in tb if n in cal.intervals}
