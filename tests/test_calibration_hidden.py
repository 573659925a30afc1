"""Calibration on randomly drawn rigs whose truth only the test knows (tests/calibration_helpers.py).

A handful of draws in the default run (tests/test_calibration_coverage.py has the larger study):
every identifiable base parameter inside its reported 95 % interval (pooled coverage >= 90 %), none
grossly outside, the held-out fit as good as the true parameters' own (the noise floor), the profile
written loads and reproduces the fit, and what is not identifiable is said and kept from START.
"""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from pendcon_course import dataio, rigs
from pendcon_course.calibration import CalibrationError, base_from_named, calibrate
from pendcon_course.calibration.base import named_start
from pendcon_course.calibration.fitting import held_out_fit
from pendcon_course.calibration.command import fitted_parameters
from pendcon_course.parameters import COURSE
from tests.calibration_helpers import covered, make_draw, truth_base

DRAWS = (0, 1, 2)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = []
    for k in DRAWS:
        d = make_draw("hidden", k, tmp_path_factory.mktemp(f"draw{k}"))
        cal = calibrate(d.records, d.start)
        out.append((d, cal, held_out_fit(d.records, d.start, truth_base(d))))
    return out


def test_intervals_cover_the_truth(results):
    hits = [v for d, cal, _ in results for v in covered(cal, d).values()]
    assert len(hits) >= 12 * len(results)
    assert np.mean(hits) >= 0.9, f"coverage {np.mean(hits):.2f} of {len(hits)} intervals"


def test_no_parameter_is_far_outside_its_interval(results):
    for d, cal, _ in results:
        tb = truth_base(d)
        for n, (lo, hi) in cal.intervals.items():
            if n in tb:
                half = (hi - lo) / 2
                assert abs(cal.base[n] - tb[n]) <= 3 * half, (n, cal.base[n], tb[n], half)


def test_held_out_fit_reaches_the_noise_floor(results):
    for d, cal, truth_fit in results:
        for f, fit in cal.fit_after.items():
            assert fit >= truth_fit[f] - 0.02, (f, fit, truth_fit[f])   # percentage points
            assert fit > cal.fit_before[f]


def test_what_is_not_identifiable_is_named_and_kept(results):
    for d, cal, _ in results:
        ni = set(cal.not_identifiable)
        assert {"J_rotor1", "gear1", "gear2"} <= ni
        assert len(ni & {"m1", "l1"}) == 1 and len(ni & {"m2", "l2"}) == 1
        for n in ni:
            assert cal.named[n] == d.start[n]
        assert ("k_i" in ni) == (d.start["input"] == "voltage")
        assert "not identifiable" in cal.evidence


def test_the_fitted_profile_loads_and_reproduces_the_fit(results, tmp_path):
    d, cal, _ = results[0]
    start = foreign_start(d)
    prof = rigs.save(tmp_path / "fitted.toml", fitted_parameters(cal, start), "fitted")
    b = base_from_named(named_start(prof.parameters))
    for n, v in cal.base.items():
        assert b[n] == pytest.approx(v, rel=1e-9, abs=1e-12), n


def foreign_start(d):
    return COURSE.with_(gear1=d.start["gear1"], gear2=d.start["gear2"], input=d.start["input"],
                        u_max=d.start["u_max"])


def test_voltage_rig_without_u2_keeps_starts_torque_constant(tmp_path):
    d = make_draw("no_u2", 0, tmp_path, kind="voltage", n_logs=3, u2_on=False)
    d.start["c_a"] = d.truth["c_a"]                # the motor's datasheet: the only scale there is
    cal = calibrate(d.records, d.start)
    assert "c_a" in cal.not_identifiable and "k" not in cal.intervals
    assert cal.base["k"] == d.truth["c_a"] * d.truth["k_i"]
    assert "START's torque constant" in cal.scale
    tb = truth_base(d)
    assert np.mean(list(covered(cal, d).values())) >= 0.8
    assert cal.base["a1"] == pytest.approx(tb["a1"], rel=0.02)


def test_too_little_data_is_refused(tmp_path):
    d = make_draw("short", 0, tmp_path, n_logs=1, duration=1.0)
    with pytest.raises(CalibrationError, match="too little data"):
        calibrate(d.records, d.start)


def _run(*args, env=None):
    return subprocess.run([sys.executable, "-m", "pendcon_course", *args], capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, cwd=os.path.dirname(os.path.dirname(__file__)))


@pytest.mark.slow
def test_command_line_writes_a_profile_and_one_json(tmp_path):
    d = make_draw("cli", 0, tmp_path, kind="voltage", n_logs=3)       # u2 fixes the scale, k is fitted
    files = []
    for i, rec in enumerate(d.records):
        files.append(str(tmp_path / f"rec{i}.csv"))
        dataio.save(files[-1], rec)
        assert "u2" in dataio.load(files[-1]).columns
    rigs.save(tmp_path / "start.toml", foreign_start(d), "start")
    out = _run("--rig", str(tmp_path / "start.toml"), "calibrate", *files, "-o",
               str(tmp_path / "fit.toml"), "--json")
    assert out.returncode == 0, out.stderr
    j = json.loads(out.stdout)
    assert set(j) >= {"parameters", "intervals", "fit_before", "fit_after", "not_identifiable", "evidence"}
    assert set(j["fit_after"]) == {os.path.basename(f) for f in files}
    show = _run("rig", "show", str(tmp_path / "fit.toml"))
    assert show.returncode == 0, show.stderr
    b = base_from_named(named_start(rigs.load(tmp_path / "fit.toml").parameters))
    for n, (lo, hi) in j["intervals"].items():
        if n in b:
            assert lo <= b[n] <= hi, n                 # the profile holds the fitted values
    assert "k" in j["intervals"] and "c_a" in j["parameters"]


def test_command_line_bad_input_is_one_line(tmp_path, capsys):
    from pendcon_course.cli import main
    bad = tmp_path / "bad.csv"
    bad.write_text("# pendcon-data: 1\n# experiment: free\n# sample_time: 0.01\nt,u,phi,delta\n0,0,0,x\n")
    assert main(["calibrate", str(bad), "-o", str(tmp_path / "x.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.csv" in err
    d = make_draw("cli_short", 0, tmp_path, n_logs=1, duration=1.0)
    dataio.save(tmp_path / "short.csv", d.records[0])
    assert main(["calibrate", str(tmp_path / "short.csv"), "-o", str(tmp_path / "x.toml")]) == 2
    err = capsys.readouterr().err
    assert "too little data" in err and err.count("\n") == 1 and "short.csv" in err
    assert not (tmp_path / "x.toml").exists()


def test_a_closed_loop_record_calibrates_with_an_open_loop_one(tmp_path):
    """Closed loop at up-up (the course's pole placement designed for the drawn rig, a multisine
    disturbance) plus one 5 s swing: the truth inside the intervals, and on the held-out closed-loop
    segments a misfit within 10 % of the true parameters' own."""
    from pendcon_course.calibration import foreign
    from pendcon_course.designs import pole_placement
    from tests.calibration_helpers import import_foreign
    d = make_draw("closed", 1, tmp_path, n_logs=1)
    log = foreign.record_closed_loop(d.truth, ("closed", 1, "loop"), pole_placement(
        params=foreign.rig_parameters(d.truth)).K, duration=10.0)
    assert log.t.size == 4000                       # it stayed up for the whole record
    foreign.write_foreign(tmp_path / "loop.csv", log)
    recs = [import_foreign(tmp_path / "loop.csv", log)] + d.records
    cal = calibrate(recs, d.start)
    assert all(covered(cal, d).values())
    truth_fit = held_out_fit(recs, d.start, truth_base(d))
    assert 100 - cal.fit_after["loop.csv"] <= 1.1 * (100 - truth_fit["loop.csv"])


def test_records_without_motion_are_refused(tmp_path):
    from pendcon_course.dataio import Record
    n = 4000
    rest = Record({"experiment": "free", "equilibrium": "down-down", "sample_time": 2.5e-3},
                  {"t": np.arange(n) * 2.5e-3, "u": np.zeros(n), "phi": np.zeros(n), "delta": np.zeros(n)},
                  "rest.csv")
    with pytest.raises(CalibrationError, match="do not excite"):
        calibrate([rest], COURSE)
