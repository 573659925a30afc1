"""The one evaluation of every controller: closed loop, Nyquist criterion, roll-off, facts."""
import json

import control as ct
import numpy as np
import pytest

from pendcon_course.designs import h2, pole_placement
from pendcon_course.evaluation import (closed_loop, closed_loop_poles, controller_facts,
                                       evaluation_plants, is_stable, nyquist_distance,
                                       sensitivity_peak, settling_time, spring_poles,
                                       stability_margins, ti_rolloff)
from pendcon_course.parameters import NOMINAL


def test_closed_loop_poles_match_python_control_feedback():
    K = h2().K
    G = evaluation_plants()["extended"].linear("up-up")
    ref = ct.feedback(ct.ss(G.A, G.B, G.C, G.D), ct.ss(K.A, K.B, K.C, K.D), sign=+1).poles()
    ours = closed_loop_poles(K, G)
    assert ours.size == ref.size
    for p in ref:
        assert np.min(np.abs(ours - p)) < 1e-6 * max(1.0, abs(p))


def test_closed_loop_input_to_u_is_the_input_sensitivity():
    # u = K y + d: d -> u is S_i = 1 / (1 + L_i), L_i = -K G
    K = pole_placement().K
    G = evaluation_plants()["nominal"].linear("up-up")
    cl = closed_loop(K, G)
    for w in (0.5, 5.0, 50.0):
        s = 1j * w
        L = -(K(s) @ G(s))[0, 0]
        assert cl(s)[2, 0] == pytest.approx(1.0 / (1.0 + L), rel=1e-8)


@pytest.mark.parametrize("make", [lambda: pole_placement().K, lambda: h2().K])
def test_nyquist_distance_is_one_over_the_sensitivity_peak(make):
    K = make()
    for plant in ("nominal", "extended"):
        G = evaluation_plants()[plant]
        if not is_stable(K, G):
            continue
        d, _ = nyquist_distance(K, G, omega=np.logspace(-2, 5, 3000))
        assert d == pytest.approx(1.0 / sensitivity_peak(K, G), rel=2e-3)


def test_margins_report_the_same_distance():
    K, G = pole_placement().K, evaluation_plants()["nominal"]
    m = stability_margins(K, G)
    assert m["nyquist_distance"] == pytest.approx(nyquist_distance(K, G)[0])
    assert 0 < m["nyquist_distance"] < 1.0          # lambda = 0.5: the curve comes close to -1
    assert np.isfinite(m["phase_margin_deg"]) and m["omega_gain_crossover"] > 0


def test_rolloff_of_a_known_loop():
    # static K times a plant with 3 poles at 10 rad/s rolls off with -60 dB/decade above them
    G = ct.ss(ct.tf([[[1000.0]], [[1000.0]]], [[[1, 30, 300, 1000]], [[1, 30, 300, 1000]]]))
    K = ct.ss([], [], [], [[0.1, -0.2]])
    assert ti_rolloff(K, G, band=(1e3, 1e4)) == pytest.approx(-60.0, abs=0.5)


def test_settling_time_definition():
    t = np.arange(0, 10, 0.01)
    e = 0.5 * np.exp(-t)                      # crosses 0.05 rad at t = ln 10
    assert settling_time(t, e) == pytest.approx(np.log(10.0), abs=0.02)
    assert settling_time(t, 0.2 * np.sin(t)) is None
    assert settling_time(t, np.zeros_like(t)) == 0.0


def test_spring_poles_are_near_the_spring_frequency():
    plants = evaluation_plants("bar")
    K = pole_placement(config="bar").K
    sp = spring_poles(K, plants["spring"], evaluation_plants("bar")["extended"])
    assert sp.size == 2
    w_s = np.sqrt(NOMINAL.c / NOMINAL.m0)
    assert np.abs(sp[0]) == pytest.approx(w_s, rel=0.25)


def test_controller_facts_are_complete_and_json():
    f = controller_facts(h2().K)
    assert set(f["stable"]) == {"nominal", "extended", "allpass", "spring"}
    dist = f["disturbance"]
    assert set(dist) >= {"survives", "peak_phi", "settling_time", "peak_u"}
    assert dist["survives"] and 0 < dist["peak_phi"] < 1 and dist["settling_time"] > 0
    assert f["ti_rolloff_db_per_decade"] == pytest.approx(-60, abs=2)
    json.dumps(f)   # must be JSON-able as is


def test_pole_placement_falls_under_the_6V_disturbance():
    f = controller_facts(pole_placement().K)
    assert f["stable"]["extended"] and not f["disturbance"]["survives"]
    assert f["disturbance"]["settling_time"] is None and f["disturbance"]["fell_at"] > 0


@pytest.mark.parametrize("bad, match", [(ct.ss([], [], [], [[1.0]]), "inputs"),
                                        ("not a controller", "StateSpace")])
def test_bad_controller_is_refused(bad, match):
    with pytest.raises(ValueError, match=match):
        controller_facts(bad)


def test_bad_plant_and_config_are_refused():
    with pytest.raises(ValueError, match="plant"):
        closed_loop_poles(h2().K, "extended")
    with pytest.raises(ValueError, match="config"):
        evaluation_plants("spring")
