"""The wire protocol's pieces (frames, CRC, resync, layouts), the crash-safe recorder, the
experiment description and the host-loop criterion."""
import math
import os
import signal
import socket
import subprocess
import sys
import time

import control as ct
import numpy as np
import pytest

from pendcon_course import dataio
from pendcon_course.rig import protocol as P
from pendcon_course.rig.experiment import Experiment, discretise, waveform
from pendcon_course.rig.hostloop import check_latency, delay_margin
from pendcon_course.rig.recorder import Recorder
from tests.rig_helpers import _limit  # noqa: F401

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_crc_test_vector_and_frame_layout():
    assert P.crc32(b"123456789") == 0xCBF43926
    f = P.encode(P.SET_VOLTAGE, 0x1234, P.pack_setv(1.5, 7))
    assert f[0] == 0xA5 and f[1:3] == (8).to_bytes(2, "little") and f[3:5] == b"\x34\x12"
    assert f[5] == P.SET_VOLTAGE and len(f) == 6 + 8 + 4
    assert int.from_bytes(f[-4:], "little") == P.crc32(f[1:-4])
    assert P.encode(P.HEARTBEAT, 7).hex() == "a50000070002b480632d"   # the doc's example


def _frames(data):
    r = P.FrameReader()
    r.feed(data)
    return r, list(r.frames())


def test_reader_resynchronises_after_damage():
    good = [P.encode(P.PING, i, np.float64(i).tobytes()) for i in range(5)]
    bad = bytearray(good[1])
    bad[8] ^= 0xFF
    stream = b"\x00\xa5\xff" + good[0] + bytes(bad) + good[2] + good[3][:9] + good[4]
    r, fr = _frames(stream)
    assert [f.seq for f in fr] == [0, 2, 4] and r.crc_errors >= 2
    r, fr = _frames(b"".join(good))
    assert [f.seq for f in fr] == [0, 1, 2, 3, 4] and r.crc_errors == 0
    r = P.FrameReader()                      # byte by byte
    out = []
    for b in b"".join(good):
        r.feed(bytes([b]))
        out += list(r.frames())
    assert [f.seq for f in out] == list(range(5))


def test_payload_layouts_round_trip():
    s = P.Sample(1, 0.001, 2, -1, 4096, -3, 1.5, 0.25, 6.0, 0x09, 0)
    assert P.unpack_sample(P.pack_sample(s)) == s
    with pytest.raises(P.ProtocolError, match="SAMPLE payload"):
        P.unpack_sample(b"\x00" * 5)
    spec = P.unpack_start(P.pack_start("sine", "down-down", 5e-5, 2000, 1.0, 2470.0))
    assert spec["kind"] == "sine" and spec["sample_time"] == 5e-5 and spec["frequency"] == 2470.0
    A, B, C, D, y0 = np.eye(2), np.ones((2, 2)), np.ones((1, 2)), np.zeros((1, 2)), [0, math.pi]
    out = P.unpack_controller(P.pack_controller(A, B, C, D, y0))
    for a, b in zip(out, (A, B, C, D, y0)):
        np.testing.assert_array_equal(a, np.asarray(b, float).reshape(a.shape))
    with pytest.raises(P.ProtocolError, match="must be"):
        P.unpack_controller(P.pack_controller(A, B, C, D, y0)[:-1])


def test_recorder_file_is_valid_while_running_and_after_a_crash(tmp_path):
    path = tmp_path / "r.csv"
    rec = Recorder(path, {"experiment": "step", "equilibrium": "down-down", "sample_time": 1e-3,
                          "amplitude": 1.0}, flush_every=1)
    for k in range(5):
        rec.write(1.0, 0.001 * k, 0.0, 0.5, 0.0)
    r = dataio.load(path)                    # mid-run, no finish: a killed process leaves this
    assert len(r) == 5 and r.meta["complete"] == "false" and "did not finish" in r.meta["fault"]
    rec.finish()
    r = dataio.load(path)
    assert r.meta["complete"] == "true" and r.meta["fault"] == "none" and len(r) == 5
    rec2 = Recorder(tmp_path / "f.csv", {"experiment": "free", "equilibrium": "up-up",
                                         "sample_time": 1e-3})
    for k in range(3):
        rec2.write(0, 0, 0, 0, 0)
    rec2.fail("x" * 1000 + "\nsecond line")
    r2 = dataio.load(tmp_path / "f.csv")
    assert r2.meta["complete"] == "false" and len(r2.meta["fault"]) < 200
    rec3 = Recorder(tmp_path / "one.csv", {"experiment": "free", "equilibrium": "up-up",
                                           "sample_time": 1e-3}, flush_every=1)
    rec3.write(0, 0, 0, 0, 0)                   # a fault right after the first sample
    rec3.fail("e-stop by the host")
    r3 = dataio.load(tmp_path / "one.csv")
    assert len(r3) == 1 and r3.meta["fault"] == "e-stop by the host"


def test_experiment_validation_and_waveforms():
    for kw, msg in (({"kind": "sine", "duration": 1.0}, "frequency"),
                    ({"kind": "chirp", "duration": 1.0, "w0": 5.0, "w1": 1.0}, "w0 < w1"),
                    ({"kind": "step", "duration": -1.0}, "positive"),
                    ({"kind": "step", "duration": 1e-4}, "fewer than 2"),
                    ({"kind": "step", "duration": 1.0, "amplitude": float("nan")}, "finite"),
                    ({"kind": "closed_loop", "duration": 1.0}, "needs a controller"),
                    ({"kind": "step", "duration": 1.0, "equilibrium": "sideways"}, "equilibrium")):
        with pytest.raises(ValueError, match=msg):
            Experiment(**kw)
    e = Experiment("sine", 0.01, 1e-4, amplitude=2.0, frequency=100.0)
    assert abs(waveform(e, 50) - 2.0 * math.sin(100.0 * 50e-4)) < 1e-15
    with pytest.raises(ValueError, match="2 inputs|inputs \\(delta, phi\\)"):
        discretise(ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), 1e-3)
    Kd = discretise(ct.ss([[-10.0]], [[1.0, 2.0]], [[3.0]], [[0.5, 0.0]]), 1e-3)
    assert Kd.A.shape == (1, 1) and abs(Kd.A[0, 0] - (1 - 5e-3) / (1 + 5e-3)) < 1e-12
    np.testing.assert_array_equal(Kd.y0, [0.0, math.pi])


def test_delay_margin_and_criterion():
    K = ct.ss(ct.tf([[[0], [-0.2, 0]]], [[[1], [0.02, 1]]]))
    dm, cross = delay_margin(K, equilibrium="down-down")
    assert 0.05 < dm < 1.0 and all(w > 0 and 0 < pm <= 2 * math.pi for w, pm in cross)
    ok = check_latency([1e-3] * 20, 1e-2, dm, cross)
    assert ok.accepted and "<=" in ok.reason
    bad = check_latency([dm] * 20, 1e-2, dm, cross)
    assert not bad.accepted and "refused" in bad.reason and "phase margin" in bad.reason
    assert not check_latency([], 1e-2, dm).accepted
    with pytest.raises(ValueError, match="unstable"):
        delay_margin(ct.ss([], [], [], [[0.0, 50.0]]), equilibrium="down-down")


def _free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def _start_cli(port, *extra):
    proc = subprocess.Popen([sys.executable, "-m", "pendcon_course", "rig-emulator", "--port",
                             str(port), "--seed", "2", *extra], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()            # bounded by the test's time limit
    assert f"127.0.0.1:{port}" in line, line + proc.stderr.read()
    return proc


def test_cli_emulator_serves_and_stops_when_asked(tmp_path):
    from pendcon_course.rig import connect
    port = _free_port()
    proc = _start_cli(port)
    try:
        with connect(f"socket://127.0.0.1:{port}", timeout=10.0) as rig:
            rec = rig.step(1.0, duration=0.2, path=tmp_path / "s.csv")
            assert rec.complete and len(rec.record) == 200
            rig.shutdown_emulator()
        assert proc.wait(timeout=30) == 0      # generous: the machine may be loaded
        assert "stopped" in proc.stdout.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)


def test_cli_emulator_stops_on_ctrl_c():
    port = _free_port()
    proc = _start_cli(port, "--realtime")
    try:
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=30) == 0      # generous: the machine may be loaded
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)


def test_realtime_emulator_paces_experiments(tmp_path):
    from pendcon_course.rig import connect
    from pendcon_course.rig.emulator import Emulator
    with Emulator(0, realtime=True, seed=1) as emu, connect(emu.url, timeout=5.0) as rig:
        t0 = time.monotonic()
        rec = rig.step(1.0, duration=0.3, path=tmp_path / "rt.csv")
        assert rec.complete and len(rec.record) == 300 and time.monotonic() - t0 >= 0.29


def test_emulator_listens_on_loopback_only():
    from pendcon_course.rig.emulator import Emulator
    emu = Emulator(0)
    try:
        assert emu.sock.getsockname()[0] == "127.0.0.1"
    finally:
        emu.stop()
