"""Benchmark: ``facts`` (every claim of the paper checked on the course's rig), per section.

One :class:`pendcon_course.facts.FactsContext` per run, so each design and run is made once per run
(as the ``facts`` command does); the first run also pays for the package imports' first use and the
numba kernel load. Prints the wall time per paper section and in total, for two runs.

Run:  .venv/bin/python benchmarks/bench_facts.py
"""
from __future__ import annotations

import os
import time

from pendcon_course.facts import CLAIMS, check
from pendcon_course.facts.context import FactsContext
from pendcon_course.parameters import NOMINAL


def one_run() -> dict:
    ctx = FactsContext(NOMINAL)
    out = {}
    for c in CLAIMS:
        sec = c.id.split(".")[0]
        t = time.perf_counter()
        check(c, ctx)
        out[sec] = out.get(sec, 0.0) + time.perf_counter() - t
    return out


def main(runs: int = 2):
    for i in range(runs):
        t0, c0 = time.perf_counter(), time.process_time()
        per = one_run()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
        print(f"run {i + 1}: {wall:.1f} s wall, {cpu:.1f} s CPU (load {load:.1f}); "
              + ", ".join(f"Sect. {k} {v:.1f} s" for k, v in per.items()), flush=True)


if __name__ == "__main__":
    main()
