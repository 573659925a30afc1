"""The compiled simulator against tight references and exact identities."""
import numpy as np
import pytest

from pendcon_course.plant import Plant
from pendcon_course.reference import reference_simulate
from pendcon_course.simulate import Simulator, simulate

X0_UP = np.array([np.pi + 0.05, 0.0, np.pi + 0.02, 0.0])


@pytest.mark.slow
def test_closed_loop_10s_matches_tight_reference(state_feedback_controller):
    """IdHFDyn, saturation (|u| reaches 10 V) and friction on: max deviation <= 1e-5 rad over 10 s."""
    K = state_feedback_controller
    plant = Plant.extended()
    r = simulate(plant, controller=K, t_final=10.0, sample_time=1e-3, x0=X0_UP, disturbance=2.0)
    assert np.max(np.abs(r.u_sat)) == pytest.approx(10.0)  # the limit is active: a hard case
    ref = reference_simulate(plant, r.t, controller=K, x0=X0_UP, disturbance=2.0, method="DOP853",
                             rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(ref[:, 0] - r.phi)) <= 1e-5
    assert np.max(np.abs((ref[:, 2] - ref[:, 0]) - r.delta)) <= 1e-5


@pytest.mark.parametrize("config", ["double", "spring"])
def test_open_loop_zoh_matches_reference(config):
    rng = np.random.default_rng(1)
    u = np.repeat(rng.uniform(-3, 3, 20), 10)   # 200 samples of 1 ms, steps every 10 ms
    plant = Plant.extended(config=config)
    r = simulate(plant, u=u, sample_time=1e-3)
    ref = reference_simulate(plant, r.t, u=u, sample_time=1e-3, equilibrium="down-down",
                             method="DOP853")
    # Random +-3 V steps every 10 ms make the IdHFDyn ring at 2600 rad/s, and the joint rates then
    # cross zero within microseconds, where the regularised Coulomb friction switches: the fixed step
    # does not resolve those switchings, so the angles (not the rates) are what is held to a bound:
    # a tenth of an encoder count (measured: 4.3e-5 rad at h = 0.1 ms, 3e-6 rad at h = 25 us).
    res = plant.params.encoder_resolution
    assert np.max(np.abs(r.phi - ref[:, 0])) <= res / 10
    assert np.max(np.abs(r.delta - (ref[:, 2] - ref[:, 0]))) <= res / 10
    if config == "spring":
        assert np.max(np.abs(r.z - ref[:, 4])) <= 1e-5  # [m], 0.04 % of z_max


def test_delay_equals_shifted_input():
    """A dead time of m samples is exactly the same run with the input shifted by m samples."""
    rng = np.random.default_rng(2)
    u = np.repeat(rng.uniform(-2, 2, 30), 20)
    m = 17
    ts = 1e-3
    a = simulate(Plant.nominal().with_(delay=m * ts), u=u, sample_time=ts)
    b = simulate(Plant.nominal(), u=np.concatenate([np.zeros(m), u[:-m]]), sample_time=ts)
    np.testing.assert_allclose(a.x, b.x, atol=1e-12)


def test_gain_scales_the_small_signal_response():
    u = np.full(300, 0.2)
    a = simulate(Plant.nominal().with_(gain=1.25), u=u, sample_time=1e-3)
    b = simulate(Plant.nominal(), u=1.25 * u, sample_time=1e-3)
    np.testing.assert_allclose(a.x, b.x, atol=1e-12)


def test_discrete_controller_equals_a_python_loop():
    """Kernel's discrete mode vs advancing an open-loop Simulator one sample at a time in Python."""
    import control as ct
    from tests.conftest import make_state_feedback_controller
    Kd = ct.c2d(make_state_feedback_controller(), 1e-3, "tustin")
    plant = Plant.extended()
    r = simulate(plant, controller=Kd, t_final=0.5, sample_time=1e-3, x0=X0_UP, disturbance=1.0)
    sim = Simulator(plant, 1e-3, None, x0=X0_UP, equilibrium="up-up")
    xk = np.zeros(Kd.nstates)
    phis = []
    for _ in range(500):
        phi, psi = sim.X[0], sim.X[2]
        y = np.array([psi - phi, phi - np.pi])
        u = float((Kd.C @ xk + Kd.D @ y)[0]) + 1.0
        xk = Kd.A @ xk + Kd.B @ y
        phis.append(sim.run(1, u=[u]).phi[0])
    np.testing.assert_allclose(r.phi, phis, atol=1e-12)


def test_quantised_measurements_are_whole_counts(state_feedback_controller):
    res = Plant().params.encoder_resolution
    r = simulate(Plant.extended(), controller=state_feedback_controller, t_final=0.3,
                 sample_time=1e-3, x0=X0_UP, quantize=True)
    counts = r.y_meas / res
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)


def test_unstable_open_loop_falls_and_aborts():
    r = simulate(Plant.nominal(), controller=None, u=np.zeros(3000), sample_time=1e-3,
                 equilibrium="up-up", x0=X0_UP, abort_angle=0.5)
    assert r.aborted and r.t[-1] < 3.0


def test_chunks_equal_one_run(state_feedback_controller):
    plant = Plant.extended().with_(delay=0.004)
    one = Simulator(plant, 1e-3, state_feedback_controller, x0=X0_UP, equilibrium="up-up").run(400, d=1.0)
    sim = Simulator(plant, 1e-3, state_feedback_controller, x0=X0_UP, equilibrium="up-up")
    parts = [sim.run(n, d=1.0).phi for n in (150, 50, 200)]
    np.testing.assert_allclose(np.concatenate(parts), one.phi, atol=1e-13)


def test_bad_inputs_give_clear_errors():
    import control as ct
    with pytest.raises(ValueError, match="controller: needs 2 inputs"):
        simulate(Plant(), controller=ct.ss([[-1]], [[1]], [[1]], [[0]]), t_final=1.0)
    with pytest.raises(ValueError, match="NaN or inf"):
        simulate(Plant(), u=[0.0, np.nan], sample_time=1e-3)
    with pytest.raises(ValueError, match="sample_time must be a positive"):
        simulate(Plant(), u=[0.0, 1.0], sample_time=-1.0)
    with pytest.raises(ValueError, match="needs t_final"):
        simulate(Plant(), controller=ct.ss([], [], [], [[1.0, 1.0]]))
