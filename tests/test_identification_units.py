"""The pieces of the diagnosis, each against something independent of it: hand-computed fits,
synthetic signals with known amplitude and phase, the analytic E(j omega) of an extension, white and
coloured noise of known statistics."""
import numpy as np
import pytest

from pendcon_course.actuator import Resonance
from pendcon_course.identification import selection as sel
from pendcon_course.identification.candidates import CANDIDATES, extension_response, initial_guess
from pendcon_course.identification.comparison import nrmse_fit, record_fit
from pendcon_course.identification.frequency import lockin, lockin_ratio, welch_ratio
from pendcon_course.identification.residuals import autocorrelation_test, cross_correlation_test
from pendcon_course.plant import Plant
from pendcon_course.simulate import simulate


def test_nrmse_fit_by_hand():
    y = np.array([2.0, 0.0, 2.0, 0.0])           # mean 1, |y - mean| = 2
    assert nrmse_fit(y, y) == pytest.approx(100.0)
    assert nrmse_fit(y, np.ones(4)) == pytest.approx(0.0)
    assert nrmse_fit(y, y + np.array([0.5, -0.5, 0.5, -0.5])) == pytest.approx(50.0)  # |e| = 1
    assert nrmse_fit(y, -y) == pytest.approx(100 * (1 - np.linalg.norm(2 * y) / 2))
    assert nrmse_fit(np.ones(5), np.zeros(5)) is None  # constant data: the fit is undefined


def test_record_fit_means_the_channels():
    class R:  # the two columns the comparison reads
        phi = np.array([2.0, 0.0, 2.0, 0.0])
        delta = np.array([0.0, 1.0, 0.0, 1.0])
    ys = np.column_stack([R.phi, np.full(4, 0.5)])
    f = record_fit(R, ys)
    assert f["phi"] == pytest.approx(100.0) and f["delta"] == pytest.approx(0.0)
    assert f["mean"] == pytest.approx(50.0)


def test_lockin_recovers_amplitude_and_phase():
    rng = np.random.default_rng(0)
    t = np.arange(4000) * 5e-5
    w, sigma = 2470.0, 0.2
    y = 3.0 * np.cos(w * t + 0.4) + 0.5 + 0.1 * t + rng.normal(0, sigma, t.size)
    A, std = lockin(t, y, w)
    expected_std = sigma * np.sqrt(2.0 / t.size)   # LS theory for white noise
    assert std == pytest.approx(expected_std, rel=0.1)
    assert abs(A - 3.0 * np.exp(0.4j)) < 5 * expected_std


def test_like_with_like_ratio_is_the_extension():
    # noise-free: the lock-in ratio of the extended to the nominal simulation of the same sampled
    # sine is the analytic H(j omega) (the zero-order hold cancels; no false peaks). Friction off:
    # at 1500 rad/s the nominal drive torque is only ~0.2 N m, and 0.01 N m of Coulomb friction
    # is a 5 % nonlinearity that the ratio of two linear responses does not have.
    res = Resonance(2600.0, 0.04, 190.0)
    p = {"omega": 2600.0, "damping": 0.04, "k": 190.0}
    for w in (1500.0, 2470.0, 4000.0):
        t = np.arange(6000) * 5e-5
        u = 5.0 * np.sin(w * t)
        y0 = simulate(Plant.nominal().with_(friction=False), u=u, sample_time=5e-5)
        y1 = simulate(Plant.extended(resonance=res).with_(friction=False), u=u, sample_time=5e-5)
        a = 3000  # steady state
        yn = np.column_stack([y0.phi, y0.delta])[a:]
        ye = np.column_stack([y1.phi, y1.delta])[a:]
        r = lockin_ratio(t[a:], ye, yn, w).ratio
        h = extension_response("resonance", p, w)
        assert abs(r / h - 1) < 0.01, (w, r, h)


def test_welch_ratio_of_a_scaled_copy():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(8192, 2))
    w, R, coh, var = welch_ratio(2.0 * x + 0.01 * rng.normal(size=x.shape), x, 1e-4, nperseg=256)
    assert np.allclose(R[1:], 2.0, rtol=0.01)
    assert np.all(coh[1:] > 0.99)


def test_autocorrelation_test_white_and_coloured():
    rng = np.random.default_rng(2)
    e = rng.normal(size=5000)
    assert autocorrelation_test(e).passed
    ar = np.zeros_like(e)
    for i in range(1, e.size):
        ar[i] = 0.5 * ar[i - 1] + e[i]
    t = autocorrelation_test(ar)
    assert not t.passed and t.values[0] == pytest.approx(0.5, abs=0.05)
    assert t.bound == pytest.approx(2.5758 / np.sqrt(5000), rel=1e-3)


def test_cross_correlation_bound_accounts_for_coloured_signals():
    rng = np.random.default_rng(3)
    n = 4000
    u = np.sin(2 * np.pi * np.arange(n) / 400.0)          # a slow sine: strongly autocorrelated
    e = np.zeros(n)
    v = rng.normal(size=n)
    for i in range(1, n):
        e[i] = 0.95 * e[i - 1] + v[i]                       # coloured, but independent of u
    t = cross_correlation_test(e, u)
    assert t.bound > 3 * 2.5758 / np.sqrt(n)                # the naive bound is far too tight here
    assert t.passed
    ur = rng.normal(size=n)                                  # a broadband input ...
    y = np.roll(ur, 5) * 0.5 + rng.normal(size=n)            # ... that the residual still contains
    t = cross_correlation_test(y, ur)
    assert not t.passed and t.lags[np.argmax(np.abs(t.values))] == 5


def test_noise_sigma_on_a_signal():
    rng = np.random.default_rng(4)
    t = np.arange(5000) * 1e-3
    y = np.sin(7 * t) + rng.normal(0, 0.01, t.size)
    assert sel.noise_sigma(y) == pytest.approx(0.01, rel=0.1)


def test_initial_guess_finds_a_resonance_from_exact_ratios():
    p = {"omega": 3300.0, "damping": 0.05, "k": 80.0}
    w = np.array([300, 1500, 2000, 2470, 3000, 4000.0])
    pts = [(wi, extension_response("resonance", p, wi), 1.0) for wi in w]
    g = initial_guess(CANDIDATES[0], pts, Plant.nominal())
    assert g["omega"] == pytest.approx(3300, rel=0.02)
    assert g["k"] == pytest.approx(80, rel=0.3)


def test_decide_rules():
    def s(m, z=100.0, aic=0.0):
        return sel.Score(misfit=m, z=z, aic=aic, n_params=1, per_record=[m])
    nominal = s(50.0, aic=1e6)
    assert sel.decide(s(2.0, aic=1e6), {"gain": s(1.0)})[0] == "none"
    assert sel.decide(nominal, {"gain": s(2.0), "delay": s(40.0)})[0] == "gain"
    assert sel.decide(nominal, {"gain": s(30.0)})[0] == "unexplained"        # leaves far above noise
    assert sel.decide(nominal, {"gain": s(2.0, z=1.0)})[0] == "unexplained"  # not significant
    cause, ranking, ties = sel.decide(nominal, {"delay": s(2.0), "actuator_lag": s(2.1)})
    assert cause == "delay" and ties == ["actuator_lag"] and ranking == ["delay", "actuator_lag"]
