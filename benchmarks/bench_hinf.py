"""Benchmark: the course's H-infinity designs, pendcon_course.robust.hinfsyn beside control.hinfsyn.

Each design is the generalized plant of Fig. 4.1 (design model: mechanics + PWM lag + identified
IdHFDyn); ours is timed over several runs (median), python-control's ``hinfsyn`` (SB10AD asked to
bisect down from gamma = 1e100) once, in a child process killed after ``--timeout`` seconds because it
can run for minutes or never return. For each: gamma, the closed-loop norm measured by the frequency
sweep, and the fastest controller pole.

Run:  .venv/bin/python benchmarks/bench_hinf.py [--timeout 60]
"""
from __future__ import annotations

import multiprocessing as mp
import statistics
import sys
import time

import numpy as np

from pendcon_course.robust import hinf_synthesis
from pendcon_course.robust.genplant import generalized_plant
from pendcon_course.robust.lft import closed_loop_matrices
from pendcon_course.robust.norms import hinf_norm_sweep
from pendcon_course.robust.uncertainty import w_delta
from pendcon_course.robust.weights import DEFAULT_WEIGHTS


def designs():
    """name -> (generalized plant, nmeas, ncon)."""
    return {
        "hinf (default weights, 12 states)": (generalized_plant(), 2, 1),
        "hinf, k1 = 4 (performance-heavy)": (generalized_plant(DEFAULT_WEIGHTS.with_(k1=4.0)), 2, 1),
        "hinf, w_N = 3, W_d = 10": (generalized_plant(DEFAULT_WEIGHTS.with_(w_N=3.0, W_d=10.0)), 2, 1),
        "mu plant, D = I (13 states)": (generalized_plant(w_delta=w_delta(0.004)), 2, 1),
    }


def _pc_worker(P, nmeas, ncon, q):
    import control as ct
    t = time.perf_counter()
    try:
        K, CL, gam, _ = ct.hinfsyn(P, nmeas, ncon)
        q.put(("ok", time.perf_counter() - t, float(gam), float(np.max(np.abs(K.poles())))))
    except Exception as exc:  # noqa: BLE001 - report whatever it raised
        q.put(("error", time.perf_counter() - t, str(exc).splitlines()[0][:80], None))


def python_control(P, nmeas, ncon, timeout):
    q = mp.Queue()
    p = mp.Process(target=_pc_worker, args=(P, nmeas, ncon, q))
    p.start()
    p.join(timeout)
    if p.is_alive():
        p.terminate()
        p.join()
        return ("timeout", timeout, None, None)
    return q.get()


def main(timeout: float = 60.0, runs: int = 5):
    rows = []
    for name, (P, nm, nc) in designs().items():
        times = []
        for _ in range(runs):
            r = hinf_synthesis(P, nm, nc)
            times.append(r.seconds)
        A, B, C, D = closed_loop_matrices(P, r.K, nm, nc)
        sweep, _ = hinf_norm_sweep(A, B, C, D)
        fast = float(np.max(np.abs(r.K.poles())))
        pc = python_control(P, nm, nc, timeout)
        row = {"design": name, "ours_s": statistics.median(times), "gamma": r.gamma,
               "gamma_opt": r.gamma_opt, "sweep": sweep, "fastest_pole": fast, "calls": r.calls,
               "pc_status": pc[0], "pc_s": pc[1], "pc_gamma": pc[2], "pc_fastest_pole": pc[3]}
        rows.append(row)
        pcs = (f"{pc[1]:.2f} s, gamma {pc[2]:.4g}, fastest pole {pc[3]:.3g} rad/s" if pc[0] == "ok"
               else f"{pc[0]} after {pc[1]:.1f} s" + (f" ({pc[2]})" if pc[2] else ""))
        print(f"{name:36s} ours {row['ours_s']:.3f} s (median of {runs}, {r.calls} SB10AD calls), "
              f"gamma {r.gamma:.4g} (opt {r.gamma_opt:.4g}), sweep {sweep:.4g}, fastest pole "
              f"{fast:.3g} rad/s | python-control: {pcs}")
    return rows


if __name__ == "__main__":
    to = float(sys.argv[sys.argv.index("--timeout") + 1]) if "--timeout" in sys.argv else 60.0
    main(to)
