"""The cause registry and the pieces of the diagnosis that copes with real data, each against
something independent: the registry's own promises (one entry per CONTRACT cause, seeded draws in
their ranges), the analytic E(j omega) against a simulation, closed-form base parameters, a noise-free
inverse-dynamics fit against the truth, hand-computed floors and decisions."""
import numpy as np
import pytest

from pendcon_course.causes import BASE_NAMES, CAUSE_NAMES, FITTED, get
from pendcon_course.extension import with_extension
from pendcon_course.identification import selection as sel
from pendcon_course.identification.candidates import extension_response
from pendcon_course.identification.frequency import lockin_ratio
from pendcon_course.identification.mechanics_fit import base_parameters, fit_mechanics, with_base
from pendcon_course.parameters import G, NOMINAL
from pendcon_course.plant import Plant
from pendcon_course.refrig import Effect, cause_rng, draw_effect, draw_rig
from pendcon_course.simulate import simulate

CONTRACT = ("none", "resonance", "delay", "actuator_lag", "gain", "friction", "parameters", "unexplained")


def test_the_registry_has_every_contract_cause_once():
    assert CAUSE_NAMES == CONTRACT
    for name in CONTRACT:
        c = get(name)
        assert c.name == name and c.words
        for q in c.params:
            assert q.unit and q.lower < q.upper
            if q.draw:   # the draw lies inside the search bounds (a fit can reach the truth)
                assert q.lower < q.draw[1] < q.draw[2] < q.upper, (name, q)
    with pytest.raises(ValueError, match="unknown cause"):
        get("backlash")
    with pytest.raises(ValueError, match="verdict"):
        with_extension(Plant.nominal(), "unexplained", {})


def test_draws_are_seeded_by_cause_and_seed_and_stay_in_their_ranges():
    a = draw_effect("delay", cause_rng("delay", 1)).parameters["tau"]
    b = draw_effect("actuator_lag", cause_rng("actuator_lag", 1)).parameters["T"]
    assert a != b                                     # same seed, other cause: another value
    assert a == draw_effect("delay", cause_rng("delay", 1)).parameters["tau"]   # reproducible
    om = np.array([draw_effect("resonance", cause_rng("resonance", s)).parameters["omega"]
                   for s in range(400)])
    assert om.min() >= 300 and om.max() <= 20000
    # log-uniform: the median of log(omega) is the middle of the log range (+- 3 standard errors)
    mid = 0.5 * (np.log(300) + np.log(20000))
    se = (np.log(20000) - np.log(300)) / np.sqrt(12 * 400)
    assert abs(np.median(np.log(om)) - mid) < 3 * 1.25 * se
    rig = draw_rig(cause_rng("parameters", 3))
    for k in ("m1", "l1", "J1S", "L", "m2", "l2", "J2S"):
        assert 0.7 <= getattr(rig, k) / getattr(NOMINAL, k) <= 1.3
    for k in ("r_phi_c", "r_phi_v", "r_psi_c", "r_psi_v"):
        assert 0.3 <= getattr(rig, k) / getattr(NOMINAL, k) <= 3.0


@pytest.mark.parametrize("cause", ["delay", "actuator_lag", "gain"])
def test_input_response_is_what_the_simulated_plant_does(cause):
    # like with like: the lock-in ratio of the plant with the cause to the one without, for the same
    # sampled sine, is the registry's E(j omega): viscous friction only (both responses linear), strong
    # enough that the start-up swing has died out over the first half of the record
    p = {"delay": {"tau": 0.004}, "actuator_lag": {"T": 0.006}, "gain": {"factor": 1.3}}[cause]
    base = Plant.nominal(params=NOMINAL.with_(r_phi_c=0.0, r_psi_c=0.0, r_phi_v=0.05, r_psi_v=0.005))
    w, ts = 150.0, 2e-4
    t = np.arange(int(3.0 / ts)) * ts
    u = 1.0 * np.sin(w * t)
    y = [simulate(pl, u=u, sample_time=ts) for pl in (base, get(cause).apply(base, p))]
    a = t.size // 2
    yn, ye = (np.column_stack([r.phi, r.delta])[a:] for r in y)
    ratio = lockin_ratio(t[a:], ye, yn, w).ratio
    h = complex(extension_response(cause, p, w))
    assert abs(ratio / h - 1) < 0.02, (ratio, h)


def test_base_parameters_closed_form_and_round_trip():
    p = NOMINAL
    b = base_parameters(p)
    assert b["J1"] == pytest.approx(p.J1S + p.m1 * p.l1 ** 2 + p.m2 * p.L ** 2)
    assert b["a2"] == pytest.approx(p.m2 * p.l2 * G) and b["b"] == pytest.approx(p.m2 * p.l2 * p.L)
    target = {k: v * f for (k, v), f in zip(b.items(), (1.2, 0.8, 1.1, 0.9, 1.15, 2.0, 0.5, 1.5, 0.7))}
    q = with_base(p, target)
    got = base_parameters(q)
    for k in BASE_NAMES:
        assert got[k] == pytest.approx(target[k], rel=1e-9), k
    assert q.m1 == p.m1                          # kept: link 1's inertia about S1 stays positive
    assert q.m2 > p.m2 and q.J2S == pytest.approx(0.1 * target["J2"])   # raised just enough for J2S
    assert min(q.J1S, q.J2S, q.l1, q.l2, q.L) > 0
    with pytest.raises(ValueError, match="no physical link 1"):
        with_base(p, {"a1": 0.1 * b["a1"]})


def test_mechanics_fit_recovers_a_drawn_rig_from_noise_free_records():
    # noise-free, unquantised responses of a drawn rig to the long step and the 50 rad/s sine: the
    # inverse-dynamics fit, started from the course's rig, lands within 10 % of the drawn rig's base
    # parameters (the documented accuracy of this quick start: the low-pass does not commute with the
    # Coulomb terms' regularised sign; the output-error fit of the diagnosis refines it)
    true = draw_rig(cause_rng("parameters", 11))
    plant = Plant.nominal(params=true)

    class Rec:
        pass
    recs = []
    for kind in ("step", "sine"):
        ts, n = 1e-3, 3000
        t = np.arange(n) * ts
        u = np.where(t >= 0.1, 2.0, 0.0) if kind == "step" else 2.0 * np.sin(50 * t)
        r = simulate(plant, u=u, sample_time=ts)
        rec = Rec()
        rec.phi, rec.delta, rec.u, rec.sample_time = r.phi, r.delta, u, ts
        recs.append(rec)
    fit = fit_mechanics(recs, [3000, 3000], Plant.nominal())
    truth = base_parameters(true)
    for k in ("J1", "J2", "b", "a1", "a2"):
        assert fit.values[k] == pytest.approx(truth[k], rel=0.10), k
    assert set(fit.changed()) >= {k for k in ("J1", "J2", "b", "a1", "a2")
                                  if abs(truth[k] / fit.nominal[k] - 1) > 0.1}


def test_floor_is_noise_plus_tolerated_model_error():
    rng = np.random.default_rng(0)
    y = 10.0 * np.sin(np.linspace(0, 20 * np.pi, 20000, endpoint=False)) + rng.normal(0, 0.1, 20000)
    a = sel.response_rms(y, 0.1)
    assert a == pytest.approx(10 / np.sqrt(2), rel=0.01)
    assert sel.floor_sigma(y, 0.1, 0.0) == pytest.approx(0.1)
    assert sel.floor_sigma(y, 0.1, 0.02) == pytest.approx(np.hypot(0.1, 0.02 * a))


def test_decide_prefers_the_simpler_cause_and_names_the_mechanics():
    def s(m, z=100.0, aic=0.0, n=1):
        return sel.Score(misfit=m, z=z, aic=aic, n_params=n, per_record=[m])
    nominal = s(100.0, aic=1e6)
    # gain and parameters explain equally well: the one-parameter gain, with parameters as its tie
    cause, _, ties = sel.decide(nominal, {"gain": s(1.05), "parameters": s(1.0, n=9)})
    assert cause == "gain" and ties == ["parameters"]
    # mechanics off and a second effect: nothing explains it all, the mechanics remove most: parameters
    assert sel.decide(nominal, {"gain": s(60.0), "parameters": s(15.0, n=9)})[0] == "parameters"
    # the mechanics remove only half: unexplained
    assert sel.decide(nominal, {"gain": s(60.0), "parameters": s(50.0, n=9)})[0] == "unexplained"


def test_every_fitted_cause_changes_the_plant():
    base = Plant.nominal()
    for c in FITTED:
        p = c.draw(cause_rng(c.name, 0), NOMINAL)
        pl = c.apply(base, p)
        assert pl != base, c.name
        assert Effect(c.name, p).apply(base) == pl
