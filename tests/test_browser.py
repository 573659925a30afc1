"""The course as a student meets it: JupyterLab started by ``make lab`` (in a temporary copy of the
course tree, on a free port with a token), driven in Debian's headless chromium by Playwright.

For every course notebook (by glob, so new ones are included): its working copy opens without being
marked modified and shows each explorer's saved picture (no raw ``VBox(...)`` text); Run All runs
every cell without an error output or "Error displaying widget"; each explorer's first slider, moved
one step with the keyboard, changes the readout and replaces the figure. One exercise is run and its
grader's feedback must appear. The course's own notebooks stay byte-identical.

Skipped, with the reason printed (``make test`` passes ``-rs``), when ``/usr/bin/chromium`` or
Playwright is missing; ``.ci/run`` installs chromium. Screenshots of each explorer before and after
the slider move go to ``$PENDCON_SHOTS`` (default: a temporary folder). Latencies are measured by
``benchmarks/bench_browser.py``, not here.
"""
from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import pytest

from .browser_helpers import REPO, Lab, NotebookPage, browser_missing, launch

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("browser")]

NOTEBOOKS = sorted(p.name for p in (REPO / "notebooks").glob("*.ipynb"))
MIN_EXPLORERS = {"03_pole_placement.ipynb": 1, "04_lq_h2.ipynb": 2, "05_hinf.ipynb": 1, "06_mu.ipynb": 1,
                 "07_spring.ipynb": 1}
"""Explorers (figure + sliders) each notebook must show at least (others: any number)."""
DK_BUTTON = {"06_mu.ipynb"}
"""Notebooks that must have the D-K button."""
SHOTS = Path(os.environ.get("PENDCON_SHOTS") or tempfile.mkdtemp(prefix="pendcon-shots-"))

_missing = browser_missing()


def _digest(folder: str) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted((REPO / folder).glob("*.ipynb"))}


@pytest.fixture(scope="module")
def lab():
    if _missing:
        pytest.skip(_missing)
    before = {f: _digest(f) for f in ("notebooks", "exercises")}
    with Lab() as server:
        yield server
    assert {f: _digest(f) for f in ("notebooks", "exercises")} == before, "a course notebook was modified"


@pytest.fixture(scope="module")
def browser(lab):
    from playwright.sync_api import sync_playwright
    with sync_playwright() as p:
        b = launch(p)
        yield b
        b.close()


def test_chromium_and_playwright_present():
    """Says in the test report, not only in a skip, whether the browser test ran on this machine."""
    if _missing:
        pytest.skip(_missing)


def test_lab_serves_the_course_tree_and_protects_the_course_copies(lab):
    import json
    import urllib.request
    with urllib.request.urlopen(lab.api("contents/")) as r:
        top = {item["name"] for item in json.load(r)["content"]}
    assert {"notebooks", "exercises", "solutions", "data", "docs", "work"} <= top
    with urllib.request.urlopen(lab.api(f"contents/notebooks/{NOTEBOOKS[0]}")) as r:
        assert json.load(r)["writable"] is False
    with urllib.request.urlopen(lab.api(f"contents/work/notebooks/{NOTEBOOKS[0]}")) as r:
        assert json.load(r)["writable"] is True
    req = urllib.request.Request(lab.api(f"contents/notebooks/{NOTEBOOKS[0]}"), method="PUT",
                                 data=b'{"type": "file", "format": "text", "content": "x"}')
    with pytest.raises(urllib.error.HTTPError) as e:
        urllib.request.urlopen(req)
    assert e.value.code == 403
    assert sorted(p.name for p in (lab.root / "work" / "notebooks").glob("*.ipynb")) == NOTEBOOKS


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_runs_in_the_browser_and_its_explorers_respond(lab, browser, name):
    nb = NotebookPage(browser, lab, lab.work("notebooks", name))
    try:
        nb.open()
        # a never-run notebook: saved pictures, no raw widget text, not marked modified
        saved = nb.wait_explorers(MIN_EXPLORERS.get(name, 0))
        assert nb.raw_widget_text() == [], f"{name}: widget cells show raw text before running"
        assert saved >= MIN_EXPLORERS.get(name, 0), f"{name}: {saved} saved explorer pictures"
        assert nb.settles_clean(), f"{name}: marked modified on opening (kernelspec?)"
        nb.run_all()
        prompts = nb.prompts()
        assert prompts and all(p.strip("[]: ").isdigit() for p in prompts), f"{name}: not all cells ran: {prompts}"
        assert nb.errors() == [], f"{name}: error output"
        n = nb.wait_explorers(MIN_EXPLORERS.get(name, 0))
        assert n >= MIN_EXPLORERS.get(name, 0), f"{name}: {n} explorers after running"
        stem = name.removesuffix(".ipynb")
        for i in range(n):
            nb.screenshot_explorer(i, SHOTS / f"{stem}_explorer{i}_before.png")
            r = nb.slide(i)
            assert r["ok"], f"{name}: explorer {i} ({r['label']}): the figure did not change"
            assert r["after"] != r["before"], f"{name}: explorer {i}: the readout did not move"
            nb.wait_idle(120_000)
            nb.screenshot_explorer(i, SHOTS / f"{stem}_explorer{i}_after.png")
        assert nb.errors() == [], f"{name}: error output after moving the sliders"
        current = ".jp-NotebookPanel:not(.lm-mod-hidden) .jp-Notebook"
        button = nb.page.locator(f"{current} button", has_text="run D-K iteration")
        assert button.count() or name not in DK_BUTTON, f"{name}: no D-K button"
        if button.count():
            # the D-K button shows each iteration while the iteration is still running
            button.first.click()
            # one moment at which the button still says "running" and the explorer's log already
            # shows iteration 1 (the notebook's own D-K cell above prints the same words: not used)
            box = f"document.querySelector('{current}').querySelector('.jp-OutputArea-output:has(button.widget-button)')"
            nb.page.wait_for_function(
                f"() => {{ const b = {box}; return b && b.querySelector('button.widget-button').innerText.includes('running')"
                f" && b.innerText.includes('D-K iteration 1:'); }}", timeout=240_000, polling=100)
            nb.page.wait_for_function(f"() => {box}.innerText.includes('done: peak mu')", timeout=300_000)
            nb.wait_idle(120_000)
            assert nb.errors() == [], f"{name}: error output after the D-K run"
    finally:
        nb.close()


def test_exercise_gives_feedback_in_the_browser(lab, browser):
    name = sorted(p.name for p in (REPO / "exercises").glob("*.ipynb"))[-1]
    nb = NotebookPage(browser, lab, lab.work("exercises", name))
    try:
        nb.open()
        nb.run_all()
        text = nb.text()
        assert "NOT YET" in text and "your function still raises NotImplementedError" in text, text[-800:]
        # a grade cell that is not yet passed raises (nbgrader scores it 0): its error output must be
        # the grader's feedback itself, never a Python traceback
        errors = nb.errors()
        assert errors and all("NOT YET" in e and "Traceback" not in e for e in errors), errors
    finally:
        nb.close()
