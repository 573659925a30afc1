"""Sect. V: the notch weight (closed form vs evaluation), its generalized plant, the four designs."""
import control as ct
import numpy as np
import pytest

from pendcon_course.evaluation import is_stable
from pendcon_course.oscillatory import (bar_plant, coupling_equations, h2_bar, hinf_bar, hinf_notch,
                                        notch_generalized_plant, notch_peak, notch_weight,
                                        pole_placement_bar, spring_frequency)
from pendcon_course.oscillatory.designs import BAR_WEIGHTS, NOTCH_DEFAULTS, bar_design_plant
from pendcon_course.robust import HinfError
from pendcon_course.robust.genplant import generalized_plant
from pendcon_course.robust.lft import freqresp


@pytest.mark.parametrize("w_s,d_N,w_d", [(12.6, 0.3, 30.0), (5.0, 0.1, 1.0), (40.0, 0.7, 400.0)])
def test_notch_peak_matches_the_closed_form(w_s, d_N, w_d):
    W = notch_weight(w_s, d_N, w_d)
    at_ws = abs(complex(W(1j * w_s)))
    assert at_ws == pytest.approx(notch_peak(w_s, d_N, w_d), rel=1e-9)
    assert at_ws == pytest.approx(w_d / d_N, rel=1e-9)
    # the level away from w_s is w_d; the peak is the maximum over frequency
    assert abs(complex(W(1e-6j))) == pytest.approx(w_d, rel=1e-6)
    assert abs(complex(W(1e6j * w_s))) == pytest.approx(w_d, rel=1e-4)
    w = np.logspace(-2, 2, 4001) * w_s
    mag = np.abs(W(1j * w))
    assert np.max(mag) <= at_ws * (1 + 1e-9)
    assert w[np.argmax(mag)] == pytest.approx(w_s, rel=5e-3)


@pytest.mark.parametrize("args,msg", [((0.0, 0.3, 1.0), "w_s"), ((12.0, 1.0, 1.0), "d_N must be below 1"),
                                      ((12.0, 0.3, float("nan")), "w_d"),
                                      (("x", 0.3, 1.0), "w_s must be a number")])
def test_bad_notch_parameters_are_refused_in_one_line(args, msg):
    with pytest.raises(ValueError, match=msg) as e:
        notch_weight(*args)
    assert "\n" not in str(e.value)


def test_notch_plant_is_the_constant_plant_with_W_d_on_d1():
    G = bar_design_plant()
    Wd = notch_weight(12.6, 0.3, 30.0)
    Pn = notch_generalized_plant(BAR_WEIGHTS, Wd, G)
    P1 = generalized_plant(BAR_WEIGHTS.with_(W_d=1.0), G)
    assert Pn.nstates == P1.nstates + 2
    assert list(Pn.input_labels) == list(P1.input_labels)
    w = np.array([0.3, 12.6, 300.0])
    Fn, F1 = (freqresp(P.A, P.B, P.C, P.D, w) for P in (Pn, P1))
    wd = np.array([complex(Wd(1j * x)) for x in w])
    np.testing.assert_allclose(Fn[:, :, 2], F1[:, :, 2] * wd[:, None], rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(Fn[:, :, [0, 1, 3]], F1[:, :, [0, 1, 3]], rtol=1e-7, atol=1e-12)


def test_unstable_or_mimo_W_d_is_refused():
    G = bar_design_plant()
    with pytest.raises(ValueError, match="stable"):
        notch_generalized_plant(BAR_WEIGHTS, ct.tf([1.0], [1.0, -1.0]), G)
    with pytest.raises(ValueError, match="SISO"):
        notch_generalized_plant(BAR_WEIGHTS, ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)),
                                                   [[1.0, 1.0]]), G)


def test_spring_frequency_and_coupling_coefficients():
    # the course's attachment (parameters.py): c = 33 N/m, m0 = 0.11 kg, L0 = 0.15 m
    assert spring_frequency() == pytest.approx(np.sqrt(33.0 / 0.11))
    c = coupling_equations()
    assert c["m0_L0"] == pytest.approx(0.11 * 0.15)
    assert c["torque_per_z"] == pytest.approx(c["m0_L0"] * c["omega_spring"] ** 2)


@pytest.fixture(scope="module")
def designs():
    return {"pole_placement_bar": pole_placement_bar(), "h2_bar": h2_bar(), "hinf_bar": hinf_bar(),
            "hinf_notch": hinf_notch()}


def test_every_sect5_design_is_stable_on_the_bar_plant(designs):
    for name, d in designs.items():
        assert d.name == name
        assert d.settings["config"] == "bar"
        assert is_stable(d.K, bar_plant()), name


def test_notch_design_records_its_weight_and_verified_gamma(designs):
    d = designs["hinf_notch"]
    assert d.settings["W_d"]["w_s"] == NOTCH_DEFAULTS["w_s"]
    assert d.info["norm_sweep"] <= d.info["gamma"] * (1 + 1e-6)
    assert d.info["gamma_opt"] < d.info["gamma"]


def test_infeasible_notch_gives_a_clear_error():
    # a disturbance weight far beyond what any controller can reject: no controller below gamma_max
    with pytest.raises((HinfError, ValueError)) as e:
        from pendcon_course.oscillatory.designs import NOTCH_WEIGHTS
        from pendcon_course.robust.hinf import hinf_synthesis
        P = notch_generalized_plant(NOTCH_WEIGHTS, notch_weight(12.6, 0.3, 400.0), bar_design_plant())
        hinf_synthesis(P, 2, 1, gamma_max=1.0)
    assert "\n" not in str(e.value)
