"""Graders of the exercises of notebook 02: the detective, delay or lag (the NRMSE fit: tests/test_exercises.py).

Typical wrong answers get the intended hint; the detective's truth depends on the student id; its
tolerances cover the course's own diagnosis (:func:`tolerance_study`, slow)."""
import numpy as np
import pytest

from pendcon_course.exercises import ex02_delay_vs_lag as dl
from pendcon_course.exercises import ex02_detective as det
from pendcon_course.refrig import Effect
from tests.test_exercises import solution_ns


# --- the detective ---------------------------------------------------------------------------------

def test_variants_are_personal_and_cover_every_cause():
    seen = {det.variant(f"s{i}")[0].cause for i in range(60)}
    assert seen == set(det.CAUSES)
    assert det.variant("alice") == det.variant(" Alice ")
    assert det.variant("alice") != det.variant("bob")
    for i in range(60):   # no drawn gain or friction scale is indistinguishable from none
        eff = det.variant(f"s{i}")[0]
        if eff.cause == "gain":
            assert abs(eff.parameters["factor"] - 1) >= 0.12
        if eff.cause == "friction":
            s = eff.parameters["r_c"] / det.NOMINAL.r_phi_c
            assert s <= 0.6 or s >= 1.4


def test_mystery_rig_hides_the_effect_and_keeps_the_limit():
    rig = det.mystery_rig("alice")
    assert not hasattr(rig, "effect") and not hasattr(rig, "plant")
    with pytest.raises(AttributeError):
        rig.__dict__  # noqa: B018 - slots only
    with pytest.raises(ValueError, match="amplifier limit"):
        rig.sine(amplitude=12.0, frequency=100.0, sample_time=1e-3, duration=0.5)
    rec = rig.step(amplitude=1.0, sample_time=1e-3, duration=0.2)
    assert len(rec) == 200 and "synthesized" in rec.meta["description"]


@pytest.fixture(scope="module")
def table_fn():
    return solution_ns("ex02_detective.ipynb")["ratio_table"]


def test_ratio_table_checker_names_typical_mistakes(table_fn):
    assert det.check_ratio_table(table_fn)
    inverted = lambda recs: {w: 1 / R for w, R in table_fn(recs).items()}  # noqa: E731
    assert "simulated / measured" in str(det.check_ratio_table(inverted))
    conj = lambda recs: {w: np.conj(R) for w, R in table_fn(recs).items()}  # noqa: E731
    assert "wrong sign" in str(det.check_ratio_table(conj))
    hz = lambda recs: {w / (2 * np.pi): R for w, R in table_fn(recs).items()}  # noqa: E731
    assert "not by the frequency in Hz" in str(det.check_ratio_table(hz))
    db = lambda recs: {w: 20 * np.log10(abs(R)) for w, R in table_fn(recs).items()}  # noqa: E731
    assert not det.check_ratio_table(db)

    def plain(recs):             # cos/sin over the whole record: the start-up swing leaks in
        from pendcon_course.exercises.ex02_detective import nominal_response
        out = {}
        for rec in recs:
            w = rec.meta["frequency"]
            X = np.column_stack([np.cos(w * rec.t), -np.sin(w * rec.t)])
            am = np.linalg.lstsq(X, rec.phi, rcond=None)[0]
            asim = np.linalg.lstsq(X, nominal_response(rec)[:, 0], rcond=None)[0]
            out[w] = complex(*am) / complex(*asim)
        return out
    fb = det.check_ratio_table(plain)
    assert not fb and "start-up" in str(fb)


def _truth(student):
    eff = det.variant(student)[0]
    return {"cause": eff.cause, "parameters": dict(eff.parameters)}


def _student_with(cause):
    return next(f"s{i}" for i in range(200) if det.variant(f"s{i}")[0].cause == cause)


@pytest.mark.parametrize("cause", det.CAUSES)
def test_detective_accepts_the_truth_and_answers_within_tolerance(cause):
    sid = _student_with(cause)
    a = _truth(sid)
    assert det.check_detective(sid, a)
    assert det.check_detective(sid, lambda: a)          # a function making the answer
    for name, v in a["parameters"].items():             # just inside / just outside the tolerance
        tol = det.TOLERANCE[(cause, name)]
        if tol is None:                                 # not judged (r_v): any positive value
            assert det.check_detective(sid, {"cause": cause, "parameters": {**a["parameters"], name: 3 * v}})
            assert not det.check_detective(sid, {"cause": cause, "parameters": {**a["parameters"], name: -v}})
            continue
        inside = {**a["parameters"], name: v * (1 + 0.9 * tol)}
        outside = {**a["parameters"], name: v * (1 + 1.1 * tol)}
        assert det.check_detective(sid, {"cause": cause, "parameters": inside})
        fb = det.check_detective(sid, {"cause": cause, "parameters": outside})
        assert not fb and name in str(fb)


def test_detective_names_typical_mistakes():
    sid = _student_with("delay")
    tau = _truth(sid)["parameters"]["tau"]
    fb = det.check_detective(sid, {"cause": "actuator_lag", "parameters": {"T": tau}})
    assert not fb and "a delay keeps |ratio| = 1" in str(fb)
    fb = det.check_detective(sid, {"cause": "delay", "parameters": {"tau": 1e3 * tau}})
    assert not fb and "in ms instead of s" in str(fb)
    sid = _student_with("resonance")
    p = _truth(sid)["parameters"]
    hz = {**p, "omega": p["omega"] / (2 * np.pi)}
    fb = det.check_detective(sid, {"cause": "resonance", "parameters": hz})
    assert not fb and "in Hz instead of rad/s" in str(fb)
    fb = det.check_detective(sid, {"cause": "none", "parameters": {}})
    assert not fb and "above 1000 rad/s" in str(fb)
    fb = det.check_detective(sid, {"cause": "resonance", "parameters": {"omega": p["omega"]}})
    assert not fb and "damping, k, omega" in str(fb)
    sid = _student_with("none")
    fb = det.check_detective(sid, {"cause": "gain", "parameters": {"factor": 1.02}})
    assert not fb and "improve the fit by more than the noise" in str(fb)
    assert "NotImplementedError" in str(det.check_detective(sid, _raise))
    assert "must be a dict" in str(det.check_detective(sid, "delay"))


def _raise():
    raise NotImplementedError


@pytest.mark.slow
def test_tolerances_cover_the_course_diagnosis_on_the_protocol():
    """A fresh variant (not one of the study's): the course's diagnosis of the Sect. II protocol on a
    resonance rig, the tightest tolerance (0.4 % on omega), passes the grader's tolerances."""
    ids = [next(f"fresh-{i}" for i in range(100) if det.variant(f"fresh-{i}")[0].cause == "resonance")]
    errors, wrong = det.tolerance_study(ids)
    assert not wrong
    for (cause, name), errs in errors.items():
        assert all(abs(e) <= det.TOLERANCE[(cause, name)] for e in errs), (cause, name, errs)



# --- delay or lag ----------------------------------------------------------------------------------

def test_budget_is_personal():
    a, b = dl.budget("alice"), dl.budget("bob")
    assert a != b and 7 <= a["amplitude_max"] <= 10 and 1 <= a["duration_max"] <= 2


def test_delay_vs_lag_rejects_impossible_experiments_fast():
    b = dl.budget("alice")
    good = {"experiment": "sine", "amplitude": b["amplitude_max"], "frequency": 100.0,
            "sample_time": 1e-3, "duration": b["duration_max"]}
    assert "above your budget" in str(dl.check_experiment({**good, "amplitude": 10.5}, "alice"))
    assert "above your budget" in str(dl.check_experiment({**good, "duration": 5.0}, "alice"))
    fb = dl.check_experiment({**good, "frequency": 100.0 * 2 * np.pi * 10, "sample_time": 1e-3}, "alice")
    assert "fewer than 10 samples per period" in str(fb)
    no_freq = {k: v for k, v in good.items() if k != "frequency"}
    assert "missing frequency" in str(dl.check_experiment(no_freq, "alice"))
    assert "at most 20000" in str(dl.check_experiment({**good, "sample_time": 2e-5}, "alice"))
    assert "NotImplementedError" in str(dl.check_experiment(_raise, "alice"))
    assert 'return a dict {"experiment"' in str(dl.check_experiment(lambda: ("sine", 100), "alice"))
    with pytest.raises(ValueError, match="above your budget"):
        dl.diagnosed_causes({**good, "amplitude": 10.5}, "alice")


def test_delay_vs_lag_names_typical_mistakes():
    b = dl.budget("alice")
    base = {"amplitude": b["amplitude_max"], "sample_time": 1e-3, "duration": b["duration_max"]}
    fb = dl.check_experiment({"experiment": "sine", "frequency": 30.0, **base}, "alice")
    assert not fb and "go to a higher frequency" in str(fb)
    fb = dl.check_experiment({"experiment": "step", **base}, "alice")
    assert not fb and "agree to first order" in str(fb)
    fb = dl.check_experiment({"experiment": "sine", "frequency": 800.0, **base, "sample_time": 1e-4}, "alice")
    assert not fb and "encoder counts" in str(fb) and "lower frequency or more amplitude" in str(fb)
    fb = dl.check_experiment({"experiment": "chirp", "w0": 2.0, "w1": 40.0, **base}, "alice")
    assert not fb and "a chirp spreads its energy" in str(fb)


DESIGNS = {   # name: (experiment from the budget, passes?) -- what the physics says of each
    "sine 130 rad/s, full budget": (lambda b: {"experiment": "sine", "amplitude": b["amplitude_max"],
                                               "frequency": 130.0, "sample_time": 2e-4,
                                               "duration": b["duration_max"]}, True),
    "sine 100 rad/s at 1 ms": (lambda b: {"experiment": "sine", "amplitude": b["amplitude_max"], "frequency": 100.0,
                                          "sample_time": 1e-3, "duration": b["duration_max"]}, True),
    "sine 30 rad/s": (lambda b: {"experiment": "sine", "amplitude": b["amplitude_max"], "frequency": 30.0,
                                 "sample_time": 1e-3, "duration": b["duration_max"]}, False),
    "weak sine 130 rad/s": (lambda b: {"experiment": "sine", "amplitude": 1.0, "frequency": 130.0,
                                       "sample_time": 2e-4, "duration": 1.0}, False),
    "step": (lambda b: {"experiment": "step", "amplitude": b["amplitude_max"], "sample_time": 1e-3,
                        "duration": b["duration_max"]}, False),
}


@pytest.mark.parametrize("name", DESIGNS)
def test_delay_vs_lag_same_verdict_for_every_student(name):
    """The verdict is the physics' (the separation of the two hypotheses against the noise and the rig
    deviations), so a design gets the same one for every id, its own budget, deviations and noise."""
    make, passes = DESIGNS[name]
    verdicts = [bool(dl.check_experiment(make(dl.budget(s)), s)) for s in ("alice", "bob", "r1", "r2", "r3", "r4")]
    assert verdicts == [passes] * len(verdicts), verdicts


def test_delay_vs_lag_separation_follows_the_transfer_functions():
    """For a sine, the noise-free separation is the smallest |E_true - c E_other(theta)| over a dense
    grid of theta and c within the gain freedom (brute force on the two transfer functions at omega,
    both directions), times the response amplitude over the lock-in's noise sqrt(2 sigma^2 / N)."""
    from pendcon_course.identification.comparison import simulate_record
    from pendcon_course.plant import Plant
    b = dl.budget("alice")
    w = 150.0
    exp = {"experiment": "sine", "amplitude": b["amplitude_max"], "frequency": w, "sample_time": 2e-4,
           "duration": b["duration_max"]}
    got = dl.assess(exp, "alice")
    rec = dl.record_on(exp, Effect("delay", {"tau": 0.0}), "alice")
    sl = slice(int(0.3 * len(rec)), int(0.95 * len(rec)))
    A = dl._amplitudes(rec.t[sl], simulate_record(Plant.nominal(), rec)[sl], w)
    s = 1j * w
    theta = np.linspace(0.0, 0.03, 30001)[:, None]
    c = np.linspace(1 - dl.GAIN_FREEDOM, 1 + dl.GAIN_FREEDOM, 301)[None, :]
    delay, lag = np.exp(-s * theta), 1 / (1 + s * theta)
    gap = min(np.min(np.abs(np.exp(-s * dl.TAU) - c * lag)), np.min(np.abs(1 / (1 + s * dl.TAU) - c * delay)))
    n = sl.stop - sl.start
    expected = gap * np.sqrt(np.sum(np.abs(A) ** 2) / (2 * dl._sigma2() / n))
    assert got["separation"] == pytest.approx(expected, rel=0.02)
