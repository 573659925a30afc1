"""plant.json as the CONTRACT describes it."""
import json

import numpy as np

from pendcon_course.linearize import up_up
from pendcon_course.report import plant_json


def test_plant_json_keys_and_matrices():
    pj = json.loads(json.dumps(plant_json()))
    for key in ("parameters", "encoder_resolution", "pwm_time_constant", "u_max", "extension",
                "up_up", "up_up_bar", "up_up_spring"):
        assert key in pj
    assert pj["pwm_time_constant"] == 0.00035 and pj["u_max"] == 10.0
    assert abs(pj["encoder_resolution"] - 2 * np.pi / 8192) < 1e-12
    assert "z_max" in pj["parameters"]
    assert set(pj["extension"]) >= {"omega", "damping", "k"}
    assert "z" in pj["up_up_spring"]["states"] and "z" not in pj["up_up"]["states"]
    for name, cfg in (("up_up", "double"), ("up_up_bar", "bar"), ("up_up_spring", "spring")):
        g = up_up(config=cfg)
        np.testing.assert_allclose(pj[name]["A"], g.A)
        np.testing.assert_allclose(pj[name]["B"], g.B)
        np.testing.assert_allclose(pj[name]["C"], g.C)
        assert np.shape(pj[name]["C"])[0] == 2 and np.shape(pj[name]["B"])[1] == 1
