"""Exercises 08a/08b (recordings on the student's simulated rig): solutions, student versions, and
handed-in files that are incomplete, of the wrong experiment, edited or of another controller."""
import warnings

import numpy as np
import pytest

from pendcon_course import dataio
from pendcon_course.designs import h2
from pendcon_course.exercises import ex08_record_closed_loop as cl
from tests.exercise_helpers import assert_solution_passes, assert_student_version_not_yet
from pendcon_course.exercises.ex08_record_step import check_step_log, specification, variant_rig
from pendcon_course.rig import RigWarning, connect


@pytest.mark.parametrize("nb", ["ex08_record_step.ipynb", "ex08_record_closed_loop.ipynb"])
@pytest.mark.parametrize("sid", ["alice", "bob", ""])
def test_solutions_pass(nb, sid):
    assert_solution_passes(nb, sid)


@pytest.mark.parametrize("nb", ["ex08_record_step.ipynb", "ex08_record_closed_loop.ipynb"])
def test_student_versions_say_not_yet(nb):
    assert_student_version_not_yet(nb)


def _step(tmp_path, sid="alice", **change):
    s = dict(specification(sid), **change)
    with connect(rig=variant_rig(sid)) as rig:
        return rig.step(s["amplitude"], duration=s["duration"], t_step=s["t_step"],
                        sample_time=s["sample_time"], path=tmp_path / "step.csv").path


def test_a_handed_in_file_passes_by_path(tmp_path):
    assert check_step_log(_step(tmp_path), "alice")


def test_missing_and_broken_files_are_named(tmp_path):
    assert "no such file" in str(check_step_log(tmp_path / "none.csv", "alice"))
    bad = tmp_path / "bad.csv"
    bad.write_text("# pendcon-data: 1\nt,u,phi\n0,0,0\n")
    assert "not a valid course data file" in str(check_step_log(bad, "alice"))


def test_an_incomplete_file_is_named(tmp_path):
    s = specification("alice")
    with connect(rig=variant_rig("alice")) as rig, warnings.catch_warnings():
        warnings.simplefilter("ignore", RigWarning)
        rig.arm(angle_limit=0.01)
        path = rig.step(s["amplitude"], duration=s["duration"], t_step=s["t_step"], path=tmp_path / "x.csv").path
    fb = check_step_log(path, "alice")
    assert not fb and "complete: false" in str(fb)


def test_the_wrong_amplitude_or_time_is_named(tmp_path):
    fb = check_step_log(_step(tmp_path, amplitude=specification("alice")["amplitude"] + 0.5), "alice")
    assert not fb and "V high" in str(fb)
    fb = check_step_log(_step(tmp_path, t_step=0.4), "alice")
    assert not fb and "t_step" in str(fb)


def test_a_neighbours_file_is_not_my_experiment(tmp_path):
    fb = check_step_log(_step(tmp_path, sid="bob"), "alice")
    assert not fb and "V high" in str(fb)


def test_edited_angles_are_named(tmp_path):
    rec = dataio.load(_step(tmp_path))
    rec.columns["phi"] = rec.columns["phi"] * 1.3
    dataio.save(tmp_path / "edited.csv", rec)
    fb = check_step_log(tmp_path / "edited.csv", "alice")
    assert not fb and "do not follow from the input" in str(fb)


def _closed(tmp_path, K=None, name="h2", **change):
    s = dict(cl.specification("alice"), **change)
    with connect(rig=variant_rig("alice", cl.EXERCISE)) as rig:
        return rig.closed_loop(h2().K if K is None else K, duration=s["duration"], name=name,
                               disturbance=s["disturbance"], d_start=s["d_start"],
                               sample_time=s["sample_time"], path=tmp_path / "cl.csv").path


def test_closed_loop_by_path_and_replay_is_exact(tmp_path):
    path = _closed(tmp_path)
    assert cl.check_closed_loop_log(path, "alice")
    rec = dataio.load(path)
    assert np.max(np.abs(cl.replay_u(h2().K, rec) - rec.u)) < 1e-5


def test_another_controller_under_the_h2_name_is_named(tmp_path):
    from pendcon_course.robust.design import hinf_design
    fb = cl.check_closed_loop_log(_closed(tmp_path, K=hinf_design().K), "alice")
    assert not fb and "not what H2 commands" in str(fb)


def test_a_wrong_name_or_disturbance_is_named(tmp_path):
    assert "pass name" in str(cl.check_closed_loop_log(_closed(tmp_path, name="K"), "alice"))
    d = cl.specification("alice")["disturbance"]
    assert "the disturbance is" in str(cl.check_closed_loop_log(_closed(tmp_path, disturbance=d + 1), "alice"))
    assert "does not start" in str(cl.check_closed_loop_log(_closed(tmp_path, d_start=0.05), "alice"))


def test_an_open_loop_file_is_the_wrong_experiment(tmp_path):
    fb = cl.check_closed_loop_log(_step(tmp_path), "alice")
    assert not fb and "asks for 'closed_loop'" in str(fb)
