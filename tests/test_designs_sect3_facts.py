"""The calibration check: which Sect. III facts hold on the course's plant, the strong-motor variant
and the searched short-link candidate (docs/designs.md). Each fact is a set of nonlinear runs and
eigenvalues, so these pin the docs' table, not a formula."""
import pytest

from pendcon_course.designs.sect3_facts import FACTS, sect3_facts
from pendcon_course.parameters import NOMINAL, SHORT_LINK_CANDIDATE, STRONG_MOTOR


@pytest.mark.parametrize("params, expected", [
    (NOMINAL, {"F1": True, "F2": True, "F3": True, "F4": True, "F5": True}),
    (STRONG_MOTOR, {"F1": True, "F2": True, "F3": False, "F4": True, "F5": True}),
    (SHORT_LINK_CANDIDATE, {"F1": True, "F2": True, "F3": True, "F4": True, "F5": True}),
], ids=["course", "strong_motor", "short_link_candidate"])
def test_which_facts_hold(params, expected):
    got = sect3_facts(params)
    assert {f: got[f] for f in FACTS} == expected
    if got["F4"]:
        assert got["r_base"] is not None and got["lq_gamma"] is not None
