"""Benchmark: the notch-weight slider of notebook 07, from a slider change to the redrawn PNG.

Each slider (w_s, d_N, w_d) is moved over 8 values after one warm-up call (numba and the caches load
once per session). The wall time of ``explorer.update(...)`` (H-infinity synthesis with the notch W_d,
closed-loop poles on the spring and bar plants, G S_o and T_i, the linear deflection response) plus
``explorer.snapshot_png()`` (one Agg render encoded as PNG, what the widget displays) is measured; the
synthesis alone is reported too. The requirement is under 1 s per change. The machine is shared: the
load average is printed.

Run:  .venv/bin/python benchmarks/bench_notch_slider.py
"""
from __future__ import annotations

import os
import sys
import time

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

from pendcon_course.oscillatory.interactive import NotchExplorer  # noqa: E402

LIMIT_S = 1.0
CASES = [("w_s", np.linspace(11.0, 14.0, 8)), ("d_N", np.linspace(0.1, 0.6, 8)),
         ("w_d", np.geomspace(30.0, 800.0, 8))]


def main() -> int:
    ex = NotchExplorer()
    ex.update()
    ex.snapshot_png()
    print(f"load average: {os.getloadavg()}")
    worst = 0.0
    for key, values in CASES:
        wall, synth = [], []
        for v in values:
            t0 = time.perf_counter()
            status = ex.update(**{key: float(v)})
            ex.snapshot_png()
            wall.append(time.perf_counter() - t0)
            if ex.last is not None:
                synth.append(ex.last["design"].info["seconds"])
            elif not status.startswith("DESIGN FAILED"):
                print(f"unexpected status: {status}")
                return 1
        ex.update(**{key: float(values[len(values) // 2])})
        med = float(np.median(wall))
        worst = max(worst, med)
        print(f"{key:4s}: median {1e3 * med:6.0f} ms, max {1e3 * max(wall):6.0f} ms per change "
              f"(synthesis median {1e3 * float(np.median(synth)) if synth else float('nan'):5.0f} ms)")
    ok = worst <= LIMIT_S
    print(f"{'OK' if ok else 'TOO SLOW'}: worst median {1e3 * worst:.0f} ms (limit {1e3 * LIMIT_S:.0f} ms)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
