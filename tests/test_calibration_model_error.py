"""The model error a calibrated profile carries (``model_error``, the diagnosis's tolerance): the
measure against its closed form, the propagation of the parameters' covariance against an exactly
linear case, and the profile round trip (synthesized data only)."""
import numpy as np
import pytest

from pendcon_course import rigs
from pendcon_course.calibration.base import base_from_named, named_start
from pendcon_course.calibration.model_error import _probe_response, uncertainty_model_error
from pendcon_course.identification.selection import relative_model_error
from pendcon_course.parameters import COURSE


def test_relative_model_error_is_the_relative_amplitude_error():
    # y = A sin + white noise sigma, yhat = (1 + eps) A sin: the residual beyond the noise is
    # eps A / sqrt(2), the response above the noise A / sqrt(2), so the measure is eps
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 200.0, 200_000)
    A, sigma, eps = 1.0, 0.01, 0.03
    y = A * np.sin(t) + rng.normal(0.0, sigma, t.size)
    assert relative_model_error(y, (1 + eps) * A * np.sin(t), sigma) == pytest.approx(eps, rel=0.03)
    assert relative_model_error(y, A * np.sin(t), sigma) < 0.003       # only the noise: ~0
    assert relative_model_error(rng.normal(0.0, sigma, 1000), np.zeros(1000), sigma) is None  # no response


def test_offset_uncertainty_propagates_exactly():
    # an encoder offset shifts the phi reading by itself and nothing else: its standard deviation s
    # moves the probe's phi by exactly s, so the relative error is s / std(phi) of the probe
    start = named_start(COURSE)
    base = base_from_named(start)
    s = 2e-4
    names = ["M11", "offset_phi"]
    cov = np.diag([0.0, s ** 2])
    y0 = _probe_response(start)
    assert uncertainty_model_error(start, base, names, cov) == pytest.approx(s / np.std(y0[:, 0]), rel=1e-6)
    assert uncertainty_model_error(start, base, ["input_timing:x"], np.eye(1)) == 0.0


def test_spread_scales_with_the_standard_deviations():
    # first order: the RMS change is linear in the parameters' standard deviations (4x the
    # covariance, twice the error), and a perfect anti-correlation of two parameters with equal
    # sensitivities and spreads (two copies of one offset: phi shifted by o1 + o2) cancels
    start = named_start(COURSE)
    base = base_from_named(start)
    names = ["M11", "a1", "r_psi_c"]
    sd = np.array([0.002 * base["M11"], 0.002 * base["a1"], 0.02 * base["r_psi_c"]])
    cov = np.diag(sd ** 2)
    one = uncertainty_model_error(start, base, names, cov)
    assert one > 0
    assert uncertainty_model_error(start, base, names, 4 * cov) == pytest.approx(2 * one, rel=0.05)
    s = 2e-4
    anti = np.array([[s ** 2, -s ** 2], [-s ** 2, s ** 2]])
    assert uncertainty_model_error(start, base, ["offset_phi", "offset_phi"], anti) == pytest.approx(0.0, abs=1e-9)


def test_profile_carries_model_error_and_refuses_a_bad_one(tmp_path):
    path = tmp_path / "r.toml"
    rigs.save(path, COURSE.with_(model_error=0.037), "lab B")
    assert rigs.load(path).parameters.model_error == pytest.approx(0.037)
    bad = tmp_path / "bad.toml"
    bad.write_text('pendcon-rig = 1\nname = "x"\n[parameters]\nmodel_error = 1.2\n')
    with pytest.raises(rigs.RigError, match="model_error"):
        rigs.load(bad)
