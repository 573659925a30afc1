"""Exercises of notebook 09 (your own rig): the import map and the calibration of a personal foreign
log, and the twin rig that records the same. Solutions pass for several ids, student versions say
NOT YET with the stub's hint, typical wrong answers get the intended hint."""
import os

import numpy as np
import pytest

from pendcon_course.calibration import calibrate
from pendcon_course.exercises import ex09_identifiability as idf
from pendcon_course.exercises import ex09_import_calibrate as imp
from pendcon_course.exercises.build import ROOT, run_notebook
from pendcon_course.logimport import import_log
from tests.test_exercises import solution_ns

NB_IMPORT, NB_TWIN = "ex09_import_calibrate.ipynb", "ex09_identifiability.ipynb"


def _run(folder, nb, sid):
    return run_notebook(os.path.join(ROOT, folder, nb), sid)


@pytest.mark.parametrize("sid", ["alice", "bob", ""])
def test_import_calibrate_solution_passes(sid, monkeypatch):
    monkeypatch.delenv("JUPYTERHUB_USER", raising=False)
    shown = _run("solutions", NB_IMPORT, sid)
    assert len(shown) == 2 and all(fb.passed for fb in shown), shown


@pytest.mark.parametrize("sid", ["alice", "bob", "x9"])
def test_identifiability_solution_passes(sid):
    shown = _run("solutions", NB_TWIN, sid)
    assert len(shown) == 1 and shown[0].passed, shown


@pytest.mark.parametrize("nb,n", [(NB_IMPORT, 2), (NB_TWIN, 1)])
def test_student_versions_say_not_yet(nb, n):
    shown = _run("exercises", nb, "alice")
    assert len(shown) == n and not any(fb.passed for fb in shown)
    assert all("NotImplementedError" in str(fb) for fb in shown), shown


# --- the personal log ------------------------------------------------------------------------------

def _sid_with(pred):
    return next(f"s{i}" for i in range(400) if pred(imp.logger_format(f"s{i}")))


def test_formats_and_rigs_are_personal(tmp_path):
    fa, fb = imp.logger_format("alice"), imp.logger_format("bob")
    assert fa != fb and imp.variant("alice")["rig"] != imp.variant("bob")["rig"]
    assert imp.variant(" Alice ") == imp.variant("alice")
    kinds = {(imp.logger_format(f"s{i}")["elbow"]["kind"], imp.logger_format(f"s{i}")["phi"]["unit"])
             for i in range(40)}
    assert len(kinds) == 6                  # delta and psi, in rad, degrees and counts
    path = imp.write_log("alice", tmp_path / "a.csv")
    text = open(path).read()
    assert "synthesized" in text.splitlines()[0] and fa["phi"]["name"] in text.splitlines()[1]


def _good_map(sid):
    return solution_ns(NB_IMPORT, sid)["import_map"]()


def _replace(maps, name, new):
    return [new if m.split("=")[0] == name else m for m in maps]


def _slipped(maps, name, old, new):
    """``maps`` with ``old`` replaced by ``new`` in the --map string of ``name``: one student slip."""
    return _replace(maps, name, next(m for m in maps if m.startswith(f"{name}=")).replace(old, new))


def test_import_names_a_flipped_sign():
    sid = _sid_with(lambda f: f["phi"]["sign"] == -1)
    maps = _good_map(sid)
    wrong = _slipped(maps, "phi", "phi=-", "phi=")
    fb = imp.check_import(wrong, sid)
    assert not fb and "phi has the wrong sign" in str(fb)


def test_import_names_degrees():
    sid = _sid_with(lambda f: f["phi"]["unit"] == "deg")
    maps = _good_map(sid)
    wrong = _slipped(maps, "phi", "*pi/180", "")
    fb = imp.check_import(wrong, sid)
    assert not fb and "phi is in degrees" in str(fb)


def test_import_names_milliseconds():
    sid = _sid_with(lambda f: f["t"]["unit"] == "ms")
    maps = _replace(_good_map(sid), "t", f"t={imp.logger_format(sid)['t']['name']}")
    fb = imp.check_import(maps, sid)
    assert not fb and "is the time in seconds" in str(fb)


def test_import_names_psi_taken_for_delta():
    sid = _sid_with(lambda f: f["elbow"]["kind"] == "psi")
    maps = [m.replace("psi=", "delta=") for m in _good_map(sid)]
    fb = imp.check_import(maps, sid)
    assert not fb and "absolute angle psi, not delta" in str(fb)


def test_import_names_milli_newton_metres_and_a_missing_u2():
    sid = _sid_with(lambda f: f["u"]["unit"] == "mN m")
    maps = _good_map(sid)
    wrong = _slipped(maps, "u", "/1000", "")
    fb = imp.check_import(wrong, sid)
    assert not fb and "u is 1000 times too large" in str(fb)
    fb = imp.check_import([m for m in maps if not m.startswith("u2=")], sid)
    assert not fb and "no u2" in str(fb)
    assert "list of --map strings" in str(imp.check_import("t=time_s", sid))


# --- the calibration -------------------------------------------------------------------------------

def _calibrate_with(sid, maps=None, **start_changes):
    ns = solution_ns(NB_IMPORT, sid)
    maps = ns["import_map"]() if maps is None else maps
    start = ns["start_parameters"]().with_(**start_changes)

    def calibrate_log(path):
        rec = import_log(path, maps, sample_time=imp.logger_format(sid)["sample_time"], start="measured")
        return calibrate([rec], start)
    return calibrate_log


def test_calibration_names_the_course_voltage_input_and_gear():
    fb = imp.check_calibration(_calibrate_with("alice", input="voltage", u_max=10.0), "alice")
    assert not fb and 'input="torque"' in str(fb)
    fb = imp.check_calibration(_calibrate_with("alice", gear2=1.0), "alice")
    assert not fb and "gear2 is the course's 1" in str(fb)


def test_calibration_names_a_torque_unit_that_scales_everything():
    sid = _sid_with(lambda f: f["u"]["unit"] == "mN m" and f["u2"]["unit"] == "mN m")
    maps = [m.replace("/1000", "") if m.startswith("u") else m for m in _good_map(sid)]
    fb = imp.check_calibration(_calibrate_with(sid, maps), sid)
    assert not fb and "same factor" in str(fb)


def test_calibration_rejects_the_start_values_returned_as_the_fit():
    class Fake:                                  # START's base parameters with narrow intervals
        def __init__(self, cal):
            self.start, self.base = cal.start, dict(cal.base_start)
            self.intervals = {k: (0.999 * v, 1.001 * v) for k, v in self.base.items()}
    good = _calibrate_with("alice")
    fb = imp.check_calibration(lambda path: Fake(good(path)), "alice")
    assert not fb and "half-widths of its interval from the rig's" in str(fb)


# --- the twin rig ----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def twin():
    return solution_ns(NB_TWIN, "alice")["same_records"]


def test_twin_variants_are_personal_and_physical():
    (ra, ma), (rb, mb) = idf.variant("alice"), idf.variant("bob")
    assert ra != rb and ma != mb
    for sid in ("alice", "bob", "carol"):
        for k in range(3):
            rig, m2 = idf.variant(sid, k)
            assert 0.05 <= abs(m2 / rig["m2"] - 1) <= 0.31


def test_twin_really_records_the_same_and_a_changed_one_does_not(twin):
    rig, m2 = idf.variant("alice")
    ya, yb = idf.simulate_pair(rig, twin(rig, m2))
    assert np.max(np.abs(ya - yb)) < 1e-9
    ya, yb = idf.simulate_pair(rig, {**rig, "m2": m2})     # the second method sees a plain mass change
    assert np.max(np.abs(ya - yb)) > 1e-3


@pytest.mark.parametrize("wrong,hint", [
    (lambda t, r, m2: {**r, "m2": m2}, "l2 must move so that m2 l2 stays"),
    (lambda t, r, m2: {**t(r, m2), "l1": r["l1"], "J1S": r["J1S"]}, "link 1's centre of gravity l1"),
    (lambda t, r, m2: {**t(r, m2), "J2S": r["J2S"]}, "J2S takes up the difference"),
    (lambda t, r, m2: {**t(r, m2), "J1S": r["J1S"]}, "J1S takes up the difference"),
    (lambda t, r, m2: {**t(r, m2), "l2": r["l2"], "L": r["L"] * r["m2"] / m2}, "a2 = m2 l2 g"),
    (lambda t, r, m2: {**t(r, m2), "r_psi_c": 0.0}, "only masses, lengths and link inertias"),
    (lambda t, r, m2: {**t(r, m2), "m2": r["m2"]}, "asked for"),
    (lambda t, r, m2: {k: v for k, v in t(r, m2).items() if k != "gear2"}, "start from a copy"),
])
def test_twin_typical_mistakes_get_their_hint(twin, wrong, hint):
    fb = idf.check_same_records(lambda r, m2: wrong(twin, r, m2), "alice")
    assert not fb and hint in str(fb), str(fb)


def test_an_unphysical_twin_is_named(twin):
    fb = idf.check_same_records(lambda r, m2: {**twin(r, m2), "J2S": -1e-4}, "alice")
    assert not fb and "not a physical rig" in str(fb)
