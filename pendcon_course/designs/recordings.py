"""The closed-loop logs of Sect. III in ``data/``: ``python -m pendcon_course.designs.recordings``.

There is no real rig. These files are *synthesized* by the reference rig
(:class:`pendcon_course.refrig.ReferenceRig`: the nonlinear model with the paper's IdHFDyn, small
parameter deviations from nominal, encoder quantisation and jitter), which runs each controller at
up-up exactly as a lab session would and logs what the encoders read. Each run is seeded, so
regenerating gives the same files bit for bit. ``data/CLOSED_LOOP.md`` describes them.

=======================================  ==========================================  ========
file                                     controller (settings)                       d [V]
=======================================  ==========================================  ========
closed_loop_pole_placement.csv           pole placement lambda = 0.5, gamma = 0.05    6
closed_loop_pole_placement_aggressive.csv  pole placement lambda = 1, gamma = 0.05    0
closed_loop_pole_placement_boundary.csv  pole placement lambda = 0.7, gamma = 0.05    0
closed_loop_lq.csv                       LQ at its defaults                           6
closed_loop_h2.csv                       H2 at its defaults                           6
=======================================  ==========================================  ========

Columns t, u, phi, delta, d; sampling 1 ms; runs stop when |phi - pi| > 1 rad (``fell_at`` in the metadata).
"""
from __future__ import annotations

from ..closed_loop_logs import DATA_DIR, SAMPLE_TIME, compact, logs_main, write_logs
from ..dataio import Record
from ..refrig import ReferenceRig
from .experiments import AGGRESSIVE, BOUNDARY
from .h2 import h2
from .lq import lq
from .pole_placement import pole_placement

__all__ = ["RECORDINGS", "record", "generate", "DATA_DIR", "SAMPLE_TIME"]

RECORDINGS = {
    # name: (design factory, disturbance [V], t_final [s], seed)
    "pole_placement": (lambda: pole_placement(0.5, 0.05), 6.0, 8.0, 31),
    "pole_placement_aggressive": (lambda: pole_placement(**AGGRESSIVE), 0.0, 8.0, 32),
    "pole_placement_boundary": (lambda: pole_placement(**BOUNDARY), 0.0, 8.0, 33),
    "lq": (lambda: lq(), 6.0, 8.0, 34),
    "h2": (lambda: h2(), 6.0, 8.0, 35),
}
"""The Sect. III runs: controller name -> (design factory, d [V], t_final [s], rig seed)."""


def record(name: str) -> Record:
    """Run one of :data:`RECORDINGS` on the reference rig and return its record (not saved)."""
    if name not in RECORDINGS:
        raise ValueError(f"unknown recording {name!r}: use one of {', '.join(RECORDINGS)}")
    factory, d, t_final, seed = RECORDINGS[name]
    design = factory()
    rig = ReferenceRig(seed=seed)
    settings = ", ".join(f"{k}={v}" for k, v in design.settings.items())
    rec = rig.closed_loop(design.K, name, t_final=t_final, sample_time=SAMPLE_TIME, disturbance=d,
                          description=f"synthesized by pendcon_course.refrig.ReferenceRig (seed {seed}, "
                                      "paper IdHFDyn, DEFAULT_DEVIATIONS, quantised encoders); NOT a "
                                      f"real rig. {design.name} ({settings}), d = {d} V from t = 0",
                          settings=settings, disturbance_v=float(d))
    return compact(rec)


def generate(out_dir: str = DATA_DIR, names=None) -> list[str]:
    """Write ``closed_loop_<name>.csv`` for each recording into ``out_dir``; returns the paths."""
    return write_logs(record, names or RECORDINGS, "closed_loop_{name}.csv", out_dir)


def main(argv=None) -> int:
    """Command line: regenerate the closed-loop logs."""
    return logs_main("python -m pendcon_course.designs.recordings",
                     "Regenerate data/closed_loop_*.csv from the reference rig.", RECORDINGS, generate,
                     argv)


if __name__ == "__main__":
    raise SystemExit(main())
