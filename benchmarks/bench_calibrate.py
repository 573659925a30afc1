"""Benchmark: ``calibrate`` on four 10 s records at 400 Hz (issue 10: at most 20 s on the course machine).

Run on demand: ``.venv/bin/python benchmarks/bench_calibrate.py``. A rig is drawn around the course's
(tests/calibration_helpers.py's recipe: torque rig, geared motors, offsets, u2 at the elbow), four
10 s logs at 2.5 ms with jittered time stamps are synthesized and turned into the course's format;
then the wall and CPU time of :func:`pendcon_course.calibration.calibrate` are measured (median of
``repeat`` runs; the numba kernels are compiled and cached before the clock starts). Prints the
load average too: the machine is shared. Never a timed assertion in the tests.
"""
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from pendcon_course.calibration import calibrate, foreign  # noqa: E402
from tests.calibration_helpers import import_foreign, covered, make_draw  # noqa: E402


def main(repeat: int = 3) -> None:
    tmp = tempfile.mkdtemp()
    warm = make_draw("bench_warm", 1, tmp, n_logs=1, duration=6.0)
    calibrate(warm.records, warm.start)                      # compile / load the kernel caches
    d = make_draw("bench", 1, tmp, kind="torque", n_logs=1, duration=1.0)   # the rig and START
    recs = []
    for i in range(4):
        log = foreign.record_log(d.truth, ("bench", 1, i), duration=10.0, sample_time=2.5e-3)
        path = os.path.join(tmp, f"bench_{i}.csv")
        foreign.write_foreign(path, log)
        recs.append(import_foreign(path, log))
    n = sum(len(r) for r in recs)
    from pendcon_course.calibration import fitting
    probe_cpu, orig = [], fitting.uncertainty_model_error

    def timed(*args):          # the model_error's probe: the parameters' spread on a 3 s step
        c = time.process_time()
        out = orig(*args)
        probe_cpu.append(time.process_time() - c)
        return out

    fitting.uncertainty_model_error = timed
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        cal = calibrate(recs, d.start)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    med = sorted(wall)[len(wall) // 2]
    d.records = recs
    cov = covered(cal, d)
    print(f"{len(recs)} records, {n} samples at 400 Hz; load average {os.getloadavg()[0]:.1f}")
    print(f"calibrate: median {med:.2f} s wall (best {min(wall):.2f} s), CPU {sorted(cpu)[len(cpu) // 2]:.2f} s "
          f"over {repeat} runs (budget 20 s); {cal.n_segments} training segments, {cal.iterations} "
          f"Levenberg-Marquardt iterations")
    print(f"truth inside the 95 % intervals: {sum(cov.values())} of {len(cov)}; held-out fit "
          f"{min(cal.fit_after.values()):.3f}-{max(cal.fit_after.values()):.3f} %")
    print(f"model_error written: {cal.model_error:.3g} (held-out {max(cal.model_errors.values()):.3g}, "
          f"parameters' spread {cal.model_error_uncertainty:.3g}); its probe took "
          f"{sorted(probe_cpu)[len(probe_cpu) // 2]:.2f} s CPU of each run")


if __name__ == "__main__":
    main()
