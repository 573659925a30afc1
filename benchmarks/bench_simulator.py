"""Benchmark: the compiled simulator against python-control's ``input_output_response``.

The loop: the nonlinear pendulum with friction, the actuator chain with the IdHFDyn (2600 rad/s) and
the +-10 V limit, and a pole-placement controller (lambda = 0.5, gamma = 0.05) rejecting a 2 V input
disturbance from an initial offset (the limit is hit). Accuracy of both is measured against the same
tight reference (solve_ivp DOP853, rtol 1e-10) over the same run.

The mechanics in every route are the same equations: the kernel's (``pendcon_course.equations``),
python-control's through ``mechanics.rhs`` (a wrapper of the same compiled function), and the
reference's from the sympy derivation (``pendcon_course.symbolic``).

Run: ``.venv/bin/python benchmarks/bench_simulator.py`` (about two minutes on a quiet machine).
Results go in docs/benchmarks.md.
"""
from __future__ import annotations

import os
import sys
import time

import control as ct
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from pendcon_course import mechanics as mech  # noqa: E402
from pendcon_course.actuator import chain_lti  # noqa: E402
from pendcon_course.plant import Plant  # noqa: E402
from pendcon_course.reference import reference_simulate  # noqa: E402
from pendcon_course.simulate import simulate  # noqa: E402
from tests.conftest import make_state_feedback_controller  # noqa: E402

X0 = np.array([np.pi + 0.05, 0.0, np.pi + 0.02, 0.0])
D = 2.0  # [V]


def python_control_loop(plant: Plant, K: ct.StateSpace) -> ct.InterconnectedSystem:
    """The same closed loop built from python-control systems with named signals."""
    p = plant.params
    mechanics = ct.nlsys(lambda t, x, u, prm: mech.rhs(x, p.k * u[0], p, plant.config),
                         lambda t, x, u, prm: np.array([x[2] - x[0], x[0] - np.pi]),
                         inputs=["u_eff"], outputs=["delta", "phi"], states=4, name="mechanics")
    chain = chain_lti(plant.actuator)
    chain = ct.ss(chain.A, chain.B, chain.C, chain.D, inputs=["u_amp"], outputs=["u_eff"], name="chain")
    umax = plant.actuator.u_max
    limit = ct.nlsys(None, lambda t, x, u, prm: np.clip(u[0] + D, -umax, umax), inputs=["u_c"],
                     outputs=["u_amp"], name="limit")
    Kn = ct.ss(K.A, K.B, K.C, K.D, inputs=["delta", "phi"], outputs=["u_c"], name="K")
    return ct.interconnect([mechanics, chain, limit, Kn], inputs=[], outputs=["delta", "phi"])


def main(t_final: float = 10.0) -> None:
    K = make_state_feedback_controller(0.5, 0.05)
    plant = Plant.extended()
    # warm-up (numba compiles once, cached on disk afterwards)
    simulate(plant, controller=K, t_final=0.1, sample_time=1e-3, x0=X0, disturbance=D)
    runs, cpu = [], []
    for _ in range(5):
        t0, c0 = time.perf_counter(), time.process_time()
        r30 = simulate(plant, controller=K, t_final=30.0, sample_time=1e-3, x0=X0, disturbance=D)
        runs.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    t30 = float(np.median(runs))
    print(f"ours: 30 s closed loop (IdHFDyn, limit, friction): median {t30:.3f} s over 5 runs "
          f"= {30.0 / t30:.0f}x real time (step {r30.h * 1e6:.0f} us); CPU time median "
          f"{float(np.median(cpu)):.3f} s; load average {os.getloadavg()[0]:.1f}")

    t0 = time.perf_counter()
    r = simulate(plant, controller=K, t_final=t_final, sample_time=1e-3, x0=X0, disturbance=D)
    t_ours = time.perf_counter() - t0
    ref = reference_simulate(plant, r.t, controller=K, x0=X0, disturbance=D, method="DOP853")
    err_ours = max(np.max(np.abs(ref[:, 0] - r.phi)), np.max(np.abs(ref[:, 2] - ref[:, 0] - r.delta)))
    print(f"ours: {t_final:.0f} s in {t_ours:.3f} s, max deviation from reference {err_ours:.2e} rad")

    sys_pc = python_control_loop(plant, K)
    x0 = np.concatenate([X0, np.zeros(sys_pc.nstates - 4)])
    best = None
    for rtol in (1e-6, 1e-7, 1e-8):
        t0 = time.perf_counter()
        resp = ct.input_output_response(sys_pc, r.t, 0.0, x0, solve_ivp_method="LSODA",
                                        solve_ivp_kwargs={"rtol": rtol, "atol": rtol * 1e-2})
        t_pc = time.perf_counter() - t0
        err = max(np.max(np.abs(resp.outputs[1] + np.pi - ref[:, 0])),
                  np.max(np.abs(resp.outputs[0] - (ref[:, 2] - ref[:, 0]))))
        print(f"python-control LSODA rtol {rtol:g}: {t_final:.0f} s in {t_pc:.2f} s, "
              f"max deviation {err:.2e} rad")
        if err <= max(err_ours, 1e-5):
            best = t_pc
            break
    if best is None:
        print("python-control did not reach our accuracy at rtol 1e-8; ratio below uses that run")
        best = t_pc
    print(f"ratio at matched accuracy ({t_final:.0f} s run): {best / t_ours:.0f}x faster")


if __name__ == "__main__":
    main()
