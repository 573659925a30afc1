"""The designs' report part: CONTRACT entries, facts, figures."""
import json
import os

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

from pendcon_course.designs import report_part  # noqa: E402
from pendcon_course.report import ReportContext, _jsonable  # noqa: E402


def test_contribute_adds_the_four_controllers_facts_and_figures(tmp_path):
    ctx = ReportContext(str(tmp_path))
    report_part.contribute(ctx)
    names = ["pole_placement", "pole_placement_aggressive", "lq", "h2"]
    assert list(ctx.controllers) == names
    for n in names:
        c = ctx.controllers[n]
        assert c["sign"] == "u = K y" and c["inputs"] == ["delta", "phi"] and c["output"] == "u"
        A, B, C, D = (np.array(c[k]) for k in "ABCD")
        assert B.shape[1] == 2 and C.shape[0] == 1 and A.shape[0] == A.shape[1] == B.shape[0]
        assert np.allclose(A, ctx.objects[n].A)
        assert n in ctx.summary["controllers"]
    assert ctx.controllers["pole_placement_aggressive"]["settings"]["lambda"] == 1.0
    facts = ctx.summary["controllers"]
    assert facts["pole_placement_aggressive"]["stable"]["nominal"]
    assert not facts["pole_placement_aggressive"]["stable"]["extended"]
    for f in ("fig_3_1", "fig_3_2", "fig_3_2_motors", "fig_3_sigma_w"):
        assert os.path.getsize(tmp_path / f"{f}.png") > 10_000
    strength = ctx.summary["sect3"]["motor_strength"]
    assert not strength["course"]["lq"]["survives"] and not strength["strong"]["lq"]["survives"]
    assert strength["course"]["h2"]["survives"] and strength["course"]["lq"]["stable_extended"]
    assert strength["strong"]["h2"]["survives"] and strength["strong"]["lq"]["stable_extended"]
    assert strength["course"]["fig_3_1_scan"]["stay_up_at_limits"] > 0
    assert strength["strong"]["fig_3_1_scan"]["stay_up_at_limits"] == 0
    # strict JSON (no NaN) for everything this part adds
    json.dumps({"c": ctx.controllers, "s": ctx.summary}, default=_jsonable, allow_nan=False)
