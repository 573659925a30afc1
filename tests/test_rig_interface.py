"""The rig interface, the same tests on both back ends: the simulated rig (in-process) and the
emulator over a real loopback socket (TCLab style)."""
import math
import time

import numpy as np
import pytest

from pendcon_course import dataio
from pendcon_course.rig import RigError, RigFault, RigWarning, connect
from pendcon_course.rig.experiment import Experiment, waveform
from tests.rig_helpers import (_limit, diverging_controller, emulator, open_rig,  # noqa: F401
                               stabilising_controller)

BACKENDS = ["sim", "emulator"]


@pytest.fixture(params=BACKENDS)
def rig(request, emulator):  # noqa: F811
    r = open_rig(request.param, emulator)
    yield r
    r.close()


def test_boots_disarmed_and_reads(rig):
    st = rig.status()
    assert not st.armed and st.fault == "none" and not st.watchdog
    m = rig.read()
    assert abs(m.phi) < 1e-2 and abs(m.delta) < 1e-2 and m.u == 0.0
    assert 0.0 <= m.age < 0.5


def test_write_needs_arm_and_sane_values(rig):
    with pytest.raises(RigError, match="not armed"):
        rig.write(1.0)
    rig.arm()
    for bad in (float("nan"), float("inf"), 50.0):
        with pytest.raises(ValueError):
            rig.write(bad)
    rig.write(2.0)
    deadline = time.monotonic() + 2
    while rig.read().u != 2.0 and time.monotonic() < deadline:
        time.sleep(0.002)
    assert rig.read().u == 2.0
    rig.disarm()
    deadline = time.monotonic() + 2
    while rig.read().u != 0.0 and time.monotonic() < deadline:
        time.sleep(0.002)
    assert rig.read().u == 0.0 and not rig.status().armed


def test_step_records_contract_csv(rig, tmp_path):
    path = tmp_path / "step.csv"
    rec = rig.step(1.0, duration=0.5, sample_time=1e-3, t_step=0.1, path=path)
    assert rec.complete and rec.fault is None and rec.n_samples == 500
    r = dataio.load(path)
    assert r.experiment == "step" and r.equilibrium == "down-down" and r.sample_time == 1e-3
    assert r.meta["complete"] == "true" and r.meta["fault"] == "none"
    assert set(r.columns) == {"t", "u", "phi", "delta", "i", "d"}
    e = Experiment("step", 0.5, 1e-3, amplitude=1.0, t_step=0.1)
    np.testing.assert_array_equal(r.u, [waveform(e, k) for k in range(500)])
    res = 2 * math.pi / 8192
    assert np.allclose(r.phi / res, np.round(r.phi / res))          # encoder counts
    assert np.abs(r.phi[:100]).max() <= res and r.phi[150:].max() > 10 * res  # moves after the step


def test_sine_at_2470(rig, tmp_path):
    rec = rig.sine(1.0, 2470.0, duration=0.05, sample_time=5e-5, path=tmp_path / "s.csv")
    r = rec.record
    assert rec.complete and len(r) == 1000
    assert r.meta["frequency"] == 2470.0 and r.meta["amplitude"] == 1.0
    assert abs(np.max(r.u) - 1.0) < 1e-3


def test_chirp(rig, tmp_path):
    rec = rig.chirp(2.0, 200.0, 2000.0, duration=0.05, sample_time=1e-4, path=tmp_path / "c.csv")
    r = rec.record
    assert rec.complete and len(r) == 500 and r.meta["w0"] == "200.0" and r.meta["w1"] == "2000.0"
    e = Experiment("chirp", 0.05, 1e-4, amplitude=2.0, w0=200.0, w1=2000.0)
    np.testing.assert_allclose(r.u, [waveform(e, k) for k in range(500)], atol=1e-6)  # float32 u


def test_closed_loop_at_up_up_with_disturbance(rig, tmp_path):
    rec = rig.closed_loop(stabilising_controller(), duration=2.0, name="pp", disturbance=1.0,
                          d_start=0.5, path=tmp_path / "cl.csv")
    r = rec.record
    assert rec.complete and len(r) == 2000
    assert r.experiment == "closed_loop" and r.meta["controller"] == "pp"
    assert np.all(r.columns["d"][:500] == 0) and np.all(r.columns["d"][500:] == 1.0)
    assert np.max(np.abs(r.phi - np.pi)) < 0.6          # it stays up (the angle limit is 1 rad)
    assert np.std(r.u[1500:]) > 0 and abs(np.mean(r.u[1800:]) - 1.0) > 0.1  # it acts


def test_estop_latches_until_reset(rig):
    rig.arm()
    rig.estop()
    st = rig.status()
    assert not st.armed and st.fault != "none"
    with pytest.raises(RigError, match="latched"):
        rig.arm()
    rig.reset()
    rig.arm()
    assert rig.status().armed


def test_angle_limit_stops_and_keeps_file(rig, tmp_path):
    rig.arm(angle_limit=0.02)
    with pytest.warns(RigWarning, match="angle limit"):
        rec = rig.step(3.0, duration=1.0, path=tmp_path / "a.csv")
    r = dataio.load(tmp_path / "a.csv")
    assert not rec.complete and r.meta["complete"] == "false" and "angle limit" in r.meta["fault"]
    assert 10 < len(r) < 1000 and r.u[-1] == 0.0 and r.u[-2] == 3.0
    assert rig.status().fault != "none"
    with pytest.raises(RigError, match="latched"):
        rig.step(1.0, duration=0.1)
    rig.reset()


def test_controller_that_outputs_nan_ends_safe(rig, tmp_path):
    with pytest.raises(RigFault, match="not finite"):
        rig.closed_loop(diverging_controller(), duration=2.0, name="bad", path=tmp_path / "n.csv",
                        strict=True)
    r = dataio.load(tmp_path / "n.csv")
    assert r.meta["complete"] == "false" and "not finite" in r.meta["fault"]
    assert r.u[-1] == 0.0 and len(r) > 100
    assert rig.read().u == 0.0 and not rig.status().armed
    rig.reset()


def test_exception_in_user_code_ends_safe(rig, tmp_path):
    seen = []

    def callback(batch):
        seen.extend(batch)
        if len(seen) > 50:
            raise ZeroDivisionError("student bug")

    with pytest.raises(ZeroDivisionError):
        rig.step(1.0, duration=2.0, path=tmp_path / "x.csv", callback=callback)
    r = dataio.load(tmp_path / "x.csv")
    assert r.meta["complete"] == "false" and "ZeroDivisionError" in r.meta["fault"]
    assert len(r) >= len(seen) > 50
    assert rig.status().fault != "none" and not rig.status().armed
    deadline = time.monotonic() + 2
    while rig.read().u != 0.0 and time.monotonic() < deadline:
        time.sleep(0.002)
    assert rig.read().u == 0.0
    rig.reset()


def test_host_loop_slow_experiment(rig, tmp_path):
    import control as ct
    K = ct.ss(ct.tf([[[0], [-0.2, 0]]], [[[1], [0.02, 1]]]))   # damping of phi, hanging: a slow loop
    rep = rig.host_loop(K, duration=0.5, sample_time=1e-2, equilibrium="down-down",
                        path=tmp_path / "h.csv")
    assert rep.check.accepted and rep.recording.complete and rep.n_samples == 50
    assert rep.delay_median >= 1e-2 - 1e-12      # a command is applied one sample later at best
    assert 0 <= rep.deadline_misses <= rep.n_samples // 2     # measured (the machine may be loaded)
    r = rep.recording.record
    assert r.experiment == "closed_loop"


def test_host_loop_refused_when_too_slow(rig):
    import control as ct
    K = ct.ss([], [], [], [[0.0, -2.0]])     # a stiff P loop on the hanging pendulum: 6.6 deg margin
    with pytest.raises(RigError, match="refused: loop delay .* exceeds half the delay margin"):
        rig.host_loop(K, duration=0.5, sample_time=1e-2, equilibrium="down-down")
    assert not rig.status().running


def test_replay_rig(tmp_path):
    with connect(seed=5) as sim:
        sim.step(1.0, duration=0.2, path=tmp_path / "orig.csv")
    with connect(str(tmp_path / "orig.csv")) as rp:
        m = rp.read()
        assert m.t == 0.0
        rec = rp.step(1.0, duration=0.2, path=tmp_path / "copy.csv")
        with pytest.raises(RigError, match="replay"):
            rp.write(1.0)
        with pytest.raises(RigError, match="holds a step"):
            rp.sine(1.0, 10.0, duration=0.2)
    a, b = dataio.load(tmp_path / "orig.csv"), dataio.load(tmp_path / "copy.csv")
    assert rec.complete
    for c in ("t", "u", "phi", "delta", "i"):
        np.testing.assert_array_equal(a.columns[c], b.columns[c])


def test_connect_errors():
    with pytest.raises(RigError, match="cannot open"):
        connect("socket://127.0.0.1:1").open()
    with pytest.raises(RigError, match="no such file"):
        connect("/nonexistent/rec.csv").open()
    with pytest.raises(ValueError, match="unknown experiment"):
        Experiment("jump", 1.0)


def test_simulated_rig_realtime_pacing_and_watchdog(tmp_path):
    with connect("sim://?seed=4&realtime") as rig:
        t0 = time.monotonic()
        rec = rig.step(1.0, duration=0.3, path=tmp_path / "rt.csv")
        assert rec.complete and time.monotonic() - t0 >= 0.29          # paced to the clock
        rig.arm(watchdog=0.05)
        rig.write(1.0)
        time.sleep(0.2)                                                # the host falls silent
        m = rig.read()
        assert m.watchdog and m.u == 0.0 and not m.armed
        rig.arm()
        assert not rig.status().watchdog


def test_fast_simulated_rig_is_fast(tmp_path):
    with connect(seed=4) as rig:
        t0 = time.monotonic()
        rec = rig.step(1.0, duration=5.0, path=tmp_path / "f.csv")
        assert rec.complete and time.monotonic() - t0 < 5.0 / 2          # faster than real time
