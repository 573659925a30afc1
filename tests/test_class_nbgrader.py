"""A sample nbgrader course in a temporary folder: the course's solution notebooks as the source of
one assignment, ``nbgrader generate_assignment`` releases it, one solved and one unsolved submission,
``nbgrader autograde`` grades both, and nbgrader's gradebook holds the expected scores.

The assignment holds ex06_dk_history (a grade cell, 2 points, and a free-text answer, 2 points, graded
by hand) and ex08_record_step (a grade cell, 2 points: the recording is made again on the autograder). The command-line tools run as an instructor
would run them (the venv's ``nbgrader``; its gradebook migrations call ``alembic``, so the venv's bin
folder must be on PATH).

A second course grades the detective under a class secret (the instructor's recordings released with
it; a submission with the truth a student's own machine computes gets no points for the verdict)."""
import os
import shutil
import subprocess
import sys

import nbformat
import pytest

from pendcon_course.exercises.build import ROOT

ASSIGNMENT = "ps06"
NOTEBOOKS = {"ex06_dk_history": 2.0, "ex08_record_step": 2.0}      # auto-graded points
MANUAL = {"ex06_dk_history": 2.0}                               # free-text points


def _course(tmp_path, assignment):
    """(course root, its source folder of ``assignment``): an nbgrader course with the course's config."""
    course = tmp_path / "course"
    src = course / "source" / assignment
    src.mkdir(parents=True)
    (course / "nbgrader_config.py").write_text(
        "c = get_config()\n"
        "c.CourseDirectory.course_id = 'pendcon'\n"
        f"c.CourseDirectory.root = {str(course)!r}\n"
        "c.ExecutePreprocessor.timeout = 300\n")
    return course, src


def _nbgrader(course, *args, **env_extra):
    bindir = os.path.dirname(sys.executable)
    exe = os.path.join(bindir, "nbgrader")
    if not os.path.exists(exe):
        pytest.skip("nbgrader is not installed (it is pinned in environment.txt: make the venv)")
    env = dict(os.environ, PATH=bindir + os.pathsep + os.environ.get("PATH", ""), MPLBACKEND="Agg",
               PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("JUPYTERHUB_USER", None)
    env.update(env_extra)
    out = subprocess.run([exe, *args], cwd=course, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    return out


@pytest.mark.slow
def test_generate_and_autograde_a_sample_course(tmp_path):
    course, src = _course(tmp_path, ASSIGNMENT)
    for nb in NOTEBOOKS:
        shutil.copy(os.path.join(ROOT, "solutions", f"{nb}.ipynb"), src)

    _nbgrader(course, "generate_assignment", ASSIGNMENT, "--force")
    for nb in NOTEBOOKS:
        released = nbformat.read(course / "release" / ASSIGNMENT / f"{nb}.ipynb", as_version=4)
        text = "\n".join(c.source for c in released.cells)
        assert "BEGIN SOLUTION" not in text and "Rubric" not in text
        assert "raise NotImplementedError()" in text                   # nbgrader's stub
        # the submissions: alice hands in the solution with STUDENT_ID left empty (she worked on the
        # hub, under her user name), bob the release untouched with his id typed in
        for student, nbsrc in (("alice", src / f"{nb}.ipynb"), ("bob", course / "release" / ASSIGNMENT / f"{nb}.ipynb")):
            d = course / "submitted" / student / ASSIGNMENT
            d.mkdir(parents=True, exist_ok=True)
            sub = nbformat.read(nbsrc, as_version=4)
            if student == "bob":
                first = next(c for c in sub.cells if c.cell_type == "code")
                first.source = first.source.replace('STUDENT_ID = ""', 'STUDENT_ID = "bob"', 1)
            nbformat.write(sub, d / f"{nb}.ipynb")

    # autograde runs in the instructor's server: an empty id would fall back to *their* hub name
    from pendcon_course.exercises.classroom import fill_student_ids
    filled = {(os.path.basename(p), sid, what) for p, sid, what in fill_student_ids(str(course), ASSIGNMENT)}
    assert filled == {(f"{nb}.ipynb", s, w) for nb in NOTEBOOKS for s, w in (("alice", "filled"), ("bob", "kept"))}
    _nbgrader(course, "autograde", ASSIGNMENT, JUPYTERHUB_USER="instructor")
    graded = nbformat.read(course / "autograded" / "alice" / ASSIGNMENT / "ex08_record_step.ipynb", as_version=4)
    assert next(c for c in graded.cells if c.cell_type == "code").source.startswith("STUDENT_ID = 'alice'")
    assert "recorded step on your rig: PASSED" in str(graded.cells)

    from nbgrader.api import Gradebook
    with Gradebook(f"sqlite:///{course / 'gradebook.db'}") as gb:
        scores = {}
        for student in ("alice", "bob"):
            sub = gb.find_submission(ASSIGNMENT, student)
            for nbsub in sub.notebooks:
                for g in nbsub.grades:
                    scores[(student, nbsub.name, g.name)] = (g.auto_score, g.max_score, g.needs_manual_grade)
    auto = {k: v for k, v in scores.items() if k[2].endswith("_check")}
    assert {(s, nb): v[0] for (s, nb, _), v in auto.items()} == \
        {**{("alice", nb): p for nb, p in NOTEBOOKS.items()}, **{("bob", nb): 0.0 for nb in NOTEBOOKS}}
    assert all(v[1] == NOTEBOOKS[nb] for (_, nb, _), v in auto.items())
    # the free-text answer waits for the instructor; bob's unchanged answer cell scores 0 by itself
    text = {k[0]: v for k, v in scores.items() if k[2] == "ex06_dk_explain"}
    assert text["alice"] == (None, MANUAL["ex06_dk_history"], True)
    assert text["bob"] == (0.0, MANUAL["ex06_dk_history"], False)


def test_fill_ids_command_line(tmp_path, capsys):
    from pendcon_course.exercises.classroom import main
    assert main(["fill-ids", "ps1", "--course", str(tmp_path)]) == 2
    assert "no 'submitted' folder" in capsys.readouterr().err
    d = tmp_path / "submitted" / "carol" / "ps1"
    d.mkdir(parents=True)
    nb = nbformat.read(os.path.join(ROOT, "solutions", "ex08_record_step.ipynb"), as_version=4)
    nbformat.write(nb, d / "ex08_record_step.ipynb")
    assert main(["fill-ids", "ps1", "--course", str(tmp_path)]) == 0
    assert "filled carol" in capsys.readouterr().out
    assert main(["fill-ids", "ps1", "--course", str(tmp_path)]) == 0          # a second run keeps it
    assert "kept carol" in capsys.readouterr().out
    assert main(["fill-ids", "ps2", "--course", str(tmp_path)]) == 2


@pytest.mark.slow
def test_autograde_judges_the_detective_under_the_class_secret(tmp_path, monkeypatch):
    """A class with a secret: the instructor records the cases, a student who hands in the solution gets
    the verdict's points, one who hands in the truth read from the public variant (what their own
    machine computes without the secret) gets none for it; both keep the lock-in's points."""
    from pendcon_course.exercises import ex02_detective as det
    from pendcon_course.exercises import variant as var
    secret = "a class secret for the test"
    for k in (var.SECRET_ENV, var.SECRET_FILE_ENV, det.CASES_ENV, "JUPYTERHUB_USER"):
        monkeypatch.delenv(k, raising=False)

    def truth(sid, keyed):
        if keyed:
            monkeypatch.setenv(var.SECRET_ENV, secret)
        eff = det.variant(sid)[0]
        monkeypatch.delenv(var.SECRET_ENV, raising=False)
        return eff
    cheat = next(f"s{i}" for i in range(40) if truth(f"s{i}", False).cause != truth(f"s{i}", True).cause)
    assignment = "ps02"
    course, src = _course(tmp_path, assignment)
    shutil.copy(os.path.join(ROOT, "solutions", "ex02_detective.ipynb"), src)
    monkeypatch.setenv(var.SECRET_ENV, secret)
    det.write_cases(["alice", cheat], src / "detective_cases")
    monkeypatch.delenv(var.SECRET_ENV)
    _nbgrader(course, "generate_assignment", assignment, "--force")
    assert (course / "release" / assignment / "detective_cases" / "alice").is_dir()
    public = truth(cheat, False)
    for student in ("alice", cheat):
        d = course / "submitted" / student / assignment
        shutil.copytree(course / "release" / assignment / "detective_cases", d / "detective_cases")
        nb = nbformat.read(os.path.join(ROOT, "solutions", "ex02_detective.ipynb"), as_version=4)
        first = next(c for c in nb.cells if c.cell_type == "code")
        first.source = first.source.replace('STUDENT_ID = ""', f'STUDENT_ID = "{student}"', 1)
        if student == cheat:
            cell = next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == "ex02_detective_verdict")
            cell.source = (cell.source + "\n\n\ndef verdict(records):   # the truth read from the public variant\n"
                           f"    return {{'cause': {public.cause!r}, 'parameters': {dict(public.parameters)!r}}}\n")
        nbformat.write(nb, d / "ex02_detective.ipynb")
    _nbgrader(course, "autograde", assignment, PENDCON_CLASS_SECRET=secret, JUPYTERHUB_USER="instructor")

    from nbgrader.api import Gradebook
    with Gradebook(f"sqlite:///{course / 'gradebook.db'}") as gb:
        scores = {(s, g.name): g.auto_score for s in ("alice", cheat)
                  for nbsub in gb.find_submission(assignment, s).notebooks for g in nbsub.grades}
    assert scores[("alice", "ex02_detective_check_verdict")] == 5.0
    assert scores[(cheat, "ex02_detective_check_verdict")] == 0.0
    assert scores[("alice", "ex02_detective_check_table")] == scores[(cheat, "ex02_detective_check_table")] == 3.0
