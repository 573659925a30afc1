"""The student's working copy (make lab, make reset-notebook): made once, never overwritten, one
notebook restorable, the course's copies served read-only."""
import asyncio
import json
import shutil
from pathlib import Path

import pytest

from pendcon_course import workcopy

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def tree(tmp_path):
    for folder in ("notebooks", "exercises"):
        (tmp_path / folder).mkdir()
        for p in sorted((REPO / folder).glob("*.ipynb"))[:2]:
            shutil.copy(p, tmp_path / folder / p.name)
    return tmp_path


def test_ensure_copies_by_glob_sets_the_kernelspec_and_never_overwrites(tree):
    made = workcopy.ensure(tree)
    want = sorted(p.name for f in ("notebooks", "exercises") for p in (tree / f).glob("*.ipynb"))
    assert sorted(p.name for p in made) == want
    copy = made[0]
    assert json.loads(copy.read_text())["metadata"]["kernelspec"] == workcopy.KERNELSPEC
    copy.write_text("the student's work")
    (tree / "notebooks" / "09_new.ipynb").write_bytes((tree / "notebooks" / made[0].name).read_bytes())
    again = workcopy.ensure(tree)
    assert [p.name for p in again] == ["09_new.ipynb"]          # a new course notebook is added
    assert copy.read_text() == "the student's work"              # the student's file is kept


def test_reset_restores_one_notebook_and_keeps_the_students_version(tree):
    workcopy.ensure(tree)
    name = sorted((tree / "notebooks").glob("*.ipynb"))[0].name
    copy = tree / "work" / "notebooks" / name
    copy.write_text("mine")
    dst, backup = workcopy.reset(tree, name[:2])
    assert dst == copy and json.loads(copy.read_text())["cells"]
    assert backup.read_text() == "mine"
    with pytest.raises(ValueError, match="no course notebook"):
        workcopy.reset(tree, "zz")
    assert workcopy.main(["--root", str(tree), "reset", "zz"]) == 2


def test_contents_manager_serves_course_notebooks_read_only(tree):
    pytest.importorskip("jupyter_server")
    from tornado.web import HTTPError
    workcopy.ensure(tree)
    cm = workcopy.CourseContentsManager(root_dir=str(tree))
    name = sorted((tree / "notebooks").glob("*.ipynb"))[0].name

    async def go():
        course = await cm.get(f"notebooks/{name}")
        mine = await cm.get(f"work/notebooks/{name}")
        listing = await cm.get("notebooks")
        assert course["writable"] is False and mine["writable"] is True
        assert all(not i["writable"] for i in listing["content"] if i["name"].endswith(".ipynb"))
        with pytest.raises(HTTPError) as e:
            await cm.save(course, f"notebooks/{name}")
        assert e.value.status_code == 403 and "work/notebooks/" in e.value.log_message
        await cm.save(mine, f"work/notebooks/{name}")           # the working copy saves
        with pytest.raises(HTTPError):
            await cm.delete_file(f"notebooks/{name}")

    asyncio.run(go())
