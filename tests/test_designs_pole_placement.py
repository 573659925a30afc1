"""Pole placement (Sect. III): placed poles, the paper's controller form, Nyquist, bad input."""
import numpy as np
import pytest

from pendcon_course.designs import pole_placement, requested_poles
from pendcon_course.designs._common import augmented_plant
from pendcon_course.designs.pole_placement import ackermann
from pendcon_course.evaluation import closed_loop_poles, nyquist_distance
from pendcon_course.linearize import pole_zero_structure, up_up


@pytest.mark.parametrize("lam", [0.5, 1.0, 1.5])
def test_state_feedback_places_the_requested_poles(lam):
    # independent check: the characteristic polynomial of A + B F equals prod (s - p_i)
    A, B, _ = augmented_plant()
    d = pole_placement(lam, 0.05)
    F = d.info["F"]
    want = requested_poles(lam)
    assert np.allclose(np.poly(A + B @ F[None, :]), np.poly(want), rtol=1e-8, atol=1e-8)
    pz = pole_zero_structure()
    assert want[0] == pytest.approx(-lam * pz.omega_1)
    assert want[2] == pytest.approx(-lam * pz.omega_2)
    assert want[4] == pytest.approx(-min(pz.omega_1, pz.omega_2))


def test_lambda_one_is_a_triple_pole_and_is_placed():
    p = requested_poles(1.0)
    assert np.sum(np.isclose(p, p[0])) == 3
    A, B, _ = augmented_plant()
    F = ackermann(A, B, p)
    ev = np.linalg.eigvals(A + B @ F[None, :])
    # a triple root is only accurate to ~eps^(1/3)
    assert np.max(np.abs(np.sort(ev.real) - np.sort(p))) < 1e-3 * np.max(np.abs(p))


def test_output_feedback_with_small_gamma_approaches_the_placed_poles():
    # the differentiators are exact as gamma -> 0: the 5 slow closed-loop poles on the design plant
    # tend to the requested ones, the 2 filter poles go to -1/T_0
    d = pole_placement(0.5, 1e-4)
    ev = closed_loop_poles(d.K, up_up())
    slow = np.sort_complex(ev[np.abs(ev) < 1e3])
    assert slow.size == 5
    # double roots move with the square root of a perturbation: compare the polynomials instead
    assert np.allclose(np.real(np.poly(slow)), np.poly(requested_poles(0.5)), rtol=2e-3)


def test_controller_is_the_papers_formula():
    d = pole_placement(0.5, 0.05)
    g = d.info
    for w in (0.3, 7.0, 150.0):
        s = 1j * w
        K = d.K(s)
        kd = g["k1"] * (1 + g["T_D1"] * s) / (1 + 0.05 * g["T_D1"] * s)
        kp = g["k2"] * (1 + g["T_D2"] * s) / (1 + 0.05 * g["T_D2"] * s) - g["k3"] / s
        assert K[0, 0] == pytest.approx(kd, rel=1e-9)
        assert K[0, 1] == pytest.approx(kp, rel=1e-9)
    assert d.K.input_labels == ["delta", "phi"] and d.K.output_labels == ["u"]
    assert d.settings == {"lambda": 0.5, "gamma": 0.05, "config": "double"}


def test_nyquist_curve_avoids_the_unit_circle_for_lambda_at_least_one():
    # paper: for lambda >= 1 and T_0 = 0 the curve avoids the circle of radius 1 around -1; for
    # lambda < 1 it comes closer to -1 (state feedback realised exactly: gamma -> 0, design plant)
    G = up_up()
    dist = {lam: nyquist_distance(pole_placement(lam, 1e-5).K, G)[0] for lam in (0.5, 1.0, 1.5)}
    assert dist[1.0] > 0.99 and dist[1.5] > 0.99
    assert dist[0.5] < 0.5


def test_bar_configuration_places_the_bar_plants_poles():
    d = pole_placement(0.5, 0.05, config="bar")
    A, B, _ = augmented_plant("bar")
    assert np.allclose(np.poly(A + B @ d.info["F"][None, :]), np.poly(requested_poles(0.5, "bar")),
                       rtol=1e-8, atol=1e-8)
    assert d.settings["config"] == "bar"


@pytest.mark.parametrize("kw, match", [({"lam": -1.0}, "lambda"), ({"lam": float("nan")}, "lambda"),
                                       ({"gamma": 1.5}, "gamma"), ({"gamma": 0.0}, "gamma"),
                                       ({"config": "spring"}, "spring"), ({"config": "triple"}, "config"),
                                       ({"lam": "fast"}, "lambda")])
def test_bad_input_is_one_clear_line(kw, match):
    with pytest.raises(ValueError, match=match) as exc:
        pole_placement(**kw)
    assert "\n" not in str(exc.value)


def test_slower_differentiators_give_a_less_damped_pair():
    # paper: larger T_0 -> a complex pole pair with a possibly small damping
    damp = []
    for gamma in (0.01, 0.05, 0.1, 0.2, 0.4):
        ev = closed_loop_poles(pole_placement(0.5, gamma).K, up_up())
        c = ev[np.abs(ev.imag) > 1e-6]
        damp.append(float(np.min(-c.real / np.abs(c))))
    assert all(a > b for a, b in zip(damp, damp[1:]))
    assert damp[0] > 0.8 and damp[-1] < 0.05
