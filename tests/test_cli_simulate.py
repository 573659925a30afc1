"""``python -m pendcon_course simulate`` and ``--help`` exactly as the CONTRACT says."""
import subprocess
import sys

import numpy as np
import pytest

from pendcon_course import dataio
from pendcon_course.cli import main
from pendcon_course.extension import identified_resonance
from pendcon_course.plant import Plant
from pendcon_course.simulate import simulate


@pytest.fixture()
def step_file(tmp_path):
    n, ts = 400, 1e-3
    u = np.where(np.arange(n) >= 50, 12.0, 0.0)   # 12 V: above the 10 V limit on purpose
    rec = dataio.Record({"experiment": "step", "equilibrium": "down-down", "sample_time": ts,
                         "amplitude": 12.0, "description": "cli test", "operator": "pytest"},
                        {"t": np.arange(n) * ts, "u": u, "phi": np.zeros(n), "delta": np.zeros(n),
                         "i": np.zeros(n)})
    path = tmp_path / "in.csv"
    dataio.save(path, rec)
    return path


def test_simulate_writes_the_contract_format(step_file, tmp_path):
    out = tmp_path / "out.csv"
    assert main(["simulate", str(step_file), "-o", str(out)]) == 0
    rec, inp = dataio.load(out), dataio.load(step_file)
    assert list(rec.columns) == ["t", "u", "phi", "delta"]
    assert rec.meta == inp.meta                       # same metadata, unknown keys kept
    np.testing.assert_array_equal(rec.u, inp.u)
    ref = simulate(Plant.nominal(), u=inp.u, sample_time=inp.sample_time)
    np.testing.assert_allclose(rec.phi, ref.phi, atol=1e-11)
    np.testing.assert_allclose(rec.delta, ref.delta, atol=1e-11)


def test_models_and_limits_differ_as_documented(step_file, tmp_path):
    runs = {}
    for name, extra in {"nom": [], "ext": ["--model", "extended"], "free": ["--no-limits"]}.items():
        out = tmp_path / f"{name}.csv"
        assert main(["simulate", str(step_file), "-o", str(out), *extra]) == 0
        runs[name] = dataio.load(out)
    ext = simulate(Plant.extended(resonance=identified_resonance()[0]), u=runs["nom"].u,
                   sample_time=1e-3)
    np.testing.assert_allclose(runs["ext"].phi, ext.phi, atol=1e-11)
    assert np.max(np.abs(runs["ext"].delta - runs["nom"].delta)) > 1e-4
    # an ideal amplifier passes the 12 V; nothing else changes
    free = simulate(Plant.nominal().with_(u_max=None), u=runs["nom"].u, sample_time=1e-3)
    np.testing.assert_allclose(runs["free"].phi, free.phi, atol=1e-11)
    assert runs["free"].phi[-1] > 1.15 * runs["nom"].phi[-1]


@pytest.mark.parametrize("content, message", [
    ("", "empty file"),
    ("# pendcon-data: 1\n# experiment: step\n# equilibrium: down-down\n# sample_time: 0.001\n"
     "# amplitude: 1\nt,u,phi\n0,0,0\n0.001,0,0\n", "missing column delta"),
    ("# pendcon-data: 1\n# experiment: walk\n", "unknown experiment 'walk'"),
    ("# pendcon-data: 1\n# experiment: free\n# equilibrium: down-down\n# sample_time: 0.001\n"
     "# start: swinging\nt,u,phi,delta\n0,0,0,0\n0.001,0,0,0\n", "unknown start 'swinging'"),
    ("# pendcon-data: 1\n# experiment: free\n# equilibrium: down-down\n# sample_time: 0.001\n"
     "t,u,phi,delta,u2\n0,0,0,0,0\n0.001,0,0,0,inf\n", "column 'u2' is inf"),
])
def test_bad_input_exit_2_with_one_line(tmp_path, content, message):
    p = tmp_path / "bad.csv"
    p.write_text(content)
    proc = subprocess.run([sys.executable, "-m", "pendcon_course", "simulate", str(p), "-o",
                           str(tmp_path / "o.csv")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "bad.csv" in lines[0]
    assert "Traceback" not in proc.stderr


def test_unwritable_output_is_one_line(step_file, tmp_path, capsys):
    assert main(["simulate", str(step_file), "-o", str(tmp_path / "no" / "dir" / "o.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot write" in err[0]


@pytest.mark.parametrize("cmd", [[], ["simulate"], ["diagnose"], ["report"], ["rig-emulator"]])
def test_help_on_every_command(cmd):
    proc = subprocess.run([sys.executable, "-m", "pendcon_course", *cmd, "--help"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and "usage: python -m pendcon_course" in proc.stdout


def test_unknown_command_exit_2():
    proc = subprocess.run([sys.executable, "-m", "pendcon_course", "fly"], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2 and "invalid choice" in proc.stderr


def test_report_out_that_is_a_file_is_one_line(tmp_path, capsys):
    f = tmp_path / "taken"
    f.write_text("not a directory")
    assert main(["report", "--out", str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(f) in err[0] and "not a directory" in err[0]
    assert main(["report", "--out", str(f / "sub")]) == 2          # below a file: cannot create
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot create" in err[0]


@pytest.mark.parametrize("port", ["99999", "0", "abc"])
def test_rig_emulator_bad_port_exit_2(port):
    proc = subprocess.run([sys.executable, "-m", "pendcon_course", "rig-emulator", "--port", port],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "--port" in proc.stderr and "Traceback" not in proc.stderr


def test_rig_emulator_port_in_use_exit_2():
    import socket
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        port = s.getsockname()[1]
        proc = subprocess.run([sys.executable, "-m", "pendcon_course", "rig-emulator", "--port", str(port)],
                              capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and f"cannot serve on 127.0.0.1:{port}" in proc.stderr
    assert "Traceback" not in proc.stderr
