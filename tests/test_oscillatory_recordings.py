"""The Sect. V reference-rig logs and the report part."""
import filecmp
import json
import os

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from pendcon_course.dataio import load  # noqa: E402
from pendcon_course.oscillatory import h2_bar, oscillation_amplitude, spring_mode  # noqa: E402
from pendcon_course.oscillatory.recordings import RECORDINGS, generate  # noqa: E402
from pendcon_course.parameters import NOMINAL  # noqa: E402


@pytest.mark.parametrize("name", list(RECORDINGS))
def test_generator_is_reproducible_and_agrees_with_the_bundled_log(name, tmp_path):
    """Two runs of the generator give the same file bit for bit; the bundled file agrees with them to
    a few encoder counts (the designs depend on the identified extension, which may be refreshed:
    that moves u in its 4th decimal, not the experiment)."""
    a = generate(str(tmp_path / "a"), [name])[0]
    b = generate(str(tmp_path / "b"), [name])[0]
    assert filecmp.cmp(a, b, shallow=False)
    new, old = load(a), load(f"data/closed_loop_spring_{name}.csv")
    assert abs(new.t[-1] - old.t[-1]) < 0.2
    n = min(len(new), len(old), 5000)
    res = 2 * np.pi / 8192                       # one encoder count [rad]
    assert np.max(np.abs(new.phi[:n] - old.phi[:n])) <= 3 * res + 1e-12
    # a flipped count is amplified by the controller's derivative action: compare u in RMS
    assert np.sqrt(np.mean((new.u[:n] - old.u[:n]) ** 2)) < 0.1 * np.sqrt(np.mean(old.u[:n] ** 2))


@pytest.mark.parametrize("name", list(RECORDINGS))
def test_spring_log_is_a_small_valid_closed_loop_record(name):
    path = f"data/closed_loop_spring_{name}.csv"
    assert os.path.getsize(path) < 1.5e6
    rec = load(path)
    assert rec.experiment == "closed_loop" and rec.equilibrium == "up-up"
    assert "NOT a real rig" in rec.meta["description"]
    assert rec.sample_time == 1e-3
    z0 = RECORDINGS[name][3]
    assert float(rec.meta["z0"]) == pytest.approx(NOMINAL.z_max if z0 is None else z0)


def test_logs_show_the_papers_outcomes():
    h2 = load("data/closed_loop_spring_h2.csv")
    notch = load("data/closed_loop_spring_hinf_notch.csv")
    assert "fell_at" in h2.meta and "fell_at" not in notch.meta
    # H2: phi's oscillation at the spring frequency grows second by second until the fall
    w = spring_mode(h2_bar().K).frequency
    amps = [oscillation_amplitude(h2.t, h2.phi, w, (a, a + 1.0))[0] for a in np.arange(1.0, h2.t[-1] - 1.0, 1.0)]
    assert len(amps) >= 4 and np.all(np.diff(amps) > 0)
    assert amps[-1] > 1.8 * amps[0]
    assert np.max(np.abs(notch.phi - np.pi)) < 0.15


def test_report_part_contributes_controllers_facts_and_figures(tmp_path):
    from pendcon_course.oscillatory.report_part import contribute
    from pendcon_course.report import ReportContext, write_json
    ctx = ReportContext(str(tmp_path))
    contribute(ctx)
    names = {"pole_placement_bar", "h2_bar", "hinf_bar", "hinf_notch"}
    assert names <= set(ctx.controllers) and names <= set(ctx.objects)
    for n in names:
        f = ctx.summary["controllers"][n]
        assert {"stable", "spring_damping", "sect5"} <= set(f)
        assert f["sect5"]["spring_damping"] == pytest.approx(f["spring_damping"], rel=1e-6)
        assert ctx.controllers[n]["sign"] == "u = K y"
    assert ctx.summary["controllers"]["h2_bar"]["stable"]["spring"] is False
    assert ctx.summary["controllers"]["hinf_notch"]["stable"]["spring"] is True
    for fig in ("fig_5_1", "fig_5_2", "fig_5_3"):
        assert os.path.getsize(tmp_path / f"{fig}.png") > 10_000
    write_json(str(tmp_path / "summary.json"), ctx.summary)
    json.loads((tmp_path / "summary.json").read_text())
