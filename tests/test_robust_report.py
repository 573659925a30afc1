"""The robust report part: controllers.json entries, summary facts, Fig. 4.2-4.5."""
import json
import os

import matplotlib

matplotlib.use("Agg")

from pendcon_course.report import ReportContext  # noqa: E402
from pendcon_course.robust import report_part  # noqa: E402


def test_contribute_adds_hinf_and_mu(tmp_path):
    ctx = ReportContext(str(tmp_path))
    report_part.contribute(ctx)
    for name in ("hinf", "mu"):
        c = ctx.controllers[name]
        assert c["sign"] == "u = K y" and c["inputs"] == ["delta", "phi"] and c["output"] == "u"
        facts = ctx.summary["controllers"][name]
        r = facts["robust"]
        assert set(r["mu"]) == {"RS", "NP", "RP"}
        assert "allpass_degradation" in r and "ti_rolloff_db_per_decade" in r
        json.dumps(c)
        json.dumps(facts, default=float)
    assert ctx.summary["controllers"]["mu"]["stable"]["allpass"]
    for fig in ("fig_4_2", "fig_4_3", "fig_4_4", "fig_4_5"):
        assert os.path.getsize(tmp_path / f"{fig}.png") > 10000
