"""Notebook callbacks: re-synthesis on a slider change, clear messages for bad weights, progress."""
import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

from pendcon_course.robust.interactive import (draw_hinf, draw_mu, hinf_update,  # noqa: E402
                                               mu_analysis_update, mu_run)


def test_hinf_update_resynthesises_and_draws():
    v = hinf_update(W_d=10.0)
    assert v.ok and v.weights.W_d == 10.0
    assert v.gso.shape == v.omega.shape == v.ti.shape
    assert v.t[-1] > 1.9 and np.all(np.isfinite(v.phi))
    fig = draw_hinf(v)
    assert len(fig.axes) == 4
    v2 = hinf_update(W_d=10.0, T_A=0.004)
    assert v2.ok and "all-pass" in v2.message


def test_bad_weights_give_a_message_not_an_exception():
    for bad in ({"k1": -1.0}, {"w_N": float("nan")}, {"nonsense": 1.0}):
        v = hinf_update(**bad)
        assert not v.ok and v.message.startswith("no controller")
        assert "\n" not in v.message
        draw_hinf(v)                          # draws the message instead of curves
    assert not hinf_update(T_A=-1.0).ok


def test_mu_run_reports_progress_and_analysis_follows_T_A():
    lines = []
    d = mu_run(T_A=0.004, progress=lines.append, max_iter=2)
    assert d is not None and d.info["stable"]
    assert lines[0].startswith("D-K iteration 1: gamma = ") and "peak mu" in lines[0]
    assert lines[-1].startswith("done: peak mu")
    v = mu_analysis_update({"mu": d.K}, T_A=0.002)
    assert v.ok and set(v.curves["mu"]) >= {"RS", "NP", "RP", "omega"}
    assert v.responses["mu"][0][-1] > 1.9
    assert len(draw_mu(v).axes) == 3
    # a smaller T_A shrinks W_Delta: robust stability can only get easier
    v4 = mu_analysis_update({"mu": d.K}, T_A=0.004, simulate=False)
    assert v.curves["mu"]["RS"]["peak"] < v4.curves["mu"]["RS"]["peak"]
    # performance-weight sliders change NP, not RS
    v5 = mu_analysis_update({"mu": d.K}, T_A=0.004, simulate=False, k1=800.0)
    assert v5.curves["mu"]["RS"]["peak"] == v4.curves["mu"]["RS"]["peak"]
    assert v5.curves["mu"]["NP"]["peak"] < v4.curves["mu"]["NP"]["peak"]
    bad_view = mu_analysis_update({"mu": d.K}, T_A=-1.0)
    assert not bad_view.ok and bad_view.message.startswith("cannot analyse")
    draw_mu(bad_view)
    bad = []
    assert mu_run(T_A=-1.0, progress=bad.append) is None and bad[0].startswith("no mu controller")
