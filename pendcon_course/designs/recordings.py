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
closed_loop_pole_placement_boundary.csv  pole placement lambda = 0.8, gamma = 0.05    0
closed_loop_lq.csv                       LQ at its defaults                           6
closed_loop_h2.csv                       H2 at its defaults                           6
closed_loop_strong_motor_lq.csv          LQ, torque-equivalent defaults, STRONG_MOTOR 6
closed_loop_strong_motor_h2.csv          H2, torque-equivalent defaults, STRONG_MOTOR 6
=======================================  ==========================================  ========

The two ``strong_motor`` logs come from a reference rig built on the strong-motor variant
(:data:`pendcon_course.parameters.STRONG_MOTOR`, c_a = 0.25 N m/A instead of 0.12448) and show the
paper's "LQ falls, H2 survives" on a motor strong enough that even gentle differentiators cannot save
the LQ (:mod:`pendcon_course.designs.motor_strength`); simulate them with that variant, not with the
nominal model. On the course's own motor the LQ at its defaults falls too (``closed_loop_lq.csv``).

Columns t, u, phi, delta, d; sampling 1 ms; runs stop when |phi - pi| > 1 rad (``fell_at`` in the metadata).
"""
from __future__ import annotations

from ..closed_loop_logs import DATA_DIR, SAMPLE_TIME, compact, logs_main, write_logs
from ..dataio import Record
from ..parameters import NOMINAL, STRONG_MOTOR
from ..refrig import ReferenceRig
from .experiments import AGGRESSIVE, BOUNDARY
from .motor_strength import motor_designs
from .h2 import h2
from .lq import lq
from .pole_placement import pole_placement

__all__ = ["RECORDINGS", "record", "generate", "DATA_DIR", "SAMPLE_TIME"]

RECORDINGS = {
    # name: (design factory, disturbance [V], t_final [s], seed, rig parameters)
    "pole_placement": (lambda: pole_placement(0.5, 0.05), 6.0, 10.0, 31, NOMINAL),
    "pole_placement_aggressive": (lambda: pole_placement(**AGGRESSIVE), 0.0, 8.0, 32, NOMINAL),
    "pole_placement_boundary": (lambda: pole_placement(**BOUNDARY), 0.0, 8.0, 33, NOMINAL),
    "lq": (lambda: lq(), 6.0, 10.0, 34, NOMINAL),
    "h2": (lambda: h2(), 6.0, 10.0, 35, NOMINAL),
    "strong_motor_lq": (lambda: motor_designs(STRONG_MOTOR)["lq"], 6.0, 10.0, 36, STRONG_MOTOR),
    "strong_motor_h2": (lambda: motor_designs(STRONG_MOTOR)["h2"], 6.0, 10.0, 37, STRONG_MOTOR),
}
"""The Sect. III runs: controller name -> (design factory, d [V], t_final [s], rig seed, the rig's
nominal parameters before its DEFAULT_DEVIATIONS)."""


def record(name: str) -> Record:
    """Run one of :data:`RECORDINGS` on the reference rig and return its record (not saved)."""
    if name not in RECORDINGS:
        raise ValueError(f"unknown recording {name!r}: use one of {', '.join(RECORDINGS)}")
    factory, d, t_final, seed, params = RECORDINGS[name]
    design = factory()
    rig = ReferenceRig(seed=seed, params=params)
    settings = ", ".join(f"{k}={v}" for k, v in design.settings.items())
    motor = "" if params is NOMINAL else (f"; STRONG-MOTOR VARIANT c_a = {params.c_a} N m/A "
                                          f"(k = {params.k:g} N m/V), not the course's nominal motor")
    rec = rig.closed_loop(design.K, name, t_final=t_final, sample_time=SAMPLE_TIME, disturbance=d,
                          description=f"synthesized by pendcon_course.refrig.ReferenceRig (seed {seed}, "
                                      "paper IdHFDyn, DEFAULT_DEVIATIONS, quantised encoders); NOT a "
                                      f"real rig. {design.name} ({settings}), d = {d} V from t = 0{motor}",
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
