"""Benchmark: slider to redrawn figure as the student sees it, in Debian's headless chromium.

JupyterLab is started as ``make lab`` starts it (``tests/browser_helpers.py``: a temporary course
tree, a free port, a token). Every notebook with an explorer (an ``ipywidgets.Image`` with sliders)
is run; then each explorer's first slider is moved with the keyboard, right and left alternately,
``REPEATS`` times, and the time from the key press (the handle's keydown) to the new image painted
(``img`` load plus one animation frame) is taken; the median is compared with the issue's targets.

To show where the time goes, the same callbacks are also timed in this process (no browser): the
computation, the PNG (blitted redraw and encoding) and the PNG's size. Browser minus in-process is
what the widget traffic (kernel -> server -> websocket -> widget manager), the image decode and the
paint cost.

Run:  .venv/bin/python benchmarks/bench_browser.py        (needs /usr/bin/chromium and Playwright)
"""
from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.browser_helpers import Lab, NotebookPage, browser_missing, latency, launch  # noqa: E402

REPEATS = 5
TARGETS_MS = {"pole placement": 150, "LQ": 150, "H2": 150, "H-infinity": 300, "mu": 300, "spring": 300}
EXPLORERS = [("03_pole_placement.ipynb", 0, "pole placement"), ("04_lq_h2.ipynb", 0, "LQ"),
             ("04_lq_h2.ipynb", 1, "H2"), ("05_hinf.ipynb", 0, "H-infinity"), ("06_mu.ipynb", 0, "mu"),
             ("07_spring.ipynb", 0, "spring")]


def in_process() -> dict:
    """Callback time [ms] (median of REPEATS) split into compute and PNG, and the PNG size [kB]."""
    import matplotlib
    matplotlib.use("Agg")
    import numpy as np
    from pendcon_course.designs.interactive import DesignExplorer
    from pendcon_course.oscillatory.interactive import NotchExplorer
    from pendcon_course.robust.design import hinf_design, mu_design
    from pendcon_course.robust.interactive import (HinfFigure, MuFigure, hinf_update,
                                                   mu_analysis_update)
    from pendcon_course.robust.weights import DEFAULT_WEIGHTS

    def timed(compute, png, values):
        c, p, size = [], [], []
        compute(values[0]); png()             # warm-up (numba, caches)
        for v in values[1:REPEATS + 1]:
            t0 = time.perf_counter(); compute(v); t1 = time.perf_counter(); b = png(); t2 = time.perf_counter()
            c.append(1e3 * (t1 - t0)); p.append(1e3 * (t2 - t1)); size.append(len(b) / 1e3)
        return {"compute_ms": statistics.median(c), "png_ms": statistics.median(p),
                "png_kB": statistics.median(size)}

    out = {}
    for kind, name, key, vals in (("pole_placement", "pole placement", "lam", [0.5, 0.52, 0.5, 0.52, 0.5, 0.52]),
                                  ("lq", "LQ", "r", list(np.logspace(-3, -2.5, 6))),
                                  ("h2", "H2", "sigma_w", list(np.logspace(-7.5, -7, 6)))):
        ex = DesignExplorer(kind)
        out[name] = timed(lambda v, ex=ex, key=key: ex.update(**{key: v}), ex.snapshot_png, vals)
    fig = HinfFigure(hinf_update())
    holder = {}
    out["H-infinity"] = timed(lambda v: holder.update(v=hinf_update(k1=v)) or fig.show(holder["v"]),
                              fig.png, list(np.logspace(2.6, 2.65, 6)))
    ctrl = {"H-infinity": hinf_design().K, "mu": mu_design(DEFAULT_WEIGHTS, T_A=0.004).K}
    mfig = MuFigure()
    out["mu"] = timed(lambda v: mfig.show(mu_analysis_update(ctrl, DEFAULT_WEIGHTS.with_(k1=v), 0.004)),
                      mfig.png, list(np.logspace(2.6, 2.65, 6)))
    ne = NotchExplorer()
    out["spring"] = timed(lambda v: ne.update(w_s=v), ne.snapshot_png, [12.6, 12.7, 12.6, 12.7, 12.6, 12.7])
    return out


def in_browser() -> dict:
    from playwright.sync_api import sync_playwright
    res = {}
    with Lab() as lab, sync_playwright() as p:
        browser = launch(p)
        pages = {}
        for nb, index, name in EXPLORERS:
            if nb not in pages:
                pages[nb] = NotebookPage(browser, lab, lab.work("notebooks", nb))
                pages[nb].open()
                pages[nb].run_all()
            res[name] = latency(pages[nb], index, REPEATS)
        browser.close()
    return res


def main() -> int:
    why = browser_missing()
    if why:
        print(f"bench_browser: skipped: {why}")
        return 0
    load = os.getloadavg()[0]
    kernel = in_process()
    browser = in_browser()
    print(f"load average {load:.2f} before, {os.getloadavg()[0]:.2f} after; median of {REPEATS}")
    print(f"{'explorer':15s} {'slider':>18s} {'browser ms':>11s} {'target':>7s} {'compute':>8s} "
          f"{'png':>6s} {'PNG kB':>7s} {'rest':>6s}  all browser ms")
    ok = True
    for name, b in browser.items():
        k = kernel[name]
        rest = b["median_ms"] - k["compute_ms"] - k["png_ms"]
        met = b["median_ms"] <= TARGETS_MS[name]
        ok &= met
        print(f"{name:15s} {' '.join(b['label'].split())[:18]:>18s} {b['median_ms']:11.0f} {TARGETS_MS[name]:7d} "
              f"{k['compute_ms']:8.0f} {k['png_ms']:6.0f} {k['png_kB']:7.0f} {rest:6.0f}  "
              + " ".join(f"{t:.0f}" for t in b["all_ms"]) + ("" if met else "   (target missed)"))
    print("all targets met" if ok else "some targets missed (see above)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
