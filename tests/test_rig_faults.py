"""Fault injection over a real loopback socket: host -> fault proxy -> emulator.

Every fault ends safe (output 0), is reported clearly, and loses no recorded sample: the recording
holds every sample the device took (damaged or lost frames are fetched again), or -- when the link
itself is gone -- every sample received, in a valid file marked incomplete.
"""
import math
import threading
import time

import numpy as np
import pytest

from pendcon_course import dataio
from pendcon_course.rig import RigError, RigWarning, connect
from pendcon_course.rig import protocol as P
from pendcon_course.rig.experiment import Experiment, waveform
from pendcon_course.rig.faultproxy import FaultProxy
from tests.rig_helpers import _limit, emulator, open_rig  # noqa: F401


@pytest.fixture
def proxy(emulator):  # noqa: F811
    p = FaultProxy(emulator.port)
    yield p
    p.close()


def _rig(proxy, **kw):
    rig = connect(proxy.url, timeout=kw.pop("timeout", 2.0), **kw).open()
    rig.reset()                     # the emulator keeps latches across connections (section 7)
    rig.place("down-down")
    return rig


def _assert_all_samples(rec, n, amplitude=1.0, ts=1e-3):
    r = dataio.load(rec.path)
    assert rec.complete and r.meta["complete"] == "true" and len(r) == n
    e = Experiment("step", n * ts, ts, amplitude=amplitude)
    np.testing.assert_array_equal(r.u, [waveform(e, k) for k in range(n)])   # no gap, no repeat
    return r


@pytest.mark.parametrize("action", ["corrupt", "drop_bytes", "duplicate", "dup_bytes", "truncate",
                                    "drop"])
def test_damaged_stream_loses_no_sample(proxy, emulator, action, tmp_path):  # noqa: F811
    rig = _rig(proxy)
    try:
        proxy.inject("down", action, P.SAMPLE, count=6, skip=150)
        rec = rig.step(1.0, duration=0.6, path=tmp_path / "s.csv")
        assert proxy.applied[action] == 6
        _assert_all_samples(rec, 600)
        assert rig.read(fresh=True).u == 0.0 and not rig.status().armed    # safe after the end
        if action in ("corrupt", "drop_bytes", "truncate", "dup_bytes"):
            assert rig.reader.crc_errors + rig.reader.skipped_bytes > 0
    finally:
        rig.close()


@pytest.mark.parametrize("action", ["corrupt", "drop_bytes", "truncate", "drop", "duplicate"])
def test_damaged_commands_are_retried_and_run_once(proxy, emulator, action, tmp_path):  # noqa: F811
    rig = _rig(proxy, timeout=1.2)
    try:
        proxy.inject("up", action, P.START_EXPERIMENT, count=1)
        proxy.inject("up", action, P.ARM, count=1)
        rec = rig.step(1.0, duration=0.3, path=tmp_path / "c.csv")
        assert proxy.applied[action] == 2
        _assert_all_samples(rec, 300)
        if action == "duplicate":
            assert emulator.stats["duplicates"] >= 2      # answered again, not run twice
    finally:
        rig.close()


def test_garbage_bytes_then_commands_work(emulator):  # noqa: F811
    rig = open_rig("emulator", emulator)
    try:
        rig.port.write(bytes([0xA5, 0xFF, 0xFF]) + b"\x00garbage\xa5\x05\x00" + bytes(range(256)))
        rig.arm()
        assert rig.status().armed
    finally:
        rig.close()


def test_out_of_range_and_nan_commands_end_safe(emulator):  # noqa: F811
    rig = open_rig("emulator", emulator)
    try:
        rig.arm()
        rig.write(2.0)
        for bad, why in ((50.0, "outside"), (float("nan"), "not finite"), (float("inf"), "not finite")):
            with pytest.raises(ValueError):
                rig.write(bad)                       # the host refuses first ...
            with pytest.raises(RigError, match=why):  # ... and so does the device, sent raw
                rig._command(P.SET_VOLTAGE, P.pack_setv(bad, -1))
            assert rig.read(fresh=True).u == 0.0
            rig.write(2.0)
        with pytest.raises(RigError, match="bad payload"):
            rig._command(P.ARM, b"\x01\x02")
        with pytest.raises(RigError, match="must be finite"):
            rig._command(P.ARM, P.pack_arm(float("nan"), 5.0, 1.0))
        with pytest.raises(RigError, match="unknown message"):
            rig._command(0x55)
        with pytest.raises(RigError, match="NaN or inf"):
            A = np.array([[np.nan]])
            rig._command(P.LOAD_CONTROLLER, P.pack_controller(A, [[1.0, 1.0]], [[1.0]], [[0.0, 0.0]],
                                                               [0.0, math.pi]))
    finally:
        rig.close()


def test_host_silence_trips_the_watchdog_and_latches(proxy):
    rig = _rig(proxy)
    try:
        rig.arm(watchdog=0.05)
        rig.write(1.5)
        assert rig.read(fresh=True).u == 1.5
        proxy.silence = True
        t0 = time.monotonic()
        while not rig.read().watchdog and time.monotonic() - t0 < 3:
            time.sleep(0.005)
        m = rig.read(fresh=True)
        assert m.watchdog and m.u == 0.0 and not m.armed
        assert "watchdog" in m.fault
        proxy.silence = False
        time.sleep(0.2)
        assert rig.read(fresh=True).watchdog          # latched ...
        with pytest.raises(RigError, match="not armed"):
            rig.write(1.0)
        rig.arm()                                     # ... until re-armed
        assert not rig.status().watchdog
    finally:
        rig.close()


def test_host_silence_mid_run_keeps_the_recording(proxy, tmp_path):
    rig = _rig(proxy)
    try:
        rig.arm(watchdog=0.05)
        got = []

        def silence_once_running(batch):          # the host falls silent mid-run
            got.extend(batch)
            if len(got) > 100:
                proxy.silence = True
        with pytest.warns(RigWarning, match="watchdog"):
            rec = rig.run(Experiment("step", 30.0, 1e-3, amplitude=1.0), tmp_path / "w.csv",
                          callback=silence_once_running)
        r = dataio.load(tmp_path / "w.csv")
        assert not rec.complete and "watchdog" in r.meta["fault"] and r.meta["complete"] == "false"
        assert len(r) == rec.info["device_samples"] and r.u[-1] == 0.0 and r.u[-2] == 1.0
    finally:
        proxy.silence = False
        rig.close()


@pytest.mark.parametrize("threshold", [0.3, 1.0])
def test_silent_device_mid_run_is_declared_lost_after_the_threshold(proxy, emulator, tmp_path,  # noqa: F811
                                                                   threshold):
    """The host's own watchdog: no frame from the device for ``silence`` s (default 1 s) ends the run
    with an e-stop; the samples received so far are on disk in a valid file marked incomplete."""
    rig = _rig(proxy, silence=threshold)
    got, muted = [], {}

    def mute():
        muted["t"] = time.monotonic()
        proxy.mute_device = True

    threading.Timer(0.2, mute).start()
    try:
        with pytest.warns(RigWarning, match="device silent"):
            rec = rig.run(Experiment("step", 30.0, 1e-3, amplitude=1.0), tmp_path / "s.csv",
                          callback=got.extend)
        waited = time.monotonic() - muted["t"]
        assert threshold - 0.05 <= waited < threshold + 1.0              # declared lost on time
        r = dataio.load(tmp_path / "s.csv")
        assert not rec.complete and "device silent" in r.meta["fault"]
        assert len(r) == len(got) > 10
        np.testing.assert_array_equal(r.u, [g.u for g in got])
        deadline = time.monotonic() + 3                                  # the e-stop reached it
        while emulator.device.last_u != 0.0 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert emulator.device.last_u == 0.0
    finally:
        proxy.mute_device = False
        rig.close()


def test_disconnect_mid_run_leaves_a_valid_file(proxy, emulator, tmp_path):  # noqa: F811
    rig = _rig(proxy)
    got = []
    threading.Timer(0.3, proxy.disconnect).start()
    with pytest.warns(RigWarning, match="disconnected"):
        rec = rig.run(Experiment("step", 60.0, 1e-3, amplitude=1.0), tmp_path / "d.csv",
                      callback=got.extend)
    r = dataio.load(tmp_path / "d.csv")
    assert not rec.complete and "disconnected" in r.meta["fault"]
    assert len(r) == len(got) > 10                      # everything received is on disk
    np.testing.assert_array_equal(r.u, [g.u for g in got])
    with pytest.raises(RigError, match="disconnected"):
        rig.arm()
    rig.close()
    deadline = time.monotonic() + 3                     # the device zeroed its output
    while emulator.device is not None and emulator.device.last_u != 0.0 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert emulator.device.last_u == 0.0
    again = connect(emulator.url).open()                 # the device did not reboot: still latched
    try:
        st = again.status()
        assert not st.armed and st.fault == "host disconnected"
        with pytest.raises(RigError, match="latched"):
            again.arm()
        again.reset()
        again.arm()
        assert again.status().armed
    finally:
        again.close()


def test_latency_makes_the_host_loop_refuse(proxy):
    import control as ct
    proxy.latency = 0.06                                 # 60 ms each way
    rig = _rig(proxy, timeout=3.0)
    try:
        K = ct.ss(ct.tf([[[0], [-0.2, 0]]], [[[1], [0.02, 1]]]))
        with pytest.raises(RigError, match="refused: loop delay"):
            rig.host_loop(K, duration=0.5, sample_time=1e-2, pings=10)
    finally:
        rig.close()


def test_host_loop_controller_nan_ends_safe(emulator, tmp_path):  # noqa: F811
    rig = open_rig("emulator", emulator)
    try:
        calls = []

        def f(t, y):
            calls.append(t)
            return float("nan") if len(calls) > 20 else 0.0

        with pytest.warns(RigWarning, match="not finite"):
            rep = rig.host_loop(f, duration=1.0, sample_time=1e-2, max_latency=0.5,
                                path=tmp_path / "h.csv")
        r = dataio.load(tmp_path / "h.csv")
        assert "not finite" in r.meta["fault"] and r.meta["complete"] == "false"
        assert r.u[-1] == 0.0 and 20 <= len(r) < 100
        m = rig.read(fresh=True)
        assert m.u == 0.0 and not m.armed
        assert rep.deadline_misses >= 0 and rep.check.rtt_median < 0.5
    finally:
        rig.close()
