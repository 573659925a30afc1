"""``import``: foreign logs (other names, units, signs, jittered time) into the course's format."""
import os
import subprocess
import sys

import numpy as np
import pytest

from pendcon_course import dataio
from pendcon_course.dataio import DataError
from pendcon_course.logimport import import_log, parse_map

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _foreign(tmp_path, rng, n=400, ts=0.004, jitter=0.2, delim=";"):
    """A log as a lab firmware writes it: time in ms with jitter, angles from another zero, torque sign
    flipped, an extra column; returns the path and the true signals (functions of time)."""
    t = 0.0123 + (np.arange(n) + rng.uniform(-jitter, jitter, n)) * ts  # logs rarely start at 0
    phi = lambda s: np.pi + 0.1 * np.sin(3.0 * s)  # noqa: E731
    delta = lambda s: 0.05 * np.cos(5.0 * s)  # noqa: E731
    u = np.where((np.arange(n) // 37) % 2 == 0, 0.4, -0.3)  # commands held between log stamps
    path = tmp_path / "log.csv"
    with open(path, "w") as fh:
        fh.write("# some firmware header\n")
        fh.write(delim.join(["time_ms", "pos 1", "q2", "tau1", "temp"]) + "\n")
        for k in range(n):
            fh.write(delim.join(f"{v:.10g}" for v in (t[k] * 1e3, phi(t[k]) - np.pi, delta(t[k]), -u[k], 25.0))
                     + "\n")
    return str(path), t, phi, delta, u


def test_roundtrip_of_a_jittered_foreign_log(tmp_path):
    rng = np.random.default_rng(7)
    ts = 0.004
    path, t, phi, delta, u = _foreign(tmp_path, rng, ts=ts)
    rec = import_log(path, ["t=time_ms/1000", "phi={pos 1}+pi", "delta=q2", "u=-tau1"], sample_time=ts,
                     start="measured")
    grid = rec.t
    assert grid[0] == 0.0 and np.allclose(np.diff(grid), ts)
    tt = grid + t[0]
    # linear interpolation error bound: max|f''| h^2 / 8 with h the largest log step (1.4 ts)
    h = np.max(np.diff(t))
    assert np.max(np.abs(rec.phi - phi(tt))) <= 0.1 * 9.0 * h ** 2 / 8 + 1e-9
    assert np.max(np.abs(rec.delta - delta(tt))) <= 0.05 * 25.0 * h ** 2 / 8 + 1e-9
    # zero-order hold, checked sample by sample: the command in force at the middle of each interval
    rel = t - t[0]
    want = np.array([u[np.nonzero(rel <= g + ts / 2 + 1e-12)[0][-1]] for g in grid])
    assert np.array_equal(rec.u, want)
    steps = (np.diff(t) - ts) / ts
    assert rec.meta["import_jitter_max"] == pytest.approx(np.max(np.abs(steps)))
    assert rec.meta["start"] == "measured"


def test_cli_import_writes_a_file_the_loader_accepts(tmp_path):
    rng = np.random.default_rng(3)
    path, t_log, *_ = _foreign(tmp_path, rng, delim=",")
    out = str(tmp_path / "out.csv")
    proc = subprocess.run([sys.executable, "-m", "pendcon_course", "import", path, "-o", out,
                           "--map", "t=time_ms/1000", "--map", "phi={pos 1}+3.14159265", "--map", "psi=q2",
                           "--map", "u=-tau1", "--experiment", "closed_loop", "--controller", "theirs",
                           "--equilibrium", "up-up", "--start", "measured"],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr
    rec = dataio.load(out)
    assert rec.experiment == "closed_loop" and rec.equilibrium == "up-up" and rec.meta["controller"] == "theirs"
    # psi = q2 and phi = pos1 + pi: delta = psi - phi = q2 - pos1 - pi
    s = rec.t + t_log[0]
    assert np.allclose(rec.delta + np.pi, 0.05 * np.cos(5.0 * s) - 0.1 * np.sin(3.0 * s), atol=2e-4)


def test_second_torque_column_is_held_like_the_first(tmp_path):
    path = _log(tmp_path, ["0,0,0,0", "0.011,0,0,1", "0.019,0,0,2", "0.031,0,0,3"])
    rec = import_log(path, ["t=t", "phi=x", "delta=y", "u=v", "u2=-0.5*v"], sample_time=0.01)
    # grid intervals centred on .005, .015, .025, .035: the command in force there is v = 0, 1, 2, 3
    assert np.array_equal(rec.columns["u2"], [0.0, -0.5, -1.0, -1.5])


def test_affine_maps():
    cols = ["a", "b c"]
    m = parse_map("u=-a*2.5", cols)
    assert (m.column, m.scale, m.offset) == ("a", -2.5, 0.0)
    m = parse_map("phi=({b c} - 10) / 4 + pi", cols)
    assert m.column == "b c" and m.scale == 0.25 and m.offset == pytest.approx(np.pi - 2.5)
    m = parse_map("t = 1e-3 * a", cols)
    assert m.scale == 1e-3


@pytest.mark.parametrize("text,why", [
    ("u=x", "no column 'x'"), ("u=a*a", "multiplies a column by a column"), ("u=a+b", "two columns"),
    ("u=a/a", "divides by a column"), ("u=2", "names no column"), ("u=a*0", "by zero"), ("w=a", "unknown course column"),
    ("u=a/0", "divides by zero"), ("ua", "NAME=EXPR"), ("u=a(", "not a valid expression"),
    ("u=__import__('os')", "no column"),
])
def test_bad_maps_are_named(text, why):
    with pytest.raises(DataError, match=why):
        parse_map(text, ["a", "b"])


def _log(tmp_path, rows, header="t,x,y,v"):
    p = tmp_path / "l.csv"
    p.write_text(header + "\n" + "\n".join(rows) + "\n")
    return str(p)


MAPS = ["t=t", "phi=x", "delta=y", "u=v"]


def test_refuses_time_that_goes_back(tmp_path):
    path = _log(tmp_path, ["0,0,0,0", "0.01,0,0,0", "0.02,0,0,0", "0.015,0,0,0"])
    with pytest.raises(DataError, match=r"l\.csv:5: time does not increase"):
        import_log(path, MAPS)


def test_refuses_a_gap_longer_than_ten_samples(tmp_path):
    rows = [f"{0.01 * k},0,0,0" for k in range(20)] + ["0.4,0,0,0"]
    with pytest.raises(DataError, match=r"l\.csv:22: gap of 0\.21 s"):
        import_log(_log(tmp_path, rows), MAPS)


def test_refuses_nan_and_text_in_a_mapped_column(tmp_path):
    with pytest.raises(DataError, match=r"l\.csv:3: column 'x' is nan"):
        import_log(_log(tmp_path, ["0,0,0,0", "0.01,nan,0,0", "0.02,0,0,0"]), MAPS)
    with pytest.raises(DataError, match=r"l\.csv:4: non-numeric value 'abc' in column 'y'"):
        import_log(_log(tmp_path, ["0,0,0,0", "0.01,0,0,0", "0.02,0,abc,0"]), MAPS)


def test_refuses_missing_maps(tmp_path):
    path = _log(tmp_path, ["0,0,0,0", "0.01,0,0,0"])
    with pytest.raises(DataError, match="no --map for 'delta' or 'psi'"):
        import_log(path, ["t=t", "phi=x", "u=v"])
    with pytest.raises(DataError, match="no --map for 'u'"):
        import_log(path, ["t=t", "phi=x", "delta=y"])


def test_cli_bad_map_is_one_line_exit_2(tmp_path):
    path = _log(tmp_path, ["0,0,0,0", "0.01,0,0,0"])
    proc = subprocess.run([sys.executable, "-m", "pendcon_course", "import", path, "-o", str(tmp_path / "o.csv"),
                           "--map", "t=t", "--map", "phi=nope", "--map", "delta=y", "--map", "u=v"],
                          capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and "nope" in proc.stderr
