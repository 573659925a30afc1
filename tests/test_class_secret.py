"""The detective's hidden effect under a class secret: the student's id alone does not give the truth,
the instructor's recordings give the student their data, and the autograde (secret set) judges."""
import os

import pytest

from pendcon_course import dataio
from pendcon_course.exercises import ex02_detective as det
from pendcon_course.exercises import variant as var
from pendcon_course.exercises.build import ROOT, run_notebook
from pendcon_course.exercises.classroom import main

SECRET = "correct horse battery staple"
IDS = [f"s{i}" for i in range(30)]


@pytest.fixture
def no_secret(monkeypatch):
    for k in (var.SECRET_ENV, var.SECRET_FILE_ENV, det.CASES_ENV, "JUPYTERHUB_USER"):
        monkeypatch.delenv(k, raising=False)
    return monkeypatch


def _truths(ids):
    return [det.variant(s)[0] for s in ids]


def test_without_a_secret_the_seed_is_the_public_one(no_secret):
    assert var.class_secret() is None
    assert var.keyed_seed("alice", "x") == var.seed("alice", "x")


def test_the_secret_comes_from_the_environment_or_a_file(no_secret, tmp_path):
    no_secret.setenv(var.SECRET_ENV, SECRET)
    a = var.keyed_seed("alice", "x")
    assert a != var.seed("alice", "x") and a == var.keyed_seed(" Alice", "x")
    no_secret.setenv(var.SECRET_ENV, "another secret")
    assert var.keyed_seed("alice", "x") != a
    no_secret.delenv(var.SECRET_ENV)
    (tmp_path / "secret").write_text(SECRET + "\n")
    no_secret.setenv(var.SECRET_FILE_ENV, str(tmp_path / "secret"))
    assert var.keyed_seed("alice", "x") == a
    no_secret.setenv(var.SECRET_FILE_ENV, str(tmp_path / "missing"))
    with pytest.raises(ValueError, match="missing: the class secret file"):
        var.class_secret()


def test_a_student_without_the_secret_cannot_reproduce_the_truth(no_secret):
    public = _truths(IDS)                      # all a student can compute from their id
    no_secret.setenv(var.SECRET_ENV, SECRET)
    hidden = _truths(IDS)
    # equal only by chance, when both are "none" (1 in 36): any drawn parameter differs
    assert all(p != h for p, h in zip(public, hidden) if h.parameters)
    assert sum(p == h for p, h in zip(public, hidden)) <= 2
    # the cause itself differs for most students (5 in 6 if independent): a student reading the
    # public variant would name the wrong cause
    assert sum(p.cause != h.cause for p, h in zip(public, hidden)) >= 18
    # and a different class's secret gives different truths again
    no_secret.setenv(var.SECRET_ENV, SECRET + "!")
    assert all(a != b for a, b in zip(hidden, _truths(IDS)) if a.parameters)


def _answer(effect):
    return {"cause": effect.cause, "parameters": dict(effect.parameters)}


def _hidden(mp, sid):
    mp.setenv(var.SECRET_ENV, SECRET)
    eff = det.variant(sid)[0]
    mp.delenv(var.SECRET_ENV)
    return eff


def test_autograde_with_the_secret_judges_against_the_hidden_truth(no_secret):
    sid = next(s for s in IDS if det.variant(s)[0].cause != _hidden(no_secret, s).cause)
    public = det.variant(sid)[0]
    no_secret.setenv(var.SECRET_ENV, SECRET)
    hidden = det.variant(sid)[0]
    assert det.check_detective(sid, _answer(hidden))
    fb = det.check_detective(sid, _answer(public))          # the answer read from the public variant
    assert not fb and "is not what this rig hides" in str(fb)


def test_cases_need_the_secret_and_give_the_student_their_data(no_secret, tmp_path, capsys):
    assert main(["detective-cases", "--out", str(tmp_path), "alice"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no class secret" in err
    no_secret.setenv(var.SECRET_ENV, SECRET)
    (tmp_path / "roster.txt").write_text("# class of 2026\nBob\n")
    assert main(["detective-cases", "--out", str(tmp_path / "cases"), "alice", "--roster",
                 str(tmp_path / "roster.txt")]) == 0
    assert sorted(os.listdir(tmp_path / "cases")) == ["alice", "bob"]
    files = sorted(os.listdir(tmp_path / "cases" / "alice"))
    assert len(files) == len(det.CATALOGUE)
    text = "".join(open(tmp_path / "cases" / "alice" / f).read(2000) for f in files)
    assert "synthesized" in text and "seed" not in text and not any(c in text for c in det.CAUSES[:-1])
    # the student's machine: no secret, the instructor's recordings beside the notebook
    no_secret.delenv(var.SECRET_ENV)
    no_secret.setenv(det.CASES_ENV, str(tmp_path / "cases"))
    rig = det.mystery_rig("alice")
    assert isinstance(rig, det.RecordedRig) and len(rig.records()) == len(det.CATALOGUE)
    kind, kw = det.CATALOGUE[5]
    rec = getattr(rig, kind)(**kw)
    ref = dataio.load(tmp_path / "cases" / "alice" / files[5])
    assert (rec.phi == ref.phi).all() and rec.meta["frequency"] == kw["frequency"]
    with pytest.raises(ValueError, match="rig.catalogue lists them"):
        rig.sine(amplitude=5.0, frequency=777.0, sample_time=5e-5, duration=0.1)
    # there the grade cell checks the form only and says who judges
    fb = det.check_detective("alice", {"cause": "delay", "parameters": {"tau": 0.01}})
    assert fb and "instructor" in str(fb)
    assert not det.check_detective("alice", {"cause": "magic"})


def test_the_solution_passes_the_autograde_with_the_secret_and_the_cases(no_secret, tmp_path):
    no_secret.setenv(var.SECRET_ENV, SECRET)
    det.write_cases(["carol"], tmp_path)
    no_secret.setenv(det.CASES_ENV, str(tmp_path))
    shown = run_notebook(os.path.join(ROOT, "solutions", "ex02_detective.ipynb"), "carol")
    assert len(shown) == 2 and all(fb.passed for fb in shown), shown
    assert "the cause is right" in str(shown[1])
