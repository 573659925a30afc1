"""The coverage study: over many randomly drawn rigs (torque and voltage rigs, through ``import``),
the reported 95 % intervals must hold the truth at least 90 % of the time, for every kind of base
parameter together and for the mass-matrix/gravity terms alone (the ones the course's designs use)."""
import numpy as np
import pytest

from pendcon_course.calibration import calibrate
from tests.calibration_helpers import covered, make_draw

N_DRAWS = 12


@pytest.mark.slow
def test_coverage_of_the_95_percent_intervals(tmp_path):
    hits, mech = [], []
    for k in range(N_DRAWS):
        d = make_draw("coverage", k, tmp_path, n_logs=3, duration=5.0)
        c = covered(calibrate(d.records, d.start), d)
        hits += c.values()
        mech += [v for n, v in c.items() if n in ("M11", "M22", "b", "M12c", "a1", "a2", "k")]
    assert len(hits) >= 12 * N_DRAWS
    assert np.mean(hits) >= 0.90, f"coverage {np.mean(hits):.3f} of {len(hits)}"
    assert np.mean(mech) >= 0.90, f"coverage of the mechanics {np.mean(mech):.3f} of {len(mech)}"
