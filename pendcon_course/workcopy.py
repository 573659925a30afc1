"""The student's working copy of the course notebooks, and the JupyterLab contents manager that keeps
the course's own copies pristine.

``make lab`` serves the whole repository (docs, data, exercises, solutions) but a student runs and
edits the notebooks in ``work/`` (git-ignored): ``work/notebooks/`` holds a copy of every
``notebooks/*.ipynb`` and ``work/exercises/`` one of every ``exercises/*.ipynb``, made on the first
run and never overwritten afterwards (new course notebooks are added, the student's files are kept).
``make reset-notebook NB=03`` puts the course's version of one notebook back (the student's version
moves to ``work/.backup/``). Each new copy is signed as trusted (it is the course's own file), so its
saved widget state shows a static picture of each explorer before anything runs.

:class:`CourseContentsManager` (the Jupyter server's file manager, given by ``make lab``) reports
the course's notebooks under ``notebooks/``, ``exercises/`` and ``solutions/`` as read-only and refuses
to save them, with a message naming the working copy: JupyterLab then neither autosaves them nor
marks them modified, so ``git status`` stays clean however long the lab is open.

Command line (what the Makefile calls)::

    python -m pendcon_course.workcopy ensure [--root DIR]
    python -m pendcon_course.workcopy reset NB [--root DIR]
"""
from __future__ import annotations

import argparse
import shutil
import sys
import time
from pathlib import Path

__all__ = ["WORK_DIR", "SOURCES", "PROTECTED", "KERNELSPEC", "ensure", "reset", "find_source",
           "CourseContentsManager", "main"]

WORK_DIR = "work"
"""The working copy's folder, relative to the repository root (git-ignored)."""
SOURCES = ("notebooks", "exercises")
"""Course folders copied into the working copy (every ``*.ipynb`` in each, by glob)."""
PROTECTED = ("notebooks", "exercises", "solutions")
"""Course folders whose notebooks the lab serves read-only."""
KERNELSPEC = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"}
"""The kernelspec metadata the pinned ipykernel installs (``python3``, "Python 3 (ipykernel)"):
a notebook saying otherwise is marked modified by JupyterLab the moment it opens."""


def _sources(root: Path):
    for folder in SOURCES:
        for src in sorted((root / folder).glob("*.ipynb")):
            yield folder, src


def _copy(src: Path, dst: Path) -> None:
    """Copy a course notebook, its kernelspec set to :data:`KERNELSPEC`, and sign it as trusted."""
    import nbformat
    from nbformat.sign import NotebookNotary
    nb = nbformat.read(src, as_version=4)
    nb.metadata["kernelspec"] = dict(KERNELSPEC)
    dst.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, dst)
    NotebookNotary().sign(nb)


def ensure(root: str | Path = ".") -> list[Path]:
    """Create the missing working copies under ``root/work`` (never touching existing ones); returns
    the files created."""
    root = Path(root).resolve()
    made = []
    for folder, src in _sources(root):
        dst = root / WORK_DIR / folder / src.name
        if not dst.exists():
            _copy(src, dst)
            made.append(dst)
    return made


def find_source(root: str | Path, name: str) -> tuple[str, Path]:
    """The course notebook ``name`` stands for: a file name, a stem or a unique prefix (``03``,
    ``ex01``); raises ValueError (one line) when none or several match."""
    root = Path(root).resolve()
    key = Path(name).name.removesuffix(".ipynb")
    hits = [(f, s) for f, s in _sources(root) if s.stem == key]
    if not hits:
        hits = [(f, s) for f, s in _sources(root) if s.stem.startswith(key)]
    if len(hits) != 1:
        known = ", ".join(s.stem for _, s in _sources(root))
        what = "no course notebook" if not hits else "several course notebooks"
        raise ValueError(f"{what} match {name!r}: give one of {known}")
    return hits[0]


def reset(root: str | Path, name: str) -> tuple[Path, Path | None]:
    """Put the course's version of notebook ``name`` back into the working copy. The student's
    version, if any, is moved to ``work/.backup/NAME-YYYYmmdd-HHMMSS.ipynb``. Returns (copy, backup)."""
    root = Path(root).resolve()
    folder, src = find_source(root, name)
    dst = root / WORK_DIR / folder / src.name
    backup = None
    if dst.exists():
        backup = root / WORK_DIR / ".backup" / f"{src.stem}-{time.strftime('%Y%m%d-%H%M%S')}.ipynb"
        backup.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(str(dst), backup)
    _copy(src, dst)
    return dst, backup


def _protected(path: str) -> bool:
    parts = Path(path.strip("/")).parts
    return len(parts) >= 2 and parts[0] in PROTECTED and parts[-1].endswith(".ipynb")


try:
    from jupyter_server.services.contents.largefilemanager import AsyncLargeFileManager as _Base
except ImportError:  # pragma: no cover - without Jupyter there is no lab to protect
    _Base = object


class CourseContentsManager(_Base):
    """The Jupyter server's file manager with the course notebooks read-only (see the module
    docstring); everything else (the working copy, the student's own files) is untouched."""

    async def get(self, path, content=True, type=None, format=None, **kw):  # noqa: A002 - server API
        model = await super().get(path, content=content, type=type, format=format, **kw)
        if _protected(path):
            model["writable"] = False
        elif model.get("type") == "directory" and model.get("content"):
            for item in model["content"]:
                if _protected(item["path"]):
                    item["writable"] = False
        return model

    def _refuse(self, path):
        from tornado.web import HTTPError
        copy = f"{WORK_DIR}/{path.strip('/')}"
        raise HTTPError(403, f"{path} is the course's own copy and stays unchanged: work in {copy} "
                             "(make lab creates it; make reset-notebook NB=... restores it)")

    async def save(self, model, path=""):
        if _protected(path):
            self._refuse(path)
        return await super().save(model, path)

    async def delete_file(self, path):
        if _protected(path):
            self._refuse(path)
        return await super().delete_file(path)

    async def rename_file(self, old_path, new_path):
        if _protected(old_path) or _protected(new_path):
            self._refuse(old_path if _protected(old_path) else new_path)
        return await super().rename_file(old_path, new_path)


def main(argv=None) -> int:
    """``ensure`` or ``reset NB``; a bad notebook name is one line on stderr and exit 2."""
    ap = argparse.ArgumentParser(prog="python -m pendcon_course.workcopy",
                                 description="The student's working copy of the course notebooks (work/).")
    ap.add_argument("--root", default=".", help="repository root (default: .)")
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("ensure", help="create the missing copies, never overwrite the student's")
    r = sub.add_parser("reset", help="put the course's version of one notebook back")
    r.add_argument("nb", help="notebook name, stem or unique prefix (03, 05_hinf, ex01)")
    args = ap.parse_args(argv)
    if args.cmd == "ensure":
        made = ensure(args.root)
        if made:
            print(f"working copy: {len(made)} notebook(s) copied into {WORK_DIR}/ "
                  "(yours from now on; the course's own copies stay read-only)")
        return 0
    try:
        dst, backup = reset(args.root, args.nb)
    except ValueError as exc:
        print(f"reset-notebook: {exc}", file=sys.stderr)
        return 2
    print(f"{dst.relative_to(Path(args.root).resolve())}: the course's version restored"
          + (f"; yours is kept as {backup.relative_to(Path(args.root).resolve())}" if backup else ""))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
