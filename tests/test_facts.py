"""The paper's claims checked on a parameter set (``pendcon_course.facts``, ``facts`` command).

The tables are pinned for the course's rig (through the command line, strict JSON), for the
strong-motor variant and for the former course rig; a few deciding numbers are checked against independent closed forms (the dB of
the IdHFDyn from H(j omega), the roll-off of pole placement from the relative degree)."""
import json
import math

import numpy as np
import pytest

from pendcon_course import cli
from pendcon_course.extension import identified_resonance
from pendcon_course.facts import CLAIMS, check_all
from pendcon_course.facts.context import drift
from pendcon_course.parameters import FORMER_COURSE, STRONG_MOTOR
from pendcon_course.report import strict_json

COURSE = {"II.1": True, "II.2": False, "II.3": True, "III.1": True, "III.2": True, "III.3": True,
          "III.4": True, "III.5": True, "III.6": True, "III.7": True, "III.8": True, "IV.1": True,
          "IV.2": True, "IV.3": True, "IV.4": True, "IV.5": True, "IV.6": True, "IV.7": True,
          "V.1": True, "V.2": True, "V.3": True, "V.4": False, "V.5": True}
"""What holds on the course's rig at its documented defaults (README's departures table)."""
STRONG = dict(COURSE, **{"III.3": False, "III.6": False, "IV.2": False})
"""The strong-motor variant (c_a 2x): the LQ falls (III.5) but Fig. 3.1 is lost (III.3), its H2 is not
back within 10 s (III.6: peak 0.42 rad), and with the course's weights its H-infinity T_i does not roll
off at -80 dB/decade (IV.2)."""
FORMER = dict(COURSE, **{"III.6": False})
"""The former course rig (profile ``former_course``): the LQ pair that falls (III.5) needs r = 1e-1
there, where the H2 of the same r is not back within 10 s (III.6); the rest as on the course's rig."""


def _strict_loads(text):
    def refuse(c):
        raise ValueError(f"non-strict JSON constant {c}")
    return json.loads(text, parse_constant=refuse)


@pytest.fixture(scope="module")
def course_json():
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = cli.main(["facts", "--json"])
    assert rc == 0
    return _strict_loads(buf.getvalue())


def test_registry_ids_are_unique_in_paper_order_and_defined():
    ids = [c.id for c in CLAIMS]
    assert len(ids) == len(set(ids))
    order = {"II": 2, "III": 3, "IV": 4, "V": 5}
    secs = [order[i.split(".")[0]] for i in ids]
    assert secs == sorted(secs)
    assert all(len(c.claim) > 20 and len(c.definition) > 20 for c in CLAIMS)


def test_course_table_through_the_command_line(course_json):
    got = {f["id"]: f["holds"] for f in course_json["facts"]}
    assert got == COURSE
    assert course_json["holds"] == sum(COURSE.values()) and course_json["of"] == len(COURSE)
    for f in course_json["facts"]:
        assert set(f) >= {"id", "claim", "holds", "numbers"}


def test_fifty_db_is_what_the_identified_h_gives(course_json):
    """II.2's simulated dB = 20 log10 |H(j 2470)| of the identified H(s), in closed form: the IdHFDyn sit
    in series at the plant input, so the ratio of the two sine responses is |H| (within 0.5 dB; the
    lock-in sees a 0.1 s window of a slightly transient run)."""
    res = identified_resonance()[0]
    s = 2470j
    h = ((1 + res.k) * s * s + 2 * res.damping * res.omega * s + res.omega ** 2) / (
        s * s + 2 * res.damping * res.omega * s + res.omega ** 2)
    n = next(f["numbers"] for f in course_json["facts"] if f["id"] == "II.2")
    assert n["db"] == pytest.approx(20 * math.log10(abs(h)), abs=0.5)
    assert n["db"] > 56.0          # why "about 50 dB" cannot hold with the paper's own H(s)


def test_pole_placement_rolls_off_with_the_relative_degree(course_json):
    """Pole placement's K is biproper (filtered PD), the mechanics have relative degree 2: T_i ~ -40."""
    n = next(f["numbers"] for f in course_json["facts"] if f["id"] == "IV.2")
    assert n["slopes_db_per_decade"]["pole_placement"] == pytest.approx(-40.0, abs=2.0)


@pytest.mark.slow
def test_strong_motor_table():
    got = {f.id: f.holds for f in check_all(STRONG_MOTOR)}
    assert got == STRONG


@pytest.mark.slow
def test_former_course_table():
    got = {f.id: f.holds for f in check_all(FORMER_COURSE)}
    assert got == FORMER


def test_drift_of_a_ramp_and_of_a_friction_cycle():
    t = np.arange(0, 10, 1e-3)
    ramp = 0.002 * t                                   # 2 mrad/s after settling at 1 s
    # the 1 s moving average of a ramp is a ramp: range over [2 s, 10 s - 1 s] of the window centres
    assert drift(t, ramp, 1.0) == pytest.approx(0.002 * (10 - 1e-3 - 1.0 - 2.0), rel=1e-3)
    cycle = 0.03 * np.sin(2 * np.pi * 1.0 * t)         # a 1 Hz limit cycle averages out exactly over 1 s
    assert drift(t, cycle, 1.0) < 1e-4
    assert drift(t, ramp, 8.5) is None                 # less than two windows left


def test_strict_json_replaces_non_finite_numbers_with_null_and_a_reason():
    obj = {"a": 1.0, "sect5": {"rho": float("inf"), "xs": [1.0, float("nan")]}, "b": np.float64("nan")}
    clean, why = strict_json(obj)
    json.dumps(clean, allow_nan=False)                 # raises on NaN / Infinity
    assert clean["sect5"]["rho"] is None and clean["sect5"]["xs"] == [1.0, None] and clean["b"] is None
    assert set(why) == {"sect5.rho", "sect5.xs[1]", "b"}
    assert "friction" in why["sect5.rho"] and "inf" in why["sect5.rho"]


def test_bad_rig_file_is_one_line_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('pendcon-rig = 1\nname = "x"\n[parameters]\nm1 = -1.0\n')
    assert cli.main(["facts", "--rig", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "bad.toml" in err and "m1" in err


def test_report_files_are_strict_json_with_null_reasons(tmp_path):
    from pendcon_course.report import write_json
    path = tmp_path / "summary.json"
    write_json(str(path), {"controllers": {"h2_bar": {"sect5": {"rho": float("inf"), "ok": np.float64(1.5)}}}})
    doc = _strict_loads(path.read_text())
    assert doc["controllers"]["h2_bar"]["sect5"] == {"rho": None, "ok": 1.5}
    assert list(doc["null_reasons"]) == ["controllers.h2_bar.sect5.rho"]


def test_report_part_adds_the_facts_object():
    from pendcon_course.facts.report_part import contribute
    from pendcon_course.report import ReportContext
    ctx = ReportContext("unused")
    contribute(ctx, ids=("II.1", "III.1"))
    f = ctx.summary["facts"]
    assert [x["id"] for x in f["facts"]] == ["II.1", "III.1"] and f["holds"] == 2 and isinstance(f["rig"], str)
