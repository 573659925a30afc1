"""The notch slider callback: re-synthesises, reports in words, survives bad settings."""
import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from pendcon_course.oscillatory import deflection_run, hinf_notch  # noqa: E402
from pendcon_course.oscillatory.interactive import NotchExplorer, linear_deflection  # noqa: E402


@pytest.fixture(scope="module")
def explorer():
    return NotchExplorer()


def test_default_setting_is_stable_and_says_so(explorer):
    s = explorer.update()
    assert s.startswith("STABLE on the spring plant")
    assert "criterion 2 holds" in s
    png = explorer.snapshot_png()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_settings_give_a_message_and_the_explorer_keeps_working(explorer):
    for bad in ({"d_N": 1.5}, {"w_d": 0.0}, {"w_s": float("nan")}, {"gain": 3.0}):
        s = explorer.update(**bad)
        assert s.startswith("DESIGN FAILED") and "\n" not in s
        assert explorer.last is None
        explorer.snapshot_png()
    s = explorer.update(w_s=12.0, d_N=0.3, w_d=400.0)
    assert s.startswith("STABLE") and explorer.last["values"]["w_s"] == 12.0


def test_a_weak_notch_changes_the_spring_damping(explorer):
    explorer.update(w_s=12.6, d_N=0.3, w_d=400.0)
    strong = explorer.last["mode"].damping
    explorer.update(w_d=30.0)
    weak = explorer.last["mode"].damping
    assert weak > strong > 0     # less emphasis on the spring frequency: more phi motion, more damping


def test_linear_deflection_matches_the_nonlinear_run_without_friction():
    K = hinf_notch().K
    t, phi, z = linear_deflection(K, t_final=3.0, dt=0.001, z0=0.005)
    run = deflection_run(K, z0=0.005, friction=False, t_final=3.0)
    n = min(t.size, run.t.size)
    assert np.max(np.abs(z[:n] - run.z[:n])) < 0.05 * 0.005
    assert np.max(np.abs(phi[:n] - (run.phi[:n] - np.pi))) < 0.05 * np.max(np.abs(phi))
