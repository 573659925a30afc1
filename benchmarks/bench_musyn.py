"""Benchmark: mu synthesis by D-K iteration, pendcon_course.robust.musyn against dkpy 0.1.9.

Problem: Skogestad and Postlethwaite's distillation column (Multivariable Feedback Control, 2nd ed.,
Sect. 8.12, Table 8.1): G(s) = 1/(75 s + 1) [[87.8, -86.4], [108.2, -109.6]], diagonal input
uncertainty W_I = (s + 0.2)/(0.5 s + 1) I, performance W_P = 0.5 (10 s + 1)/(10 s + 1e-5) I; structure
two scalar complex blocks and a 2x2 performance block, omega = logspace(-3, 3, 61) rad/s. The
generalized plant is built twice: by :func:`distillation_plant` here (python-control interconnect,
named signals) and by ``dkpy.example_skogestad2006_p325()``; the two are checked to have the same
frequency response and both tools run on dkpy's.

For each result the script reports the wall time, the mu peak *re-evaluated by the same code*
(pendcon_course.robust.mu_sweep on the same grid, and on a 10x denser one) and whether the closed loop
F_l(P, K) is stable (eigenvalues). dkpy's D-K runs as in its example 1 (3 iterations, D-scale order 4,
SLICOT H-infinity, LMI-bisection mu).

Run:  .venv/bin/python benchmarks/bench_musyn.py     (needs ``pip install -r benchmarks/requirements.txt``)
"""
from __future__ import annotations

import sys
import time

import control as ct
import numpy as np

from pendcon_course.robust import musyn
from pendcon_course.robust.lft import closed_loop_matrices
from pendcon_course.robust.mu import mu_sweep

BLOCKS = [(1, 1), (1, 1), (2, 2)]
OMEGA = np.logspace(-3, 3, 61)


def distillation_plant() -> ct.StateSpace:
    """The generalized plant of S&P Sect. 8.12 from named signals (inputs wD1, wD2, w1, w2, u1, u2;
    outputs zD1, zD2, zP1, zP2, y1, y2 with y = -(G u_p + w))."""
    G0 = np.array([[87.8, -86.4], [108.2, -109.6]])
    lag = ct.ss(ct.tf([1], [75, 1]))
    G = ct.append(lag, lag) * ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), G0)
    G = ct.ss(G.A, G.B, G.C, G.D, inputs=["up1", "up2"], outputs=["g1", "g2"], name="G")
    wp = ct.ss(ct.tf([5.0, 0.5], [10.0, 1e-5]))
    WP = ct.append(wp, wp)
    WP = ct.ss(WP.A, WP.B, WP.C, WP.D, inputs=["e1", "e2"], outputs=["zP1", "zP2"], name="WP")
    wi = ct.ss(ct.tf([1, 0.2], [0.5, 1]))
    WI = ct.append(wi, wi)
    WI = ct.ss(WI.A, WI.B, WI.C, WI.D, inputs=["u1", "u2"], outputs=["zD1", "zD2"], name="WI")
    sums = [ct.summing_junction(["u1", "wD1"], "up1"), ct.summing_junction(["u2", "wD2"], "up2"),
            ct.summing_junction(["g1", "w1"], "e1"), ct.summing_junction(["g2", "w2"], "e2"),
            ct.summing_junction(["-e1"], "y1"), ct.summing_junction(["-e2"], "y2")]
    ins = ["wD1", "wD2", "w1", "w2", "u1", "u2"]
    outs = ["zD1", "zD2", "zP1", "zP2", "y1", "y2"]
    return ct.interconnect([G, WP, WI] + sums, inplist=ins, outlist=outs, inputs=ins, outputs=outs,
                           name="P_distillation")


def _report(name, P, K, seconds):
    Acl, Bcl, Ccl, Dcl = closed_loop_matrices(P, K, 2, 2)
    maxre = float(np.max(np.linalg.eigvals(Acl).real))
    mu = mu_sweep((Acl, Bcl, Ccl, Dcl), BLOCKS, OMEGA).peak if maxre < 0 else float("nan")
    dense = np.logspace(-3, 3, 601)
    mu_d = mu_sweep((Acl, Bcl, Ccl, Dcl), BLOCKS, dense).peak if maxre < 0 else float("nan")
    stable = maxre < 0
    print(f"{name:28s} time {seconds:7.2f} s  order {K.nstates:3d}  closed loop "
          f"{'stable' if stable else 'UNSTABLE'} (max Re {maxre:+.3g})  mu peak {mu:.4f} "
          f"(61 pts), {mu_d:.4f} (601 pts)")
    return {"seconds": seconds, "order": K.nstates, "stable": stable, "max_real": maxre,
            "mu": mu, "mu_dense": mu_d}


def main(run_dkpy: bool = True) -> dict:
    out = {}
    P = distillation_plant()
    try:
        import dkpy
        Pd = dkpy.example_skogestad2006_p325()["P"]
        w = np.logspace(-3, 3, 25)
        diff = np.max(np.abs(ct.frequency_response(P, w).complex
                             - ct.frequency_response(Pd, w).complex))
        print(f"our plant vs dkpy's example plant: max |difference| of the frequency response {diff:.2e}")
    except ImportError:
        dkpy, Pd = None, P
        print("dkpy not installed: only pendcon_course runs")
    t = time.perf_counter()
    K, info = musyn(Pd, 2, 2, BLOCKS, OMEGA)
    ours = _report("pendcon_course.robust.musyn", Pd, K, time.perf_counter() - t)
    print("   iterations:", ", ".join(f"{h['iteration']}: gamma {h['gamma']:.4f} mu {h['mu_peak']:.4f}"
                                     for h in info["history"]), "|", info["stop"],
          f"| order {info['order_full']} -> {info['order']}")
    out["pendcon_course"] = ours | {"mu_reported": info["mu_peak"]}
    if dkpy is not None and run_dkpy:
        dk_iter = dkpy.DkIterFixedOrder(controller_synthesis=dkpy.HinfSynSlicot(),
                                        structured_singular_value=dkpy.SsvLmiBisection(),
                                        d_scale_fit=dkpy.DScaleFitSlicot(), n_iterations=3,
                                        fit_order=4)
        structure = [dkpy.ComplexFullBlock(1, 1), dkpy.ComplexFullBlock(1, 1),
                     dkpy.ComplexFullBlock(2, 2)]
        t = time.perf_counter()
        Kd, _, mu_d, _, _ = dk_iter.synthesize(Pd, 2, 2, OMEGA, structure)
        res = _report("dkpy 0.1.9 DkIterFixedOrder", Pd, ct.ss(Kd), time.perf_counter() - t)
        print(f"   dkpy reports mu = {float(mu_d):.4f}")
        out["dkpy"] = res | {"mu_reported": float(mu_d)}
        ratio = res["seconds"] / ours["seconds"]
        print(f"speed-up {ratio:.1f}x; mu ours {ours['mu']:.4f} vs dkpy {res['mu']:.4f} "
              f"(dkpy's loop {'stable' if res['stable'] else 'UNSTABLE: its mu value is meaningless'})")
        out["speedup"] = ratio
    return out


if __name__ == "__main__":
    main(run_dkpy="--no-dkpy" not in sys.argv)
