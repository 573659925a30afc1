"""Shared pieces of the hidden-effect tests: record the Sect. II protocol on a rig to CSV files and
diagnose only what is in those files; the issue's parameter tolerances."""
from pendcon_course import dataio
from pendcon_course.identification import diagnose
from pendcon_course.refrig import ReferenceRig, section_ii_experiments

TOL = {("resonance", "omega"): 0.03, ("resonance", "damping"): 0.30, ("resonance", "k"): 0.25,
       ("gain", "factor"): 0.03, ("delay", "tau"): 0.25, ("actuator_lag", "T"): 0.25}
"""Issue 3: resonance omega 3 %, d 30 %, k 25 %; gain 3 %; delay or lag 25 %."""


def blind(tmp_path, effect, seed, deviations=None):
    """Record the protocol on a rig hiding ``effect`` to files; diagnose the files loaded back."""
    recs = section_ii_experiments(ReferenceRig(seed=1000 + seed, effect=effect, deviations=deviations))
    paths = []
    for stem, rec in recs.items():
        p = tmp_path / f"{stem}.csv"
        dataio.save(p, rec)
        paths.append(p)
    return diagnose([dataio.load(p) for p in paths])
