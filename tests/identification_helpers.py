"""Shared pieces of the hidden-truth tests: draw a rig and an effect, record the Sect. II protocol on
it to CSV files and diagnose only what is in those files. Every draw is seeded by (cause, seed)
(:func:`pendcon_course.refrig.cause_rng`), so different causes get different values; the tolerances
are the registry's (:attr:`pendcon_course.causes.Cause.tolerance`)."""
from pendcon_course import dataio
from pendcon_course.causes import CAUSES
from pendcon_course.identification import diagnose
from pendcon_course.parameters import NOMINAL
from pendcon_course.refrig import (ReferenceRig, cause_rng, draw_effect, draw_rig,
                                   section_ii_experiments)

TOL = {(c.name, k): v for c in CAUSES.values() for k, v in c.tolerance.items()}
"""Issue 3: resonance omega 3 %, d 30 %, k 25 %; gain 3 %; delay or lag 25 % (from the registry)."""


def record(tmp_path, rig, plan=None):
    """Record the protocol on ``rig`` to files in ``tmp_path`` and load them back."""
    recs = section_ii_experiments(rig) if plan is None else section_ii_experiments(rig, plan)
    out = []
    for stem, rec in recs.items():
        p = tmp_path / f"{stem}.csv"
        dataio.save(p, rec)
        out.append(dataio.load(p))
    return out


def blind(tmp_path, effect, seed, deviations=None, rig_params=NOMINAL, diag_params=None, **kw):
    """Record the protocol on a rig (parameters ``rig_params``, ``deviations`` on top) hiding
    ``effect``; diagnose the files loaded back against ``diag_params`` (default: the rig's)."""
    rig = ReferenceRig(seed=1000 + seed, effect=effect, deviations=deviations, params=rig_params)
    return diagnose(record(tmp_path, rig), params=rig_params if diag_params is None else diag_params, **kw)


def drawn(cause, seed):
    """(a randomly drawn rig around the course's, an effect of ``cause`` drawn for it), both seeded
    by (cause, seed)."""
    rng = cause_rng(cause, seed)
    rig = draw_rig(rng)
    return rig, draw_effect(cause, rng, rig)
