"""The bundled data are what the documented generator makes, they load, and they show what Sect. II
says (the effect visible through the encoders); the bundled extension is what the diagnosis finds."""
import filecmp
import os

import numpy as np
import pytest

from pendcon_course import dataio
from pendcon_course.extension import identified_resonance
from pendcon_course.identification.regenerate import DATA_DIR, bundled_files, write_data
from pendcon_course.parameters import NOMINAL


def test_bundled_data_are_reproducible(tmp_path):
    paths = write_data(str(tmp_path))
    for p in paths:
        ref = os.path.join(DATA_DIR, os.path.basename(p))
        assert filecmp.cmp(p, ref, shallow=False), f"{ref} differs from the regenerated file"


def test_bundled_data_load_and_are_small():
    total = 0
    for p in bundled_files():
        rec = dataio.load(p)
        assert rec.equilibrium == "down-down" and rec.experiment in ("step", "sine", "chirp")
        assert "synthesized" in rec.meta["description"]
        assert np.max(np.abs(rec.u)) < NOMINAL.u_max          # the amplifier never saturates
        counts = np.concatenate([rec.phi, rec.delta]) / NOMINAL.encoder_resolution
        assert np.allclose(counts, np.round(counts), atol=1e-6)  # whole encoder counts
        total += os.path.getsize(p)
    assert total < 3e6
    fast = dataio.load(os.path.join(DATA_DIR, "step_fast.csv"))
    assert fast.sample_time <= 50e-6 and fast.t[-1] < 0.1
    sine = dataio.load(os.path.join(DATA_DIR, "sine_2470.csv"))
    # the response at 2470 rad/s spans several counts (the model without the IdHFDyn: ~0.01 count)
    assert np.ptp(sine.delta) / NOMINAL.encoder_resolution >= 5


def test_bundled_extension_matches_the_paper_order_of_magnitude():
    # the reference rig hides the paper's H(s) (2600 rad/s, 0.04, 190); the identified one is close
    res, source = identified_resonance()
    assert "identified" in source
    assert res.omega == pytest.approx(2600, rel=0.03)
    assert res.damping == pytest.approx(0.04, rel=0.3)
    assert res.k == pytest.approx(190, rel=0.25)
