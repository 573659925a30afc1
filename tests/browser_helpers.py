"""Driving the course in a real browser: JupyterLab started as ``make lab`` starts it, in a temporary
copy of the course tree, and Debian's chromium driven by Playwright (no browser download: the
system's ``/usr/bin/chromium``). Used by ``tests/test_browser.py`` and ``benchmarks/bench_browser.py``.

Nothing here knows a notebook by name: notebooks are found by glob, explorers by what they show (an
``ipywidgets.Image`` with sliders above it in the same output).
"""
from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
"""Debian's chromium (``apt-get install chromium``; ``.ci/run`` installs it)."""
CHROMIUM_ARGS = ["--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu"]
"""Headless chromium as root in a container: no user-namespace sandbox, /tmp instead of a small
/dev/shm, no GPU."""
COPIED = ("notebooks", "exercises", "solutions")
"""Course folders copied into the temporary tree (the lab writes the working copy next to them)."""
LINKED = ("data", "docs", "README.md")
"""Course files linked into the temporary tree (read only, so the browser sees the whole course)."""
LAB_SETTINGS = {
    # every cell attached to the DOM, so the test sees every output (the default windowing detaches
    # cells outside the viewport)
    "@jupyterlab/notebook-extension/tracker.jupyterlab-settings": {"windowingMode": "none"},
    # no request to the news feed from the test machine
    "@jupyterlab/apputils-extension/notification.jupyterlab-settings": {"fetchNews": "false",
                                                                         "checkForUpdates": False},
}


def browser_missing() -> str | None:
    """Why the browser test cannot run here (None: it can)."""
    if not os.access(CHROMIUM, os.X_OK):
        return (f"{CHROMIUM} not found: the browser test did not run "
                "(apt-get install chromium; .ci/run installs it)")
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "Playwright for Python is not installed (environment.txt pins it): the browser test did not run"
    return None


def free_port() -> int:
    """A TCP port nobody listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def course_tree(dest: Path) -> Path:
    """A temporary course tree at ``dest``: the notebook folders copied, the rest linked."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in COPIED:
        shutil.copytree(REPO / name, dest / name, ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    for name in LINKED:
        if (REPO / name).exists():
            (dest / name).symlink_to(REPO / name)
    return dest


class Lab:
    """JupyterLab started by ``make lab`` on a temporary course tree, a free port and a random token.

    The venv is this interpreter's (``VENV=sys.prefix``, its install stamp taken as up to date with
    ``make -o``), so the test never reinstalls anything. Use as a context manager; ``url(path)`` gives
    the tokenised address of a file in the tree.
    """

    def __init__(self, startup_timeout: float = 180.0):
        self.tmp = Path(tempfile.mkdtemp(prefix="pendcon-lab-"))
        self.root = course_tree(self.tmp / "course")
        self.port, self.token = free_port(), secrets.token_hex(16)
        self.startup_timeout = startup_timeout
        self.proc = None
        self.log_path = self.tmp / "lab.log"

    def _env(self) -> dict:
        env = dict(os.environ)
        settings = self.tmp / "lab-settings"
        for rel, value in LAB_SETTINGS.items():
            f = settings / rel
            f.parent.mkdir(parents=True, exist_ok=True)
            f.write_text(json.dumps(value))
        env.update(JUPYTERLAB_SETTINGS_DIR=str(settings),
                   JUPYTERLAB_WORKSPACES_DIR=str(self.tmp / "lab-workspaces"),
                   PYTHONPATH=os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")]).rstrip(os.pathsep),
                   MPLBACKEND="module://matplotlib_inline.backend_inline", BROWSER="true")
        env.pop("MAKEFLAGS", None)
        env.pop("MFLAGS", None)
        return env

    def __enter__(self):
        venv = sys.prefix
        args = (f"--no-browser --port={self.port} --ServerApp.port_retries=0 --ServerApp.ip=127.0.0.1 "
                f"--IdentityProvider.token={self.token} --LabApp.expose_app_in_browser=True")
        cmd = ["make", "-C", str(REPO), "--no-print-directory", "-o", f"{venv}/.pendcon-installed", "lab",
               f"VENV={venv}", f"LAB_ROOT={self.root}", f"LAB_ARGS={args}"]
        self._log = open(self.log_path, "w")
        self.proc = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT, env=self._env(),
                                     start_new_session=True)
        deadline = time.monotonic() + self.startup_timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"make lab exited with {self.proc.returncode}:\n{self.log()}")
            try:
                with urllib.request.urlopen(self.api("status"), timeout=2) as r:
                    if r.status == 200:
                        return self
            except OSError:
                time.sleep(0.5)
        self.__exit__(None, None, None)
        raise RuntimeError(f"JupyterLab did not answer within {self.startup_timeout:.0f} s:\n{self.log()}")

    def __exit__(self, *exc):
        if self.proc is not None:
            _stop_group(self.proc.pid, reap=self.proc.poll)
            self.proc.wait()
        if getattr(self, "_log", None):
            self._log.close()
        shutil.rmtree(self.tmp, ignore_errors=True)
        return False

    def log(self) -> str:
        try:
            return self.log_path.read_text()[-4000:]
        except OSError:
            return ""

    def api(self, what: str) -> str:
        return f"http://127.0.0.1:{self.port}/api/{what}?token={self.token}"

    def url(self, path: str) -> str:
        # reset: a fresh workspace, so the tabs of notebooks opened before are not restored
        return f"http://127.0.0.1:{self.port}/lab/tree/{path}?token={self.token}&reset"

    def work(self, folder: str, name: str) -> str:
        """The lab path of the working copy of ``folder/name``."""
        return f"work/{folder}/{name}"


def _stop_group(pgid: int, grace_s: float = 20.0, reap=None) -> None:
    """SIGTERM to the whole process group (make, the shell, jupyter-lab, its kernels), then SIGKILL
    to whatever is left after ``grace_s``: make's exit alone does not mean the server stopped."""
    try:
        os.killpg(pgid, signal.SIGTERM)
    except ProcessLookupError:
        return
    deadline = time.monotonic() + grace_s
    while time.monotonic() < deadline:
        if reap is not None:
            reap()                        # a dead but unreaped leader would keep the group alive
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.2)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(pgid, signal.SIGKILL)


def launch(playwright):
    """Headless Debian chromium."""
    return playwright.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)


# ----- one notebook in the page -----

PROMPTS_JS = """() => Array.from(document.querySelectorAll(
    '.jp-NotebookPanel:not(.lm-mod-hidden) .jp-CodeCell .jp-InputArea-prompt')).map(e => e.textContent.trim())"""

ERRORS_JS = """() => {
  const nb = document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden) .jp-Notebook');
  const out = [];
  nb.querySelectorAll('.jp-OutputArea-output').forEach(o => {
    const t = o.innerText || '';
    const mime = o.getAttribute('data-mime-type') || '';
    if (mime === 'application/vnd.jupyter.stderr' && /Traceback|Error|Exception/.test(t)) out.push(t.slice(0, 600));
    if (t.includes('Error displaying widget')) out.push('Error displaying widget: ' + t.slice(0, 300));
  });
  return out;
}"""

RAW_WIDGET_JS = """() => {
  const nb = document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden) .jp-Notebook');
  return Array.from(nb.querySelectorAll('.jp-OutputArea-output')).map(o => o.innerText || '')
    .filter(t => /^(VBox|HBox|Image|HTML)\\(children=|^(VBox|HBox)\\(/.test(t.trim())).map(t => t.slice(0, 120));
}"""

EXPLORERS_JS = """() => {
  const nb = document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden) .jp-Notebook');
  return Array.from(nb.querySelectorAll('.jp-OutputArea-output img.widget-image'))
    .filter(img => img.offsetParent !== null && img.closest('.jp-OutputArea-output').querySelector('.widget-slider, .widget-hslider')).length;
}"""

ARM_SLIDE_JS = """([index, timeout]) => {
  const nb = document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden) .jp-Notebook');
  const imgs = Array.from(nb.querySelectorAll('.jp-OutputArea-output img.widget-image'))
    .filter(img => img.offsetParent !== null && img.closest('.jp-OutputArea-output').querySelector('.widget-slider, .widget-hslider'));
  const img = imgs[index];
  const box = img.closest('.jp-OutputArea-output');
  const slider = box.querySelector('.widget-slider, .widget-hslider');
  const handle = slider.querySelector('.noUi-handle');
  const label = (slider.querySelector('.widget-label') || {}).innerText || '';
  const readout = slider.querySelector('.widget-readout');
  const before = readout ? readout.innerText : '';
  const oldSrc = img.src;
  handle.scrollIntoView({block: 'center'});
  handle.focus();
  let t0 = null;
  handle.addEventListener('keydown', () => { t0 = performance.now(); }, {once: true, capture: true});
  window.__pendconSlide = new Promise(resolve => {
    const timer = setTimeout(() => { obs.disconnect(); resolve({ok: false, label, before,
      after: readout ? readout.innerText : '', ms: null}); }, timeout);
    const obs = new MutationObserver(() => {
      if (img.src === oldSrc || t0 === null) return;
      obs.disconnect();
      const done = () => requestAnimationFrame(() => { clearTimeout(timer);
        resolve({ok: true, label, before, after: readout ? readout.innerText : '', ms: performance.now() - t0}); });
      if (img.complete && img.naturalWidth) done(); else img.addEventListener('load', done, {once: true});
    });
    obs.observe(img, {attributes: true, attributeFilter: ['src']});
  });
  return document.activeElement === handle;
}"""
"""Focus the handle of explorer ``index``'s first slider and arm a promise (``window.__pendconSlide``)
that resolves when the figure's image has been replaced and the new one painted: ``ms`` = key press
(the handle's keydown) to the new image [ms]."""


class NotebookPage:
    """A Playwright page on one notebook of a :class:`Lab`."""

    def __init__(self, browser, lab: Lab, path: str, viewport=(1400, 1000)):
        self.lab, self.path = lab, path
        self.page = browser.new_page(viewport={"width": viewport[0], "height": viewport[1]})
        self.console_errors = []
        self.page.on("console", lambda m: self.console_errors.append(m.text) if m.type == "error" else None)

    def open(self, timeout_ms: float = 180_000) -> None:
        """Load the notebook and wait until it is rendered and its kernel is idle."""
        p = self.page
        p.set_default_timeout(timeout_ms)
        p.goto(self.lab.url(self.path), wait_until="domcontentloaded", timeout=timeout_ms)
        p.wait_for_function(
            """() => { const nb = document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden)');
                 return nb && !nb.querySelector('.jp-Spinner') && nb.querySelectorAll('.jp-Cell').length > 1; }""",
            timeout=timeout_ms)
        self.wait_idle(timeout_ms)

    def wait_idle(self, timeout_ms: float) -> None:
        """Wait until the status bar says the kernel is idle."""
        self.page.wait_for_function(
            """() => Array.from(document.querySelectorAll('.jp-StatusBar-TextItem, .jp-StatusBar-Component'))
                 .some(e => /\\| Idle/.test(e.textContent || ''))""",
            timeout=timeout_ms, polling=200)

    def title_dirty(self) -> bool:
        """JupyterLab's "modified" mark on the notebook's tab."""
        return self.page.evaluate(
            "() => !!document.querySelector('.lm-TabBar-tab.lm-mod-current.jp-mod-dirty')")

    def settles_clean(self, timeout_ms: float = 15_000) -> bool:
        """True if the "modified" mark is off within ``timeout_ms`` of opening (JupyterLab sets it
        for a moment while it loads the model, then compares with the file and clears it; a real
        difference, e.g. another kernelspec, keeps it)."""
        from playwright.sync_api import TimeoutError as PlaywrightTimeout
        try:
            self.page.wait_for_function(
                "() => !document.querySelector('.lm-TabBar-tab.lm-mod-current.jp-mod-dirty')", timeout=timeout_ms)
            return True
        except PlaywrightTimeout:
            return False

    def run_all(self, timeout_ms: float = 600_000) -> float:
        """Run All Cells (the menu's command, through the app object the test server exposes) and wait
        until the command reports the run finished, or every code cell shows an execution count and
        the kernel is idle (the command's promise can be lost when the page's kernel websocket
        reconnects under load); returns the wall time [s]. On a timeout a screenshot is saved next
        to the explorer screenshots and the error says so."""
        p = self.page
        t0 = time.perf_counter()
        p.evaluate("() => { window.__pendconDone = undefined; "
                   "window.jupyterapp.commands.execute('notebook:run-all-cells')"
                   ".then(ok => { window.__pendconDone = {ok}; }, e => { window.__pendconDone = {ok: false, error: String(e)}; }); }")
        done = f"""() => {{
            if (window.__pendconDone !== undefined) return true;
            const pr = ({PROMPTS_JS})();
            const idle = Array.from(document.querySelectorAll('.jp-StatusBar-TextItem, .jp-StatusBar-Component'))
                 .some(e => /\\| Idle/.test(e.textContent || ''));
            return idle && pr.length > 0 && pr.every(t => /\\[\\d+\\]/.test(t)); }}"""
        try:
            p.wait_for_function(done, timeout=timeout_ms, polling=500)
        except Exception:
            shot = Path(os.environ.get("PENDCON_SHOTS") or tempfile.gettempdir()) / "run_all_timeout.png"
            p.screenshot(path=str(shot))
            raise AssertionError(f"{self.path}: Run All did not finish within {timeout_ms / 1e3:.0f} s "
                                 f"(prompts {self.prompts()}; screenshot {shot})")
        self.run_result = p.evaluate("() => window.__pendconDone")
        self.wait_idle(timeout_ms)
        return time.perf_counter() - t0

    def prompts(self) -> list[str]:
        return self.page.evaluate(PROMPTS_JS)

    def errors(self) -> list[str]:
        return self.page.evaluate(ERRORS_JS)

    def raw_widget_text(self) -> list[str]:
        return self.page.evaluate(RAW_WIDGET_JS)

    def explorers(self) -> int:
        return self.page.evaluate(EXPLORERS_JS)

    def wait_explorers(self, n: int, timeout_ms: float = 30_000) -> int:
        """Wait (the widget manager renders saved state a moment after the kernel is ready) until at
        least ``n`` explorers show; returns how many do."""
        from playwright.sync_api import TimeoutError as PlaywrightTimeout
        if n > 0:
            try:
                self.page.wait_for_function(f"() => ({EXPLORERS_JS})() >= {int(n)}", timeout=timeout_ms)
            except PlaywrightTimeout:
                pass
        return self.explorers()

    def explorer_box(self, index: int):
        """A locator of explorer ``index``'s output (the same choice as :data:`EXPLORERS_JS`)."""
        self.page.evaluate(f"""() => {{
            const nb = document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden) .jp-Notebook');
            const imgs = Array.from(nb.querySelectorAll('.jp-OutputArea-output img.widget-image'))
              .filter(img => img.offsetParent !== null && img.closest('.jp-OutputArea-output').querySelector('.widget-slider, .widget-hslider'));
            document.querySelectorAll('[data-pendcon-explorer]').forEach(e => e.removeAttribute('data-pendcon-explorer'));
            imgs[{int(index)}].closest('.jp-OutputArea-output').setAttribute('data-pendcon-explorer', '{int(index)}'); }}""")
        return self.page.locator(f'[data-pendcon-explorer="{int(index)}"]')

    def slide(self, index: int, key: str = "ArrowRight", timeout_ms: float = 30_000) -> dict:
        """Move explorer ``index``'s first slider one step with a real key press; see
        :data:`ARM_SLIDE_JS`."""
        focused = self.page.evaluate(ARM_SLIDE_JS, [index, timeout_ms])
        if not focused:
            raise AssertionError(f"explorer {index}: its slider handle did not take the keyboard focus")
        self.page.keyboard.press(key)
        return self.page.evaluate("() => window.__pendconSlide")

    def screenshot_explorer(self, index: int, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.explorer_box(index).screenshot(path=str(path), timeout=60_000)

    def text(self) -> str:
        return self.page.evaluate(
            "() => document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden) .jp-Notebook').innerText")

    def close(self) -> None:
        self.page.close()


def latency(nbpage: NotebookPage, index: int, n: int = 5) -> dict:
    """Median (and all) of ``n`` key-press-to-new-image times [ms] of explorer ``index``, moving its
    first slider right and left alternately (so it stays near its default)."""
    times, labels = [], None
    for k in range(n):
        r = nbpage.slide(index, "ArrowRight" if k % 2 == 0 else "ArrowLeft")
        if not r["ok"]:
            raise AssertionError(f"explorer {index}: slider {r['label']!r} did not redraw the figure")
        times.append(r["ms"])
        labels = r["label"]
        nbpage.wait_idle(60_000)
    return {"label": labels, "median_ms": statistics.median(times), "all_ms": times}


def working_copy_paths(root: Path) -> list[tuple[str, str]]:
    """(folder, name) of every course notebook the working copy holds, by glob."""
    return [(f, p.name) for f in ("notebooks",) for p in sorted((root / f).glob("*.ipynb"))]
