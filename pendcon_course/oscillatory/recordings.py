"""The closed-loop logs of Sect. V in ``data/``: ``python -m pendcon_course.oscillatory.recordings``.

There is no real rig. The files are *synthesized* by the reference rig
(:class:`pendcon_course.refrig.ReferenceRig` with ``config="spring"``: the nonlinear model with the mass
on its spring, the paper's IdHFDyn, small parameter deviations, encoder quantisation and jitter). Each
run starts upright at rest with the spring deflected (the rig's ``x0``): the "manual deflection" of
the paper, at t = 0 instead of after about 20 s; the notch run from the end stop z = z_max (the
paper's Fig. 5.3: "taken manually to its maximum deflection"), the H2 run from
:data:`~pendcon_course.oscillatory.figures.FIG_5_2_DEFLECTION` (the paper's Fig. 5.2 gives no
amplitude; from z_max the H2 loop saturates and falls at once instead of showing the growth). Seeded: regenerating gives
the same files. ``data/SPRING.md`` describes them.

=====================================  ===================================  =====
file                                   controller                           t [s]
=====================================  ===================================  =====
closed_loop_spring_h2.csv              h2_bar (Fig. 5.2, unstable)          20
closed_loop_spring_hinf_notch.csv      hinf_notch (Fig. 5.3, stable)        20
=====================================  ===================================  =====

Columns t, u, phi, delta, d (d = 0: no injected disturbance); 1 ms sampling; the H2 run stops when
|phi - pi| > 1 rad (``fell_at`` in the metadata). The spring deflection z is not a column: the rig
has no sensor for it. The current column is left out for the reason given in
:mod:`pendcon_course.closed_loop_logs` (the modelled IdHFDyn makes k_i u_eff ring at 2600 rad/s).
"""
from __future__ import annotations

from ..closed_loop_logs import DATA_DIR, SAMPLE_TIME, compact, logs_main, write_logs
from ..dataio import Record
from ..mechanics import equilibrium_state
from ..parameters import NOMINAL
from ..refrig import ReferenceRig
from .designs import h2_bar, hinf_notch
from .figures import FIG_5_2_DEFLECTION

__all__ = ["RECORDINGS", "record", "generate", "SAMPLE_TIME", "DATA_DIR"]

RECORDINGS = {
    # name: (design factory, t_final [s], rig seed, release deflection [m] or None for z_max)
    "h2": (h2_bar, 20.0, 51, FIG_5_2_DEFLECTION),
    "hinf_notch": (hinf_notch, 20.0, 52, None),
}
"""The Sect. V runs: file suffix -> (design factory, t_final [s], seed, z0 [m] or None = z_max)."""


def record(name: str) -> Record:
    """Run one of :data:`RECORDINGS` on the reference rig with the spring and return its record."""
    if name not in RECORDINGS:
        raise ValueError(f"unknown recording {name!r}: use one of {', '.join(RECORDINGS)}")
    factory, t_final, seed, z0 = RECORDINGS[name]
    z0 = float(NOMINAL.z_max if z0 is None else z0)
    design = factory()
    rig = ReferenceRig(seed=seed, config="spring")
    x0 = equilibrium_state("up-up", "spring")
    x0[4] = z0
    settings = ", ".join(f"{k}={v}" for k, v in design.settings.items() if not isinstance(v, dict))
    rec = rig.closed_loop(design.K, design.name, t_final=t_final, sample_time=SAMPLE_TIME, x0=x0,
                          description=f"synthesized by pendcon_course.refrig.ReferenceRig(config='spring', "
                                      f"seed {seed}, paper IdHFDyn, DEFAULT_DEVIATIONS, quantised "
                                      f"encoders); NOT a real rig. {design.name} designed on the bar; "
                                      f"spring released from z = {z0} m at t = 0 (end stops "
                                      f"+-{NOMINAL.z_max} m)",
                          settings=settings, z0=z0)
    return compact(rec)


def generate(out_dir: str = DATA_DIR, names=None) -> list[str]:
    """Write ``closed_loop_spring_<name>.csv`` for each recording into ``out_dir``; returns the paths."""
    return write_logs(record, names or RECORDINGS, "closed_loop_spring_{name}.csv", out_dir)


def main(argv=None) -> int:
    """Command line: regenerate the Sect. V closed-loop logs."""
    return logs_main("python -m pendcon_course.oscillatory.recordings",
                     "Regenerate data/closed_loop_spring_*.csv from the reference rig with the spring.",
                     RECORDINGS, generate, argv)


if __name__ == "__main__":
    raise SystemExit(main())
