"""Exercise 07b (the spring mode from a run): solution, student version, wrong units and definitions."""
import numpy as np
import pytest

from tests.exercise_helpers import assert_solution_passes, assert_student_version_not_yet
from pendcon_course.exercises.ex07_spring_mode import check_spring_mode, runs

NB = "ex07_spring_mode.ipynb"


@pytest.mark.parametrize("sid", ["alice", "bob"])
def test_solution_passes(sid):
    assert_solution_passes(NB, sid)


def test_student_version_says_not_yet():
    assert_student_version_not_yet(NB)


def test_runs_include_a_growing_and_decaying_spring():
    modes = {name: mode for name, _, mode in runs("alice")}
    assert modes["h2_bar"].damping < 0 < modes["pole_placement_bar"].damping
    assert modes["hinf_notch"].damping > 0


def _lockin_mode(t, z):
    """An independent estimate: the frequency from the zero-padded FFT peak, the decay from two
    half-run lock-ins at that frequency."""
    t, z = np.asarray(t), np.asarray(z)
    m = t >= 1.0
    tt, zz = t[m], z[m] - np.mean(z[m])
    n = 2 ** 19                                   # resolution 2 pi / (n dt) = 0.012 rad/s at 1 ms
    spec = np.abs(np.fft.rfft(zz, n))
    wd = 2 * np.pi * np.fft.rfftfreq(n, tt[1] - tt[0])[np.argmax(spec)]
    half = tt.size // 2
    a1 = np.abs(np.exp(-1j * wd * tt[:half]) @ zz[:half]) / half
    a2 = np.abs(np.exp(-1j * wd * tt[half:]) @ zz[half:]) / (tt.size - half)
    sigma = np.log(a2 / a1) / (tt[half + (tt.size - half) // 2] - tt[half // 2])
    return wd, -sigma / np.hypot(sigma, wd)


def test_an_independent_estimate_passes():
    assert check_spring_mode(_lockin_mode, "alice")


def test_hertz_are_named():
    fb = check_spring_mode(lambda t, z: (_lockin_mode(t, z)[0] / (2 * np.pi), _lockin_mode(t, z)[1]), "alice")
    assert not fb and "Hz" in str(fb)


def test_a_flipped_sign_is_named():
    fb = check_spring_mode(lambda t, z: (_lockin_mode(t, z)[0], -_lockin_mode(t, z)[1]), "alice")
    assert not fb and "wrong sign" in str(fb)


def test_the_decay_rate_is_not_the_damping_ratio():
    def sigma(t, z):
        w, zeta = _lockin_mode(t, z)
        return w, -zeta * w / np.sqrt(1 - zeta ** 2)
    fb = check_spring_mode(sigma, "alice")
    assert not fb and "decay rate" in str(fb)


def test_the_period_is_named():
    fb = check_spring_mode(lambda t, z: (2 * np.pi / _lockin_mode(t, z)[0], _lockin_mode(t, z)[1]), "alice")
    assert not fb and "period" in str(fb)
