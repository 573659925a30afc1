"""The closed-loop logs in data/: reproducible, loadable, and close to the simulation."""
import filecmp

import numpy as np
import pytest

from pendcon_course.dataio import load
from pendcon_course.designs.figures import load_recording
from pendcon_course.designs.recordings import RECORDINGS, generate
from pendcon_course.evaluation import disturbance_response, evaluation_plants


@pytest.mark.parametrize("name", list(RECORDINGS))
def test_bundled_log_regenerates_bit_for_bit(name, tmp_path):
    path = generate(str(tmp_path), [name])[0]
    assert filecmp.cmp(path, f"data/closed_loop_{name}.csv", shallow=False)


@pytest.mark.parametrize("name", list(RECORDINGS))
def test_log_is_a_valid_closed_loop_record(name):
    rec = load(f"data/closed_loop_{name}.csv")
    assert rec.experiment == "closed_loop" and rec.equilibrium == "up-up"
    assert rec.meta["controller"] == name
    assert "NOT a real rig" in rec.meta["description"]
    assert rec.sample_time == 1e-3
    assert set(rec.columns) >= {"t", "u", "phi", "delta", "d"}


def test_simulation_agrees_with_the_h2_log():
    from pendcon_course.designs import h2
    rec = load_recording("h2")
    sim = disturbance_response(h2().K, evaluation_plants()["extended"], t_final=rec.t[-1] + 1e-3)
    n = min(len(rec), sim.t.size)
    err = (rec.phi[:n] - sim.phi[:n])
    assert np.sqrt(np.mean(err ** 2)) < 0.02
    assert np.max(np.abs(rec.phi - np.pi)) == pytest.approx(np.max(np.abs(sim.phi - np.pi)), rel=0.15)


def test_logs_show_the_papers_outcomes():
    assert "fell_at" in load_recording("pole_placement").meta             # falls under 6 V
    assert "fell_at" in load_recording("pole_placement_aggressive").meta  # lambda = 1 falls
    b = load_recording("pole_placement_boundary")
    assert "fell_at" not in b.meta and np.mean(np.abs(b.u) >= 10.0) > 0.1
    assert "fell_at" not in load_recording("h2").meta
