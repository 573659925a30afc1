"""The slider callbacks of notebooks 03 and 04."""
import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from pendcon_course.designs import h2  # noqa: E402
from pendcon_course.designs.interactive import DesignExplorer, preview_response  # noqa: E402
from pendcon_course.evaluation import disturbance_response, evaluation_plants  # noqa: E402


def test_status_says_stable_or_unstable_in_words():
    ex = DesignExplorer("pole_placement")
    assert ex.update(lam=0.5).startswith("STABLE")
    text = ex.update(lam=1.0)
    assert text.startswith("UNSTABLE") and "IdHFDyn" in text
    ex.redraw()


def test_a_failing_design_shows_a_message_and_the_explorer_keeps_working():
    ex = DesignExplorer("pole_placement")
    text = ex.update(gamma=2.0)
    assert text.startswith("DESIGN FAILED") and "gamma" in text and "\n" not in text
    assert ex.msg.get_visible()
    ex.redraw()
    assert ex.update(gamma=0.05).startswith("STABLE")
    assert not ex.msg.get_visible()
    lq_ex = DesignExplorer("lq")
    assert lq_ex.update(q_e=0.0).startswith("DESIGN FAILED")


def test_h2_explorer_shows_the_sigma_w_trade_off():
    ex = DesignExplorer("h2")
    assert ex.update(sigma_w=3e-8).startswith("STABLE")
    assert ex.update(sigma_w=1e-4).startswith("UNSTABLE")


def test_preview_matches_the_full_accuracy_run():
    K = h2().K
    ext = evaluation_plants()["extended"]
    fast = preview_response(K, ext, t_final=4.0)
    full = disturbance_response(K, ext, t_final=4.0)
    ref = np.interp(fast.t, full.t, full.phi)
    assert np.max(np.abs(fast.phi - ref)) < 5e-3


def test_widget_sliders_drive_the_callback():
    pytest.importorskip("ipywidgets")
    ex = DesignExplorer("pole_placement")
    box = ex.widget(output_figure=False)
    assert "STABLE" in box.status.value
    box.sliders["lam"].value = 1.0
    assert "UNSTABLE" in box.status.value
    box.sliders["gamma"].value = 0.5
    box.sliders["lam"].value = 0.5
    assert box.status.value


def test_unknown_kind_is_refused():
    with pytest.raises(ValueError, match="kind"):
        DesignExplorer("pid")


def test_motor_switch_keeps_the_linear_loop_and_changes_the_6V_run():
    ex = DesignExplorer("lq")
    assert ex.update().startswith("STABLE") and "FALLS" in ex.status      # the course's LQ (gamma 0.3) falls
    course = ex.update(gamma=0.1)                   # gentle differentiators: it survives on the course motor
    assert course.startswith("STABLE") and "survives" in course
    poles = np.sort_complex(ex.last["poles_ext"])
    strong = ex.update(motor="strong")
    assert strong.startswith("STABLE") and "FALLS" in strong and "strong motor" in strong
    np.testing.assert_allclose(np.sort_complex(ex.last["poles_ext"]), poles, rtol=1e-6, atol=1e-6)
    assert ex.update(motor="course").startswith("STABLE") and "survives" in ex.status


def test_motor_toggle_drives_the_callback_and_a_bad_motor_is_a_message():
    pytest.importorskip("ipywidgets")
    box = DesignExplorer("h2").widget(output_figure=False)
    box.motor.value = "strong"
    assert "strong motor" in box.status.value and "survives" in box.status.value
    ex = DesignExplorer("lq")
    text = ex.update(motor="huge")
    assert text.startswith("DESIGN FAILED") and "motor" in text
    with pytest.raises(ValueError, match="motor"):
        DesignExplorer("lq", motor="huge")
