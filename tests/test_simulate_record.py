"""simulate_record, the measured start, u2, torque-input rigs and encoder offsets in the simulator.

References are independent of the compiled kernel: ``reference_simulate`` integrates the sympy-derived
equations with solve_ivp; the start-state estimator is checked on exact polynomials and, on a simulated
moving record, against the bound least-squares theory gives for its noise and bias.
"""
import numpy as np
import pytest

from pendcon_course import dataio
from pendcon_course.cli import main
from pendcon_course.parameters import NOMINAL
from pendcon_course.plant import Plant
from pendcon_course.reference import reference_simulate
from pendcon_course.simulate import (START_MIN_SAMPLES, START_WINDOW, simulate, simulate_record,
                                     start_state)
from tests.model_draws import random_rig


def _record(t, u, phi, delta, ts, start="measured", equilibrium="down-down", **extra):
    meta = {"experiment": "free", "equilibrium": equilibrium, "sample_time": ts}
    if start is not None:
        meta["start"] = start
    return dataio.Record(meta, {"t": t, "u": u, "phi": phi, "delta": delta, **extra})


def _slope_weights(t):
    """Weights w with slope-at-t[0] = w . y of the quadratic least-squares fit (normal equations)."""
    tau = t - t[0]
    V = np.vander(tau, 3, increasing=True)
    return np.linalg.solve(V.T @ V, V.T)[1]


def test_measured_start_is_exact_on_quadratics_and_uses_20_ms():
    for ts in (2.5e-3, 1e-3, 5e-5, 1e-2):
        n = 400
        t = np.arange(n) * ts
        phi = 0.3 + 1.7 * t - 4.0 * t ** 2
        psi = -1.0 - 0.6 * t + 9.0 * t ** 2
        p = NOMINAL.with_(offset_phi=0.01, offset_delta=-0.02)
        rec = _record(t, np.zeros(n), phi + p.offset_phi, psi - phi + p.offset_delta, ts)
        x = start_state(rec, p)
        np.testing.assert_allclose(x, [0.3, 1.7, -1.0, -0.6], rtol=1e-9, atol=1e-9)
        # the window: samples beyond 20 ms (or beyond the 5th sample) do not count
        m = max(START_MIN_SAMPLES, int(np.floor(START_WINDOW / ts + 1e-9)) + 1)
        phi2 = phi.copy()
        phi2[m:] += 1.0
        rec2 = _record(t, np.zeros(n), phi2 + p.offset_phi, psi - phi2 + p.offset_delta, ts)
        np.testing.assert_allclose(start_state(rec2, p)[:2], [0.3, 1.7], rtol=1e-9, atol=1e-9)
    # at rest (the default): the equilibrium, whatever the samples say
    rec = _record(t, np.zeros(n), phi, psi - phi, ts, start=None, equilibrium="up-up")
    np.testing.assert_array_equal(start_state(rec), [np.pi, 0.0, np.pi, 0.0])
    # one sample: angles, zero rates
    one = _record(t[:1], np.zeros(1), phi[:1], (psi - phi)[:1], ts)
    np.testing.assert_allclose(start_state(one), [0.3, 0.0, -1.0, 0.0])
    # with the spring: z and z_dot from the z column the same way (rest without one)
    z = 0.004 - 0.03 * t + 0.5 * t ** 2
    spr = _record(t, np.zeros(n), phi, psi - phi, ts, z=z)
    np.testing.assert_allclose(start_state(spr, config="spring"), [0.3, 1.7, -1.0, -0.6, 0.004, -0.03],
                               rtol=1e-9, atol=1e-9)
    no_z = _record(t, np.zeros(n), phi, psi - phi, ts)
    np.testing.assert_array_equal(start_state(no_z, config="spring")[4:], [0.0, 0.0])


def test_measured_start_of_a_quantised_swing_within_least_squares_bounds():
    """A random rig released moving, logged at 400 Hz with whole encoder counts and offsets: the
    estimated rates are within 4 sigma of quantisation noise plus the fit's bias bound (the cubic
    remainder: |bias| <= sum |w_i| tau_i^3 / 6 * max |y'''|)."""
    rng = np.random.default_rng(21)
    for _ in range(5):
        p = random_rig(rng)
        plant = Plant.nominal(params=p)
        ts = 2.5e-3
        x0 = np.array([rng.uniform(-1, 1), rng.uniform(-4, 4), rng.uniform(-1, 1), rng.uniform(-6, 6)])
        n = 400
        r = simulate(plant, u=np.zeros(n), sample_time=ts, x0=x0, quantize=True)
        rec = _record(r.t, np.zeros(n), r.phi_meas, r.delta_meas, ts)
        est = start_state(rec, p)
        fine = simulate(plant, u=np.zeros(801), sample_time=2.5e-5, x0=x0)   # 20 ms, finely
        m = int(np.floor(START_WINDOW / ts + 1e-9)) + 1
        w = _slope_weights(r.t[:m])
        sigma = p.encoder_resolution / np.sqrt(12)
        for col, true_rate, est_rate in ((0, x0[1], est[1]), (2, x0[3], est[3])):
            y3 = np.max(np.abs(np.gradient(np.gradient(fine.x[:, col + 1], 2.5e-5), 2.5e-5)))
            bias = np.sum(np.abs(w) * (r.t[:m] - r.t[0]) ** 3) / 6 * y3
            noise = 4 * sigma * np.sqrt(np.sum(w ** 2)) * (np.sqrt(2) if col == 2 else 1.0)
            assert abs(est_rate - true_rate) <= bias + noise, (col, est_rate, true_rate, bias, noise)
        # angles: the first sample minus the offsets, within half a count (psi: two readings)
        assert abs(est[0] - x0[0]) <= p.encoder_resolution / 2 + 1e-12
        assert abs(est[2] - x0[2]) <= p.encoder_resolution + 1e-12


def test_simulate_record_replays_a_moving_record_with_u2_and_offsets():
    """Synthesise a record (random rig with rotors, torque input, u and u2 steps, offsets) with the
    independent reference; simulate_record from the true start reproduces it; from the estimated start
    the replay stays within what the start error explains over 0.3 s."""
    rng = np.random.default_rng(8)
    p = random_rig(rng, input="torque")
    plant = Plant.nominal(params=p)
    assert plant.actuator.T_pwm == 0.0 and p.k == 1.0
    ts, n = 1e-3, 300
    u = np.repeat(rng.uniform(-0.15, 0.15, 15), 20)    # [N m] at D1
    u2 = np.repeat(rng.uniform(-0.03, 0.03, 15), 20)   # [N m] at D2
    x0 = np.array([0.4, -2.0, 0.9, 3.0])
    ref = reference_simulate(plant, np.arange(n) * ts, u=u, u2=u2, sample_time=ts, x0=x0,
                             method="DOP853")
    rec = _record(np.arange(n) * ts, u, ref[:, 0] + p.offset_phi,
                  ref[:, 2] - ref[:, 0] + p.offset_delta, ts, u2=u2)
    r = simulate_record(plant, rec, x0=x0)
    res = p.encoder_resolution
    assert np.max(np.abs(r.phi_meas - rec.phi)) <= res / 10
    assert np.max(np.abs(r.delta_meas - rec.delta)) <= res / 10
    np.testing.assert_allclose(r.phi_meas - r.phi, p.offset_phi, atol=1e-15)
    np.testing.assert_allclose(r.delta_meas - r.delta, p.offset_delta, atol=1e-15)
    np.testing.assert_array_equal(r.u2, u2)
    # without u2 the replay is clearly worse: the column is used
    no_u2 = simulate(plant, u=u, sample_time=ts, x0=x0)
    assert np.max(np.abs(no_u2.phi - ref[:, 0])) > 10 * res
    # from the estimated start: the error is what the start error makes of it (linear sensitivity
    # by finite differences of the replay, doubled for the nonlinearity over 0.3 s)
    est = simulate_record(plant, rec)
    dx0 = start_state(rec, p) - x0
    sens = np.zeros(n)
    for j in range(4):
        e = np.zeros(4)
        e[j] = 1e-6
        d = (simulate_record(plant, rec, x0=x0 + e).phi - simulate_record(plant, rec, x0=x0 - e).phi) / 2e-6
        sens += np.abs(d * dx0[j])
    assert np.all(np.abs(est.phi - ref[:, 0]) <= 2 * sens + res / 10)


@pytest.mark.parametrize("config", ["double", "spring"])
def test_rotors_and_u2_match_the_sympy_reference(config):
    rng = np.random.default_rng(3 if config == "double" else 4)
    p = random_rig(rng, input="voltage")
    plant = Plant.nominal(config=config, params=p)
    u = np.repeat(rng.uniform(-3, 3, 10), 20)
    u2 = np.repeat(rng.uniform(-0.05, 0.05, 10), 20)
    r = simulate(plant, u=u, u2=u2, sample_time=1e-3)
    ref = reference_simulate(plant, r.t, u=u, u2=u2, sample_time=1e-3, equilibrium="down-down",
                             method="DOP853")
    res = p.encoder_resolution
    assert np.max(np.abs(r.phi - ref[:, 0])) <= res / 10
    assert np.max(np.abs(r.delta - (ref[:, 2] - ref[:, 0]))) <= res / 10


def test_unlimited_torque_rig():
    p = NOMINAL.with_(input="torque", u_max=None)
    plant = Plant.nominal(params=p)
    assert plant.actuator.u_max is None and plant.linear().nstates == 4
    r = simulate(plant, u=np.full(50, 50.0), sample_time=1e-3)
    assert np.all(r.u_sat == 50.0) and np.all(r.u_eff == 50.0)
    # the current is the torque over the torque constant (50 N m / c_a), not k_i times a torque
    np.testing.assert_allclose(r.i, 50.0 / p.c_a, rtol=1e-12)
    inf = Plant.nominal(params=p.with_(u_max=float("inf")))
    assert inf.actuator.u_max is None


def test_current_is_torque_over_torque_constant_on_both_rig_kinds():
    """The same torque gives the same current on a voltage rig and its torque-input twin."""
    volt = Plant.nominal(params=NOMINAL)
    torque = Plant.nominal(params=NOMINAL.with_(input="torque", u_max=None))
    rv = simulate(volt, u=np.full(400, 2.0), sample_time=1e-3)
    np.testing.assert_allclose(rv.i, NOMINAL.k_i * rv.u_eff, rtol=1e-12)
    rt = simulate(torque, u=NOMINAL.k * rv.u_eff, sample_time=1e-3)
    np.testing.assert_allclose(rt.i, rt.u_eff / NOMINAL.c_a, rtol=1e-12)


def test_cli_simulate_uses_the_measured_start_u2_and_offsets(tmp_path, monkeypatch):
    from pendcon_course import parameters
    p = NOMINAL.with_(offset_phi=0.004, offset_delta=-0.003)
    monkeypatch.setattr(parameters, "NOMINAL", p)   # what --rig / PENDCON_RIG will set
    ts, n = 1e-3, 200
    t = np.arange(n) * ts
    phi = 0.5 + 1.2 * t
    rec = _record(t, np.full(n, 1.0), phi, np.full(n, 0.2), ts, u2=np.full(n, 0.01))
    src, out = tmp_path / "in.csv", tmp_path / "out.csv"
    dataio.save(src, rec)
    assert main(["simulate", str(src), "-o", str(out)]) == 0
    got = dataio.load(out)
    assert list(got.columns) == ["t", "u", "phi", "delta"] and got.start == "measured"
    want = simulate_record(Plant.nominal(params=p), dataio.load(src))
    np.testing.assert_allclose(got.phi, want.phi_meas, atol=1e-11)
    np.testing.assert_allclose(got.delta, want.delta_meas, atol=1e-11)
    assert got.phi[0] == pytest.approx(0.5, abs=1e-12)         # the measured start, offset included
    assert want.x[0, 1] == pytest.approx(1.2, rel=1e-9)


def test_a_controller_sees_the_encoder_offsets(state_feedback_controller):
    """An offset is what the encoder adds: the closed loop with offsets is the loop without them whose
    operating point y0 is shifted by -offset (exactly: same arithmetic in the kernel)."""
    off = (3 * NOMINAL.encoder_resolution, -2 * NOMINAL.encoder_resolution)   # (phi, delta)
    x0 = np.array([np.pi + 0.05, 0.0, np.pi + 0.02, 0.0])
    with_off = Plant.nominal(params=NOMINAL.with_(offset_phi=off[0], offset_delta=off[1]))
    a = simulate(with_off, controller=state_feedback_controller, t_final=0.5, x0=x0, y0=(0.0, np.pi))
    b = simulate(Plant.nominal(), controller=state_feedback_controller, t_final=0.5, x0=x0,
                 y0=(0.0 - off[1], np.pi - off[0]))
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.phi_meas, a.phi + off[0], atol=1e-15)
    # and the offset matters: the loop settles elsewhere than without it
    c = simulate(Plant.nominal(), controller=state_feedback_controller, t_final=0.5, x0=x0)
    assert np.max(np.abs(a.phi - c.phi)) > 1e-4


@pytest.mark.parametrize("seed", [1, 8])
def test_closed_loop_on_a_geared_rig_matches_the_sympy_reference(seed):
    """A pole placement designed for a drawn rig with geared rotors at D1 and D2, offsets and friction
    on both joints, under a 2 V step disturbance (seeds whose loop stays up: a falling run is chaotic
    and says nothing about accuracy): the compiled loop against solve_ivp on the
    sympy-derived equations (reference.py), 3 s, within 1e-5 rad."""
    from pendcon_course.designs.pole_placement import pole_placement
    p = random_rig(np.random.default_rng(seed)).with_(offset_phi=0.0, offset_delta=0.0)
    assert p.J_rotor1 > 0 and p.J_rotor2 > 0
    K = pole_placement(params=p).K
    plant = Plant.nominal(params=p)
    x0 = np.array([np.pi + 0.03, 0.0, np.pi + 0.01, 0.0])
    r = simulate(plant, controller=K, t_final=3.0, sample_time=1e-3, x0=x0, disturbance=2.0)
    assert not r.aborted and np.max(np.abs(r.phi - np.pi)) < 0.5
    ref = reference_simulate(plant, r.t, controller=K, x0=x0, disturbance=2.0, method="DOP853",
                             rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(ref[:, 0] - r.phi)) <= 1e-5
    assert np.max(np.abs((ref[:, 2] - ref[:, 0]) - r.delta)) <= 1e-5
