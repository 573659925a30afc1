"""The Sect. III search (``pendcon_course.facts.search_sect3``): draws reproducible from the seed and
inside the lab ranges, the early-exit Fig. 3.1 check agrees with the III.3 claim's full scan, the
retuned settings reach the claims, and a tiny search runs and repeats itself."""
import numpy as np
import pytest

from pendcon_course.designs.h2 import h2
from pendcon_course.evaluation import disturbance_response, evaluation_plants, settling_time
from pendcon_course.facts import CLAIMS, check, check_all
from pendcon_course.facts.context import FactsContext
from pendcon_course.facts.search_sect3 import (BOUNDS, COURSE_SETTINGS, DRAWN, Sect3Context, Sect3Settings,
                                               check_rig, draw_rig, fig_3_1_holds, main, plausible, search)
from pendcon_course.linearize import pole_zero_structure
from pendcon_course.parameters import COURSE, FORMER_COURSE, STRONG_MOTOR

OLD_STRONG = FORMER_COURSE.with_(c_a=0.35)
"""The former strong-motor variant (the former course rig's mechanics, c_a 0.35 N m/A): a start on which
the search's own machinery is pinned (III.3 fails first, the rest holds)."""

III = {c.id: c for c in CLAIMS}


def test_draws_are_reproducible_inside_the_lab_ranges_and_the_omega2_band():
    a = [draw_rig(np.random.default_rng(4), COURSE, spread=2.0) for _ in range(2)]
    assert a[0] == a[1]
    rng = np.random.default_rng(8)
    drawn = [draw_rig(rng, COURSE, spread=2.0) for _ in range(40)]
    assert len({p.m1 for p in drawn}) == 40 and all(plausible(p) for p in drawn)
    for n in DRAWN:
        assert all(BOUNDS[n][0] <= getattr(p, n) <= BOUNDS[n][1] for p in drawn), n
    band = [draw_rig(rng, COURSE, spread=2.0, c_a=(0.1, 0.5), omega2=(7.0, 9.3)) for _ in range(5)]
    assert all(7.0 <= pole_zero_structure(p).omega_2 <= 9.3 and 0.1 <= p.c_a <= 0.5 for p in band)
    assert not plausible(COURSE.with_(l1=0.26))                         # S1 beyond D2 and out of range
    assert not plausible(COURSE.with_(J2S=0.2 * COURSE.m2 * (2 * COURSE.l2) ** 2 / 12))


@pytest.mark.parametrize("params, holds", [(COURSE, True), (STRONG_MOTOR, False)])
def test_early_exit_fig_3_1_agrees_with_the_claims_full_scan(params, holds):
    full = check(III["III.3"], FactsContext(params))
    fast, numbers = fig_3_1_holds(Sect3Context(params))
    assert full.holds is holds and fast is holds
    assert numbers["unstable_settings"] == full.numbers["unstable_settings"]     # the same grid, the same test
    if holds:
        assert numbers["simulated"] <= numbers["unstable_settings"]


def test_the_settings_reach_the_claims():
    """With the course's settings the context gives facts' own III.5 numbers; with sigma_w = 1e-7 the
    III.6 numbers are those of an H2 designed and run directly (a second route to the same numbers)."""
    ctx = Sect3Context(COURSE).use(COURSE_SETTINGS)
    mine = check(III["III.5"], ctx)
    theirs = check_all(COURSE, ids=("III.5",))[0]
    assert mine.holds == theirs.holds
    assert mine.numbers["peak_phi"] == pytest.approx(theirs.numbers["peak_phi"], rel=1e-12)
    ctx.use(Sect3Settings(1e-3, 0.1, 1e-7))
    n6 = check(III["III.6"], ctx).numbers
    run = disturbance_response(h2(sigma_w=1e-7, r=1e-3, q_e=0.5, params=COURSE).K,
                               evaluation_plants(params=COURSE)["extended"], d=COURSE.d_step)
    assert n6["peak_phi"] == pytest.approx(float(np.max(np.abs(run.phi - np.pi))), rel=1e-9)
    assert n6["settling_time"] == settling_time(run.t, run.phi - np.pi)
    ctx.use(COURSE_SETTINGS)
    assert check(III["III.6"], ctx).numbers["peak_phi"] != pytest.approx(n6["peak_phi"], rel=1e-3)


def test_tiny_search_is_reproducible_and_stops_at_the_first_failed_claim():
    starts = {"strong_motor": OLD_STRONG}
    r1 = search(seed=12, rigs=1, starts=starts)
    r2 = search(seed=12, rigs=1, starts=starts)
    assert [r["params"] for r in r1["rigs"]] == [r["params"] for r in r2["rigs"]]
    strong = r1["rigs"][0]
    assert strong["first_fail"] == "III.3" and strong["fails"] == ["III.3"] and not strong["all"]
    assert "pair" not in strong                                   # early exit: the pair was never formed
    # k d / a1 by hand: 0.35 N m/A * 0.5 A/V * 6 V / ((0.6 * 0.10 + 0.15 * 0.25) kg m * 9.81 m/s^2)
    assert strong["mechanism"]["kd_over_a1"] == pytest.approx(1.05 / 0.956475, rel=1e-6)
    assert r1["summary"]["rigs"] == 2 and r1["summary"]["fails"]["III.3"] >= 1


def test_a_full_check_lists_every_failing_claim():
    rec = check_rig(OLD_STRONG, early_exit=False, rs=(1e-3,), gammas=(0.1,), sigmas=(3e-8,))
    assert rec["fails"] == ["III.3"] and set(rec["holds"]) == {c for c in III if c.startswith("III.")} - {"III.3"}


def test_command_line_refuses_bad_input_in_one_line(tmp_path, capsys):
    assert main(["--start", str(tmp_path / "missing.toml"), "--rigs", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "missing.toml" in err and len(err.splitlines()) == 1
    big = tmp_path / "big.toml"
    big.write_text('pendcon-rig = 1\nname = "big"\ninput = "voltage"\n[parameters]\nL = 0.6\n')
    assert main(["--start", str(big), "--rigs", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "outside the search's lab ranges: L = 0.6 (lab range 0.1..0.4)" in err and len(err.splitlines()) == 1
    with pytest.raises(SystemExit) as exc:
        main(["--omega2", "9,7"])
    assert exc.value.code == 2
    assert "--omega2 wants 0 < LO < HI" in capsys.readouterr().err


def test_the_search_record_is_strict_json(tmp_path):
    """--json writes the record through report.write_json: parsable by a strict parser."""
    import json
    out = tmp_path / "rec.json"
    assert main(["--rigs", "0", "--bundled", "course", "--json", str(out)]) == 0
    rec = json.loads(out.read_text(), parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))
    assert isinstance(rec, dict) and rec
