"""Benchmark: diagnosing the bundled data set (issue 3: at most 10 s on the course machine).

Run on demand: ``.venv/bin/python benchmarks/bench_diagnose.py``. Prints the wall time of loading and
of the diagnosis (the numba kernel is compiled and cached before the clock starts), and the result.
Never a timed assertion in the tests: timings depend on the machine and its load.
"""
import os
import time

from pendcon_course import dataio
from pendcon_course.identification import diagnose
from pendcon_course.identification.regenerate import bundled_files
from pendcon_course.plant import Plant
from pendcon_course.simulate import simulate


def main(repeat: int = 3) -> None:
    simulate(Plant.nominal(), u=[1.0, 1.0], sample_time=1e-3)  # compile / load the kernel cache
    t0 = time.perf_counter()
    recs = [dataio.load(p) for p in bundled_files()]
    t_load = time.perf_counter() - t0
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        d = diagnose(recs)
        times.append(time.perf_counter() - t0)
    n = sum(len(r) for r in recs)
    print(f"loaded {len(recs)} files ({n} samples) in {t_load:.2f} s")
    print(f"diagnose: best {min(times):.2f} s, median {sorted(times)[len(times) // 2]:.2f} s "
          f"over {repeat} runs (budget 10 s); simulations per candidate fit: {d.n_sim} "
          f"({sum(d.n_sim.values())} in all); load average {os.getloadavg()[0]:.1f}")
    print(f"result: {d.cause} {d.parameters}")


if __name__ == "__main__":
    main()
