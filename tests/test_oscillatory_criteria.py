"""Sect. V criteria: the spring mode by two methods, the paper's outcomes, clear errors."""
import numpy as np
import pytest

from pendcon_course.oscillatory import (criteria, decay_rate, deflection_run, h2_bar, hinf_notch,
                                        oscillation_amplitude, pendulum_pole_shift, pole_placement_bar,
                                        spring_mode)
from pendcon_course.oscillatory.criteria import mode_shape_ratio, spring_transmission
from pendcon_course.parameters import NOMINAL


@pytest.fixture(scope="module")
def Ks():
    return {"pole_placement_bar": pole_placement_bar().K, "h2_bar": h2_bar().K, "hinf_notch": hinf_notch().K}


def test_lockin_recovers_amplitude_and_frequency_of_a_sinusoid():
    t = np.arange(0, 5, 1e-3)
    x = 0.3 + 0.02 * np.sin(12.3 * t + 0.4) + 0.05 * np.sin(4.0 * t)
    a, w = oscillation_amplitude(t, x, 12.6, (0.5, 4.5))
    assert a == pytest.approx(0.02, rel=0.02)
    assert w == pytest.approx(12.3, rel=0.01)


@pytest.mark.parametrize("name", ["pole_placement_bar", "h2_bar", "hinf_notch"])
def test_spring_mode_linear_vs_nonlinear_decay(Ks, name):
    """The decay rate of the spring oscillation in a nonlinear run (friction off, 2 mm deflection,
    limits on; small enough that H2's growing mode stays in the linear range for 8 s) equals Re of
    the linear spring pole; frequency and phi/z mode shape agree too."""
    K = Ks[name]
    m = spring_mode(K)
    run = deflection_run(K, z0=0.002, friction=False, t_final=8.0)
    assert not run.aborted
    sigma = decay_rate(run.t, run.z, m.frequency, window=1.0)
    assert sigma == pytest.approx(m.decay, abs=0.03)
    ratio, w = spring_transmission(run, m.frequency, (0.5, 3.5))
    assert w == pytest.approx(m.frequency, rel=0.01)
    assert ratio == pytest.approx(mode_shape_ratio(m.pole), rel=0.05)


def test_papers_sign_of_the_spring_damping(Ks):
    assert spring_mode(Ks["pole_placement_bar"]).damping > 0       # criterion 2 holds
    assert spring_mode(Ks["h2_bar"]).damping < 0                   # Fig. 5.2: negative damping
    assert 0 < spring_mode(Ks["hinf_notch"]).damping < 0.3         # small positive


def test_mode_shape_closed_form():
    w0 = np.sqrt(NOMINAL.c / NOMINAL.m0)
    assert mode_shape_ratio(1j * w0) == pytest.approx(0.0, abs=1e-9)
    s = -0.5 + 10j
    assert mode_shape_ratio(s) == pytest.approx(abs(w0 ** 2 + s ** 2) / (NOMINAL.L0 * abs(s) ** 2))


def test_h2_falls_from_the_end_stop_and_grows_from_a_hand_deflection(Ks):
    c = criteria(Ks["h2_bar"], t_final=14.0)
    assert c["falls"] and c["criterion_2"] is False and c["criterion_3"] == "not fulfilled"
    # released from 2 cm (Fig. 5.2) the oscillation grows past the end stop until the pendulum falls,
    # 11 s after the deflection in the paper
    from pendcon_course.oscillatory.figures import FIG_5_2_DEFLECTION
    run = deflection_run(Ks["h2_bar"], z0=FIG_5_2_DEFLECTION, t_final=14.0)
    assert run.aborted and 5.0 < run.t[-1] < 14.0
    assert np.max(np.abs(run.z)) > NOMINAL.z_max


def test_pole_placement_misses_criterion_3_the_notch_meets_it(Ks):
    """The paper: pole placement fulfils 1 and 2, not 3; the notch design rejects the spring almost
    completely. Pole placement's slow loop (poles below 6 rad/s) leaves the pendulum free at the
    spring's 17 rad/s, so the spring's torque turns phi by about z_max m0 L0 / J1 (the pendulum's
    share of the two-mass oscillation when the controller does not react; closed form, within 15 %:
    the upper link and the loop's residual gain are left out of it)."""
    cn, cp = criteria(Ks["hinf_notch"]), criteria(Ks["pole_placement_bar"])
    assert cp["criterion_1"] and cp["criterion_2"] and cp["criterion_3"] == "partially"
    assert cn["criterion_2"] and cn["criterion_3"] == "fulfilled"
    free = NOMINAL.z_max * NOMINAL.m0 * NOMINAL.L0 / NOMINAL.J1("bar")
    assert cp["phi_spring_amplitude"] == pytest.approx(free, rel=0.15)
    assert cn["phi_spring_amplitude"] < 0.5 * cp["phi_spring_amplitude"]
    assert cn["phi_spring_amplitude_linear"] < cp["phi_spring_amplitude_linear"]
    for c in (cn, cp):
        assert not c["falls"] and c["z_peak"] <= NOMINAL.z_max * 1.001


def test_clear_errors(Ks):
    with pytest.raises(ValueError, match="within the end stops"):
        deflection_run(Ks["hinf_notch"], z0=2 * NOMINAL.z_max)
    with pytest.raises(ValueError, match="fewer than 16 samples"):
        oscillation_amplitude(np.arange(10) * 1e-3, np.zeros(10), 12.0)
    with pytest.raises(ValueError, match="K must"):
        spring_mode("not a controller")
    with pytest.raises(ValueError, match="no closed-loop pole below"):
        pendulum_pole_shift(Ks["hinf_notch"], band=1e-9)
