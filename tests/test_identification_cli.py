"""``python -m pendcon_course diagnose`` as the CONTRACT says: --json prints exactly one JSON object
with the CONTRACT's keys; unreadable input exits 2 with one line."""
import json
import subprocess
import sys

import pytest

from pendcon_course.extension import identified_resonance
from pendcon_course.identification.regenerate import bundled_files

KEYS = {"cause", "parameters", "fit_before", "fit_after", "candidates", "evidence", "intervals",
        "next_experiment"}


def _run(*args):
    return subprocess.run([sys.executable, "-m", "pendcon_course", "diagnose", *args],
                          capture_output=True, text=True, timeout=300)


def test_diagnose_json_on_the_bundled_data():
    files = bundled_files()
    p = _run(*files, "--json")
    assert p.returncode == 0, p.stderr
    def no_nan(c):
        raise AssertionError(f"not strict JSON: {c}")
    # exactly one strict JSON object: json.loads refuses trailing data, parse_constant NaN/Infinity
    obj = json.loads(p.stdout, parse_constant=no_nan)
    assert p.stdout.count("\n") == 1
    assert set(obj) == KEYS
    assert obj["cause"] == "resonance"
    assert set(obj["parameters"]) == {"omega", "damping", "k"}
    res, _ = identified_resonance()       # the bundled extension came from this same diagnosis
    assert obj["parameters"]["omega"] == pytest.approx(res.omega, rel=1e-3)
    assert obj["parameters"]["k"] == pytest.approx(res.k, rel=1e-3)
    assert set(obj["fit_before"]) == set(files) == set(obj["fit_after"])
    assert {c["cause"] for c in obj["candidates"]} == {"resonance", "delay", "actuator_lag", "gain",
                                                       "friction", "parameters"}
    # every parameter of the chosen cause has a 95 % interval around its estimate; the full data set
    # pins the resonance (no further experiment needed), and the interval holds the reference rig's
    # truth (the paper's H(s): 2600 rad/s, 0.04, 190; data/README.md)
    assert set(obj["intervals"]) == {"omega", "damping", "k"}
    for k, (lo, hi) in obj["intervals"].items():
        assert lo <= obj["parameters"][k] <= hi
    for k, true in (("omega", 2600.0), ("damping", 0.04), ("k", 190.0)):
        assert obj["intervals"][k][0] <= true <= obj["intervals"][k][1], (k, obj["intervals"])
    assert obj["next_experiment"] is None
    scores = [c["score"] for c in obj["candidates"]]
    assert scores == sorted(scores)       # best first
    assert obj["candidates"][0]["cause"] == "resonance"
    assert isinstance(obj["evidence"], str) and obj["evidence"]


def test_diagnose_bad_input_exit_2(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("# pendcon-data: 1\n# experiment: step\n# equilibrium: down-down\n"
                   "# sample_time: 0.001\n# amplitude: 1\nt,u,phi,delta\n0,1,0,0\n0.001,1,x,0\n")
    p = _run(str(bad), "--json")
    assert p.returncode == 2
    assert p.stdout == ""
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and str(bad) in lines[0] and ":8:" in lines[0]
    p = _run(str(tmp_path / "missing.csv"))
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1


def test_diagnose_too_short_record_exit_2(tmp_path):
    short = tmp_path / "short.csv"
    short.write_text("# pendcon-data: 1\n# experiment: step\n# equilibrium: down-down\n"
                     "# sample_time: 0.001\n# amplitude: 1\nt,u,phi,delta\n0,1,0,0\n0.001,1,0,0\n")
    p = _run(str(short), "--json")
    assert p.returncode == 2 and p.stdout == ""
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and str(short) in lines[0] and "too short" in lines[0], p.stderr


def test_a_single_fast_step_says_the_resonance_is_not_pinned_down():
    """One 40 ms step at 20 us: a resonance is found, but other starts explain the held-out data as
    well with other parameters, and the evidence must say so (the full data set must not)."""
    p = _run("data/step_fast.csv", "--json")
    assert p.returncode == 0, p.stderr
    obj = json.loads(p.stdout)
    assert obj["cause"] == "resonance" and "do not pin the parameters down" in obj["evidence"]
    e = obj["next_experiment"]
    assert e is not None and e["experiment"] == "sine" and e["why"]
    assert e["sample_time"] <= 2 * 3.14159 / e["frequency"] / 10     # sampled well above the sine
    full = json.loads(_run(*bundled_files(), "--json").stdout)
    assert "do not pin" not in full["evidence"]


def test_diagnose_tolerance_flag(tmp_path):
    p = _run("data/step_long.csv", "data/sine_50.csv", "--json", "--tolerance", "0.5")
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["cause"] == "none"       # 50 % model error allowed: nothing to name
    p = _run("data/step_long.csv", "--tolerance", "2")
    # argparse's usage, then one error line naming the flag
    assert p.returncode == 2 and p.stdout == "" and "--tolerance" in p.stderr.strip().splitlines()[-1]
