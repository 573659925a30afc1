"""Calibration's robustness on exercise 09's logs (rigs drawn per student id by
``calibration.foreign.draw_rig``, logs synthesized by ``foreign.record_log``; the truth stays here).

Logs of the kinds the calibration used to refuse (a spinning elbow, a coarse slow encoder), each now
calibrated with the truth inside its intervals; what is still refused gets one line saying what the records lack; and a sweep of 12
ids through exercise 09's own path (the log file, the solution's import map and START) in which every
log calibrates (nothing is recorded again).

The causes (see docs/your-rig.md, "When calibrate refuses"):

* the linear fit's errors-in-variables: it differentiates the angles twice, and where that is poor
  (an elbow spinning through many revolutions, whose centripetal terms b sin(delta) psi'^2 dwarf the
  torques; a coarse 2048-count encoder at 5 ms) it shrinks every base parameter towards zero. Its
  estimate was the only start of the refinement: non-positive terms were refused as "do not excite",
  and a start whose mass matrix is not positive definite made every simulation NaN, which reached
  numpy's SVD ("SVD did not converge"). The refinement now starts from whichever of the linear fit
  and START predicts the training segments better;
* START is only a start up to its scale: START's free terms are also tried times a common factor
  (1e-3..1e3), which is the same motion as torques in another unit, so a log whose torques are
  1000 times too large (mN m read as N m) still calibrates, to 1000 times the rig's parameters.
"""
import numpy as np
import pytest

from pendcon_course.calibration import CalibrationError, base_from_named, calibrate, linear_fit, shooting
from pendcon_course.calibration.base import named_start
from pendcon_course.calibration.foreign import datasheet_start, rig_parameters
from pendcon_course.calibration.records import from_record
from pendcon_course.dataio import Record
from pendcon_course.exercises import ex09_import_calibrate as ex


def _case(sid, run):
    """(record, START, truth base) of one exercise 09 log on the course grid, with the datasheet START."""
    rig = ex.variant(sid)["rig"]
    return ex.log_truth(sid, run), datasheet_start(rig_parameters(rig)), base_from_named(rig)


def _inside(cal, truth, names=ex.JUDGED):
    return {n: bool(cal.intervals[n][0] <= truth[n] <= cal.intervals[n][1]) for n in names}


# (student id, run, what the log has). Chosen by what the log shows on exercise 09's rigs as drawn around
# the course's rig (the ids the calibration refused before, s3, s17, s2, were drawn around the former one):
ROTATING = [("s22", "grade-import"),      # elbow 11 revolutions at 2 ms, 2048 counts; linear fit at 0.39x
            ("s23", "yours"),             # elbow 19 revolutions at 2.5 ms; linear fit at 0.58x
            ("s25", "grade-calibration")]  # 5.9 revolutions; linear fit at 0.40x
COARSE = ("s29", "grade-import")      # 2048 counts at 5 ms, 1.8 revolutions; linear fit at 0.51x


@pytest.mark.parametrize("sid,run", ROTATING)
def test_a_rotating_elbow_calibrates(sid, run):
    rec, start, truth = _case(sid, run)
    assert np.ptp(rec.delta) > 5 * 2 * np.pi          # the elbow goes through many revolutions
    cal = calibrate([rec], start)
    assert all(_inside(cal, truth).values()), (cal.intervals, truth)
    assert all(cal.fit_after[k] > cal.fit_before[k] for k in cal.fit_after)


def _linear_ratio(sid, run):
    rec, start, truth = _case(sid, run)
    st = named_start(start)
    lin = linear_fit.fit([from_record(rec, st)], {"k": 1.0}, (), (st["offset_phi"], st["offset_delta"]))
    return {n: lin.base[n] / truth[n] for n in ("M11", "M22", "a1", "a2")}


@pytest.mark.parametrize("sid,run", [ROTATING[1], COARSE])
def test_the_cause_the_linear_fit_shrinks_and_the_refinement_starts_from_start(sid, run):
    """The linear fit alone is far below the truth (errors-in-variables in the differentiated
    accelerations); the refinement then starts from START and still lands on the truth."""
    ratio = _linear_ratio(sid, run)
    assert all(r < 0.7 for r in ratio.values()), ratio
    rec, start, truth = _case(sid, run)
    cal = calibrate([rec], start)
    assert cal.refined_from.startswith("START"), cal.refined_from
    assert all(_inside(cal, truth).values())


def test_torques_in_the_wrong_unit_calibrate_to_the_scaled_rig():
    """Torques 1000 times too large on a log where the linear fit is poor: START x 1000 is the start,
    and the fit is 1000 times the rig (the scale the grader's "same factor" hint names)."""
    rec, start, truth = _case(*ROTATING[2])
    cols = dict(rec.columns, u=1e3 * rec.columns["u"], u2=1e3 * rec.columns["u2"])
    cal = calibrate([Record(dict(rec.meta), cols, rec.path)], start)
    assert cal.refined_from == "START x 1e+03"
    assert all(_inside(cal, {n: 1e3 * truth[n] for n in ex.JUDGED}).values())


def test_a_coarse_slow_encoder_calibrates():
    rec, start, truth = _case(*COARSE)
    assert ex.logger_format(COARSE[0])["counts"] == 2048 and rec.sample_time == 5e-3
    cal = calibrate([rec], start)
    assert all(_inside(cal, truth).values())
    for n in ("M11", "M22", "b", "a1", "a2"):            # and pins them as ex09 requires
        lo, hi = cal.intervals[n]
        assert 0.5 * (hi - lo) < ex.MAX_HALF_WIDTH * truth[n]


def test_a_diverging_start_is_one_clear_line_not_a_linalg_error():
    """A start whose mass matrix is not positive definite (M11 M22 < b^2) makes the simulations NaN:
    the refinement says so in a CalibrationError instead of passing NaN to numpy's SVD."""
    rec, start, truth = _case(*COARSE)
    st = named_start(start)
    c = from_record(rec, st)
    seg = shooting.build_segments([c], held_out=False)
    th = np.array([truth[n] for n in ("M11", "M22", "b", "M12c", "a1", "a2", "r_phi_c", "r_phi_v",
                                      "r_psi_c", "r_psi_v", "k")])
    th[1] = 0.1 * th[2] ** 2 / th[0]                     # M22 far below b^2 / M11
    assert shooting.prediction_cost(th, (0.0, 0.0), seg, 1e-3) == np.inf
    with pytest.raises(CalibrationError, match="diverge") as info:
        shooting.refine(th, (0.0, 0.0), seg, list(range(10)), 1e-3)
    assert "\n" not in str(info.value)


def test_a_record_whose_elbow_does_not_move_is_refused_naming_delta():
    n = 4000
    t = np.arange(n) * 2.5e-3
    rec = Record({"experiment": "free", "equilibrium": "down-down", "sample_time": 2.5e-3},
                 {"t": t, "u": np.sin(3 * t), "phi": 0.5 * np.sin(3 * t), "delta": np.zeros(n)}, "stuck.csv")
    with pytest.raises(CalibrationError, match="do not excite the mechanics: delta moves by fewer") as info:
        calibrate([rec], datasheet_start(rig_parameters(ex.variant("s3")["rig"])))
    assert "\n" not in str(info.value) and "swings of both links" in str(info.value)


SWEEP = [f"s{i}" for i in range(12)]


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """Every id's own log ("yours", never recorded again), written in its lab's format, imported with
    the solution's map and calibrated with the solution's START: exercise 09's path."""
    from pendcon_course.logimport import import_log
    from tests.test_exercises import solution_ns
    out = {}
    tmp = tmp_path_factory.mktemp("ex09sweep")
    for sid in SWEEP:
        ns = solution_ns("ex09_import_calibrate.ipynb", sid)
        path = ex.write_log(sid, tmp / f"{sid}.csv", run="yours")
        rec = import_log(path, ns["import_map"](), sample_time=ex.logger_format(sid)["sample_time"],
                         start="measured")
        try:
            cal = calibrate([rec], ns["start_parameters"]())
        except CalibrationError as exc:
            out[sid] = str(exc)
            continue
        out[sid] = (cal, base_from_named(ex.variant(sid)["rig"]))
    return out


@pytest.mark.slow
def test_every_exercise_09_log_calibrates(sweep):
    refused = {k: v for k, v in sweep.items() if isinstance(v, str)}
    assert not refused, refused


@pytest.mark.slow
def test_exercise_09_intervals_cover_the_truth(sweep):
    """Pooled over 12 ids x 6 judged parameters, at least 90 % of the 95 % intervals hold the truth
    (correct 95 % intervals fall below 90 % of 72 with binomial probability 2.7 %), and every one within
    twice its half-width (the grader's rule)."""
    hits, far = [], []
    for sid, v in sweep.items():
        if isinstance(v, str):
            continue
        cal, truth = v
        hits += list(_inside(cal, truth).values())
        for n in ex.JUDGED:
            lo, hi = cal.intervals[n]
            if abs(cal.base[n] - truth[n]) > (hi - lo):
                far.append((sid, n))
    assert len(hits) == 6 * len(SWEEP)
    assert np.mean(hits) >= 0.90, np.mean(hits)
    assert not far, far
