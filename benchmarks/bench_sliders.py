"""Benchmark: the slider callbacks of notebooks 03 and 04, from a slider change to the redrawn figure.

For each explorer (pole placement: lambda; LQ: r; H2: sigma_w) the slider is moved over 15 values
(after one warm-up call: numba's compiled kernel and the caches are loaded once per session) and
the wall time of ``explorer.update(...)`` (redesign, closed-loop poles on both plants, Nyquist
curve, the 4 s nonlinear 6 V run) plus the redraw is measured, two ways:

* ``canvas``: ``explorer.redraw()``, the blitted redraw of the figure's own canvas (Agg here; the
  same call with ``%matplotlib widget``);
* ``png``: the blitted redraw encoded as PNG (``explorer.snapshot_png()``), what the notebook's
  ``Output`` widget displays with the inline backend;
* ``full``: for comparison, a complete re-render with ``savefig`` (what ``display(fig)`` would cost).

The requirement (issue 4) is a median of 150 ms or less. The machine is shared: the script also
prints the load average, and the CPU time of the process for comparison.

Run:  .venv/bin/python benchmarks/bench_sliders.py
"""
from __future__ import annotations

import io
import os
import sys
import time

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

from pendcon_course.designs.interactive import DesignExplorer  # noqa: E402

LIMIT_MS = 150.0
CASES = [("pole_placement", "lam", np.linspace(0.3, 1.2, 15)),
         ("lq", "r", np.logspace(-5, 0, 15)),
         ("h2", "sigma_w", np.logspace(-10, -4, 15)),
         ("lq", "motor", ["strong", "course"] * 8)]     # notebook 04's motor switch


def bench(kind, key, values, mode):
    ex = DesignExplorer(kind)
    ex.update()
    ex.redraw()
    wall, cpu = [], []
    for v in values:
        t0, c0 = time.perf_counter(), time.process_time()
        ex.update(**{key: v if isinstance(v, str) else float(v)})
        if mode == "canvas":
            ex.redraw()
        elif mode == "full":
            ex.fig.savefig(io.BytesIO(), format="png")
        else:
            ex.snapshot_png()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return 1e3 * np.median(wall), 1e3 * np.median(cpu), 1e3 * np.max(wall)


def main() -> int:
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    worst = 0.0
    for mode in ("canvas", "png", "full"):
        for kind, key, values in CASES:
            med, cpu, mx = bench(kind, key, values, mode)
            if mode != "full":
                worst = max(worst, med)
            print(f"{mode:6s} {kind:15s} slider {key:8s} median {med:6.1f} ms  (cpu {cpu:6.1f} ms, "
                  f"max {mx:6.1f} ms)")
    ok = worst <= LIMIT_MS
    print(f"worst median {worst:.1f} ms: {'OK' if ok else 'ABOVE'} the {LIMIT_MS:.0f} ms requirement")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
