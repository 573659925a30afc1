"""The pieces of calibration checked against independent references: the regressor and the segment
simulator against the course's own model (its equations are derived symbolically in
pendcon_course/symbolic.py), the base-parameter map against its closed form, the differentiator
against a sine's exact derivatives."""
import numpy as np
import pytest

from pendcon_course.calibration import base_from_named, foreign, named_from_base
from pendcon_course.calibration.base import BASE, named_start
from pendcon_course.calibration.differentiate import smooth_derivatives
from pendcon_course.calibration.records import actuator_samples
from pendcon_course.calibration.regressor import COLUMNS, regressor
from pendcon_course.calibration.segment_sim import simulate_segments, substeps_for
from pendcon_course.calibration.shooting import Segments
from pendcon_course.mechanics import rhs
from pendcon_course.parameters import COURSE
from pendcon_course.plant import Plant
from pendcon_course.simulate import Simulator


def _theta_columns(b):
    """Base parameters in the regressor's columns (offsets zero: a1c = a1, a1s = 0, ...)."""
    v = dict(b, a1c=b["a1"], a1s=0.0, a2c=b["a2"], a2s=0.0)
    return np.array([v[c] for c in COLUMNS])


@pytest.mark.parametrize("draw", range(3))
def test_regressor_times_base_parameters_is_the_course_models_torque(draw):
    rig = foreign.draw_rig(("regressor", draw), COURSE, "voltage")
    p = foreign.rig_parameters(rig)
    rng = np.random.default_rng(draw)
    x = rng.uniform([-3, -5, -3, -5], [3, 5, 3, 5], (50, 4))
    u, u2 = rng.uniform(-5, 5, 50), rng.uniform(-0.1, 0.1, 50)
    acc = np.array([rhs(xi, p.k * ui, p, u2=wi) for xi, ui, wi in zip(x, u, u2)])
    Y, known = regressor(x[:, 0], x[:, 1], acc[:, 1], x[:, 2] - x[:, 0], x[:, 3], acc[:, 3], u, u2)
    lhs = Y @ _theta_columns(base_from_named(named_start(p)))
    np.testing.assert_allclose(lhs, known, atol=1e-12 * max(1.0, np.abs(Y).max()))


def test_segment_simulator_agrees_with_the_course_simulator():
    rig = foreign.draw_rig(("segment", 0), COURSE, "voltage")
    p = foreign.rig_parameters(rig).with_(offset_phi=0.0, offset_delta=0.0)
    ts, n = 2.5e-3, 200
    rng = np.random.default_rng(3)
    u = np.repeat(rng.uniform(-8, 8, n // 10), 10)
    u2 = np.repeat(rng.uniform(-0.05, 0.05, n // 10), 10)
    x0 = np.array([0.4, 1.0, 1.1, -2.0])
    ref = Simulator(Plant.nominal(params=p), ts, x0=x0, h=1e-5).run(n, u=u, u2=u2)
    u_sat, _ = actuator_samples(u, ts, p.T_pwm, p.u_max)
    a = np.exp(-ts / p.T_pwm)                # the course's simulator starts its PWM lag at 0
    ue0 = np.zeros(n)
    for k in range(1, n):
        ue0[k] = a * ue0[k - 1] + (1 - a) * u_sat[k - 1]
    seg = Segments(np.array([0]), np.array([n]), np.array([ts]), np.array([p.T_pwm]),
                   np.array([substeps_for(ts)]), np.array([0]), u_sat, ue0, u2, np.zeros((1, n, 2)),
                   np.ones((1, n), bool), x0[None])
    b = base_from_named(named_start(p))
    y = simulate_segments(np.array([b[k] for k in BASE[:11]]), x0[None], seg)[0]
    tol = 0.01 * p.encoder_resolution        # a hundredth of an encoder count after 0.5 s
    np.testing.assert_allclose(y[:, 0], ref.phi, atol=tol)
    np.testing.assert_allclose(y[:, 1], ref.delta, atol=tol)
    assert np.max(np.abs(y[:, 0] - ref.phi)) > 0       # two integrations, not one code path


@pytest.mark.parametrize("draw", range(5))
def test_profile_reproduces_the_base_parameters_and_keeps_starts_masses(draw):
    truth = foreign.draw_rig(("roundtrip", draw), COURSE, "voltage")
    start = named_start(COURSE)
    start.update(gear1=truth["gear1"], gear2=truth["gear2"])
    fitted, reps = named_from_base(start, base_from_named(truth))
    b_t, b_f = base_from_named(truth), base_from_named(fitted)
    for k in BASE:
        assert b_f[k] == pytest.approx(b_t[k], rel=1e-12, abs=1e-15), k
    kept = [k for k in ("m1", "l1", "m2", "l2") if k not in reps.values()]
    assert len(kept) == 2 and all(fitted[k] == start[k] for k in kept)
    assert fitted["L"] == pytest.approx(truth["L"], rel=1e-12)   # L = b g / a2 is identifiable


def test_zero_phase_derivatives_of_a_sine():
    ts = 2.5e-3
    t = np.arange(2000) * ts
    w = 8.0
    y, yd, ydd = smooth_derivatives(np.sin(w * t), ts)
    inner = slice(50, -50)
    np.testing.assert_allclose(yd[inner], w * np.cos(w * t[inner]), atol=2e-3 * w)
    np.testing.assert_allclose(ydd[inner], -w * w * np.sin(w * t[inner]), atol=2e-3 * w * w)
