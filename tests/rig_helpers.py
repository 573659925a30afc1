"""Shared pieces of the rig tests: a hard per-test time limit, back ends, controllers."""
import contextlib
import signal
import threading

import control as ct
import pytest

from pendcon_course.rig import connect
from pendcon_course.rig.emulator import Emulator


class TestTimeout(Exception):
    pass


@contextlib.contextmanager
def time_limit(seconds):
    """Fail (never hang) when the body takes longer than ``seconds`` (main thread, POSIX)."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "SIGALRM"):
        yield
        return

    def fire(signum, frame):
        raise TestTimeout(f"test exceeded its {seconds} s limit")

    old = signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@pytest.fixture(autouse=True)
def _limit():
    with time_limit(45):
        yield


@pytest.fixture(scope="module")
def emulator():
    emu = Emulator(0, seed=3).start()
    yield emu
    emu.stop()


def open_rig(kind, emulator, **kw):
    if kind == "sim":
        return connect(seed=3, **kw).open()
    rig = connect(emulator.url, timeout=2.0, **kw).open()
    # the emulator stays powered across connections (protocol section 7): a test starts from a
    # cleared device with the pendulum at rest, as the previous test may have left a latch or a swing
    rig.reset()
    rig.place("down-down")
    return rig


def stabilising_controller():
    from tests.conftest import make_state_feedback_controller
    return make_state_feedback_controller(0.5, 0.05)


def diverging_controller():
    """A controller whose state overflows to inf within ~1 s at 1 kHz while its output stays ~0."""
    return ct.ss([[5000.0]], [[1.0, 1.0]], [[1e-300]], [[0.0, 0.0]])


TIMING = ("idle-stream", "watchdog")
"""Checks that measure real time: on this shared machine a load spike can starve the in-process
emulator (it computes the reference rig's simulation every period), so a failed one is run once
more on its own; it must pass then."""


def settled(report, url):
    """``report`` with every failed timing check replaced by one more run of it."""
    for i, r in enumerate(report.results):
        if r.status == "fail" and r.name in TIMING:
            from pendcon_course.rig.conformance import run
            report.results[i] = run(url, only=[r.name]).results[0]
    return report
