"""The course's H-infinity and mu controllers: Sect. IV's claims, checked on the simulator."""
import numpy as np
import pytest

from pendcon_course import evaluation as ev
from pendcon_course.robust.analysis import disturbance_metrics, rolloff
from pendcon_course.robust.design import hinf_design, mu_design, robustness


@pytest.fixture(scope="module")
def hinf():
    return hinf_design()


@pytest.fixture(scope="module")
def mu():
    return mu_design()


def test_hinf_design_is_verified_and_has_no_needlessly_fast_poles(hinf):
    assert hinf.info["norm_sweep"] <= hinf.info["gamma"] * (1 + 1e-6)
    assert hinf.info["gamma"] == pytest.approx(1.03 * hinf.info["gamma_opt"], rel=0.2)
    assert np.max(np.abs(hinf.K.poles())) < 1e4          # the plant's own fastest pole is 2857 rad/s
    assert ev.is_stable(hinf.K, ev.evaluation_plants()["nominal"])
    assert ev.is_stable(hinf.K, ev.evaluation_plants()["extended"])
    assert hinf.K.input_labels == ["delta", "phi"] and hinf.K.output_labels == ["u"]


def test_hinf_beats_h2_and_pole_placement_on_the_disturbance(hinf):
    from pendcon_course.designs import h2, pole_placement
    plant = ev.evaluation_plants()["extended"]

    def run(K):
        r = ev.disturbance_response(K, plant, t_final=5.0)
        e = r.phi - np.pi
        return (not r.aborted), float(np.max(np.abs(e))), ev.settling_time(r.t, e)

    ok, peak, ts = run(hinf.K)
    assert ok and ts is not None
    for other in (h2().K, pole_placement().K):
        ok_o, peak_o, ts_o = run(other)
        # "clearly better": the other falls, or it has a larger peak and settles at least 2x slower
        assert (not ok_o) or (peak < peak_o and (ts_o is None or ts < 0.5 * ts_o))


def test_ti_rolloff_is_steeper_than_pole_placement(hinf):
    from pendcon_course.designs import pole_placement
    assert rolloff(hinf.K) < rolloff(pole_placement().K) - 15.0


def test_mu_controller_is_robust_where_hinf_is_not(hinf, mu):
    rh, rm = robustness(hinf.K), robustness(mu.K)
    assert rm["stable"] and rh["stable"]
    assert rm["RS"]["peak"] < 1.0 < rh["RS"]["peak"]
    assert rm["RP"]["peak"] < 0.75 * rh["RP"]["peak"]
    assert mu.info["mu_peak"] == pytest.approx(
        max(h["mu_peak"] for h in mu.info["history"] if h["iteration"] == mu.info["best_iteration"]),
        rel=0.01)
    # the all-pass: H-infinity loses the pendulum, mu hardly changes
    _, h_all = disturbance_metrics(hinf.K, "allpass", 2.0)
    _, m_all = disturbance_metrics(mu.K, "allpass", 2.0)
    _, m_ext = disturbance_metrics(mu.K, "extended", 2.0)
    assert not h_all["survives"]
    assert m_all["survives"] and m_all["peak_phi"] < 1.3 * m_ext["peak_phi"]
    assert ev.is_stable(mu.K, ev.evaluation_plants()["allpass"])


def test_output_disturbance_channel_cannot_go_below_w1(hinf, mu):
    """Why the defaults weigh the input disturbance heavily (W_d = 1000, robust/weights.py): with one
    input and two outputs G K has rank one, so S_o = (I + G K)^-1 keeps the eigenvalue 1 and
    sigma_max(W1 S_o)(j w) >= |w1(j w)| at every frequency, for any controller. Checked on both Sect. IV
    designs and on pole placement."""
    import control as ct
    from pendcon_course.designs import pole_placement
    from pendcon_course.robust.genplant import design_plant
    G = design_plant()
    w = np.logspace(-3, 3, 61)
    Gw = ct.frequency_response(G, w).complex              # (2, 1, n)
    for K in (hinf.K, mu.K, pole_placement().K):
        Kw = ct.frequency_response(K, w).complex           # (1, 2, n)
        for i in range(w.size):
            So = np.linalg.inv(np.eye(2) + Gw[:, :, i] @ Kw[:, :, i])
            assert np.min(np.abs(np.linalg.eigvals(So) - 1.0)) < 1e-8
            assert np.linalg.svd(So, compute_uv=False)[0] >= 1.0 - 1e-9   # so sigma(W1 S_o) >= |w1|
