"""Benchmark: the course's H-infinity synthesis beside python-control's ``hinfsyn``, timed the same way.

Both are timed *warm* (one untimed call first, so imports, slycot's first call and caches are out of
the numbers), as the *median of* ``--runs`` calls, with the *same thread policy* (BLAS limited to one
thread by ``threadpoolctl`` around every call of either), on the same generalized plants of Fig. 4.1
(design model: mechanics + PWM lag + identified IdHFDyn). python-control runs in a child process killed
after ``--timeout`` seconds, because its ``hinfsyn`` (SB10AD asked to bisect down from gamma = 1e100)
can run for a long time or never return on badly scaled plants.

What each reaches is reported beside its time: the gamma it returns, the closed-loop H-infinity norm
measured independently by the frequency sweep (:func:`pendcon_course.robust.norms.hinf_norm_sweep`),
and the fastest controller pole. Ours returns its controller at 1.03 x its bisected optimum (no
needlessly fast poles), python-control at SB10AD's own optimum: so both gammas are printed, and ours'
optimum ``gamma_opt`` is the number to compare with python-control's gamma.

Run:  .venv/bin/python benchmarks/bench_hinf.py [--timeout 120] [--runs 5]
"""
from __future__ import annotations

import multiprocessing as mp
import statistics
import sys
import time

import numpy as np

from pendcon_course.robust import hinf_synthesis
from pendcon_course.robust._threads import single_thread
from pendcon_course.robust.genplant import generalized_plant
from pendcon_course.robust.lft import closed_loop_matrices
from pendcon_course.robust.norms import hinf_norm_sweep
from pendcon_course.robust.uncertainty import w_delta
from pendcon_course.robust.weights import DEFAULT_WEIGHTS


def designs():
    """name -> (generalized plant, nmeas, ncon)."""
    return {
        "hinf (default weights)": (generalized_plant(), 2, 1),
        "hinf, k1 = 4 (performance-heavy)": (generalized_plant(DEFAULT_WEIGHTS.with_(k1=4.0)), 2, 1),
        "hinf, w_N = 3, W_d = 10": (generalized_plant(DEFAULT_WEIGHTS.with_(w_N=3.0, W_d=10.0)), 2, 1),
        "mu plant, D = I": (generalized_plant(w_delta=w_delta(0.004)), 2, 1),
    }


def _reach(P, K, nmeas, ncon):
    """(sweep-verified closed-loop norm, fastest controller pole [rad/s]); norm inf if unstable."""
    A, B, C, D = closed_loop_matrices(P, K, nmeas, ncon)
    if np.max(np.linalg.eigvals(A).real) >= 0:
        norm = float("inf")
    else:
        norm = float(hinf_norm_sweep(A, B, C, D)[0])
    poles = K.poles() if K.nstates else np.zeros(0)
    return norm, float(np.max(np.abs(poles))) if poles.size else 0.0


def _pc_worker(P, nmeas, ncon, runs, q):
    import control as ct
    try:
        with single_thread():
            ct.hinfsyn(P, nmeas, ncon)                      # warm-up, untimed
        times = []
        for _ in range(runs):
            with single_thread():
                t = time.perf_counter()
                K, _, gam, _ = ct.hinfsyn(P, nmeas, ncon)
                times.append(time.perf_counter() - t)
        norm, fast = _reach(P, K, nmeas, ncon)
        q.put(("ok", statistics.median(times), float(gam), norm, fast))
    except Exception as exc:  # noqa: BLE001 - report whatever it raised
        q.put(("error", None, str(exc).splitlines()[0][:80], None, None))


def python_control(P, nmeas, ncon, runs, timeout):
    """("ok" | "error" | "timeout", median s, gamma, sweep norm, fastest pole)."""
    q = mp.Queue()
    p = mp.Process(target=_pc_worker, args=(P, nmeas, ncon, runs, q))
    t0 = time.perf_counter()
    p.start()
    p.join(timeout)
    if p.is_alive():
        p.terminate()
        p.join()
        return ("timeout", time.perf_counter() - t0, None, None, None)
    return q.get()


def ours(P, nmeas, ncon, runs):
    """(median s, HinfResult, sweep norm, fastest pole): warm, single-threaded like python-control."""
    with single_thread():
        hinf_synthesis(P, nmeas, ncon)                      # warm-up, untimed
    times = []
    for _ in range(runs):
        with single_thread():
            t = time.perf_counter()
            r = hinf_synthesis(P, nmeas, ncon)
            times.append(time.perf_counter() - t)
    norm, fast = _reach(P, r.K, nmeas, ncon)
    return statistics.median(times), r, norm, fast


def main(timeout: float = 120.0, runs: int = 5):
    rows = []
    for name, (P, nm, nc) in designs().items():
        t_ours, r, norm, fast = ours(P, nm, nc, runs)
        pc = python_control(P, nm, nc, runs, timeout)
        row = {"design": name, "states": P.nstates, "ours_s": t_ours, "gamma": r.gamma,
               "gamma_opt": r.gamma_opt, "sweep": norm, "fastest_pole": fast, "calls": r.calls,
               "pc_status": pc[0], "pc_s": pc[1], "pc_gamma": pc[2], "pc_sweep": pc[3], "pc_fastest_pole": pc[4]}
        rows.append(row)
        if pc[0] == "ok":
            pcs = (f"{pc[1]:.3f} s, gamma {pc[2]:.4g}, sweep {pc[3]:.4g}, fastest pole {pc[4]:.3g} rad/s")
        elif pc[0] == "timeout":
            pcs = f"timeout after {pc[1]:.0f} s"
        else:
            pcs = f"error: {pc[2]}"
        print(f"{name:34s} ({P.nstates} states) ours {t_ours:.3f} s ({r.calls} SB10AD calls), gamma "
              f"{r.gamma:.4g} (opt {r.gamma_opt:.4g}), sweep {norm:.4g}, fastest pole {fast:.3g} rad/s | "
              f"python-control: {pcs}   [warm median of {runs}, one BLAS thread each]", flush=True)
    return rows


if __name__ == "__main__":
    to = float(sys.argv[sys.argv.index("--timeout") + 1]) if "--timeout" in sys.argv else 120.0
    n = int(sys.argv[sys.argv.index("--runs") + 1]) if "--runs" in sys.argv else 5
    main(to, n)
