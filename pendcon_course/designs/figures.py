"""The Sect. III figures (matplotlib), shared by the report and the notebooks.

Curve 1 is the closed-loop log in ``data/`` (synthesized by the reference rig, see
``data/CLOSED_LOOP.md``), curve 2 the course's simulation (nominal parameters plus the identified
IdHFDyn, noise-free) of the same experiment, as in the paper's figures.
"""
from __future__ import annotations

import os

import numpy as np

from ..dataio import load
from ..evaluation import disturbance_response, evaluation_plants
from .experiments import (BOUNDARY, SIGMA_W_GRID, linear_initial_response, sigma_w_tradeoff,
                          tilted_run)
from .h2 import h2
from .lq import lq
from .pole_placement import pole_placement
from ..closed_loop_logs import DATA_DIR

__all__ = ["load_recording", "fig_3_1", "fig_3_2", "fig_3_2_motors", "fig_sigma_w"]


STYLES = {"pole_placement": "--", "lq": ":", "h2": "-"}
"""Line style per Sect. III controller in the Fig. 3.2 figures (the paper: pole placement dashed)."""


def load_recording(name: str, data_dir: str = DATA_DIR):
    """The record ``data/closed_loop_<name>.csv``, or None when it is not there."""
    path = os.path.join(data_dir, f"closed_loop_{name}.csv")
    return load(path) if os.path.exists(path) else None


def _new(nrows, ncols, size):
    import matplotlib.pyplot as plt
    return plt.subplots(nrows, ncols, figsize=size, constrained_layout=True)


def fig_3_1(path: str | None = None, data_dir: str = DATA_DIR, dpi: int = 80):
    """Fig. 3.1: the pole placement at the stability boundary (:data:`BOUNDARY`: lambda = 0.8, gamma = 0.05)."""
    plants = evaluation_plants()
    K = pole_placement(**BOUNDARY).K
    sim = tilted_run(K, plants["extended"], t_final=8.0)
    # the oscillation at the resonance (~2700 rad/s, period 2.3 ms) needs a finer log than 1 ms; it
    # comes in bursts (it grows while u is inside the limits and dies while u sits at one limit), so
    # the u panel shows the 40 ms window of the strongest burst between 1 s and 3 s
    fine = tilted_run(K, plants["extended"], t_final=3.0, sample_time=5e-5)
    u = fine.u_sat
    hf = u - np.convolve(u, np.ones(100) / 100, "same")
    starts = np.arange(1.0, 2.96, 0.01)
    power = [np.mean(hf[(fine.t >= a) & (fine.t < a + 0.04)] ** 2) for a in starts]
    a0 = float(starts[int(np.argmax(power))])
    rec = load_recording("pole_placement_boundary", data_dir)
    tl, phil, _ = linear_initial_response(K, plants["extended"], t_final=0.5)
    fig, ax = _new(3, 1, (7.5, 7.5))
    if rec is not None:
        ax[0].plot(rec.t, rec.phi - np.pi, lw=0.8, label="1: reference rig (log)")
    ax[0].plot(sim.t, sim.phi - np.pi, lw=0.8, label="2: simulation (tilt 0.01 rad)")
    ax[0].set_ylabel("phi - pi [rad]")
    ax[0].set_title(f"Pole placement lambda = {BOUNDARY['lam']}, gamma = {BOUNDARY['gamma']} with IdHFDyn: "
                    "the nonlinear loop stays up", fontsize=9)
    ax[0].legend(fontsize=8, loc="upper right")
    win = (fine.t >= a0) & (fine.t <= a0 + 0.04)
    ax[1].plot(fine.t[win], fine.u_sat[win], lw=0.8, color="C1",
               label="2: simulation, u after the limit (0.05 ms log)")
    if rec is not None:
        at = float(np.mean(np.abs(rec.u[rec.t > 1.0]) >= 0.999 * 10.0))
        ax[1].plot([], [], " ", label=f"1: rig log (1 ms, too coarse for 2.3 ms): u at the limit "
                                      f"in {100 * at:.0f} % of its samples")
    ax[1].axhline(10, color="k", lw=0.5, ls=":")
    ax[1].axhline(-10, color="k", lw=0.5, ls=":")
    ax[1].set_ylabel("u [V]")
    ax[1].set_xlabel("t [s] (40 ms window of a burst)")
    ax[1].set_ylim(-12, 16)
    ax[1].legend(fontsize=8, loc="upper right")
    ax[2].semilogy(tl, np.abs(phil) + 1e-12, lw=0.8, color="C3")
    ax[2].set_ylabel("|phi - pi| [rad]")
    ax[2].set_xlabel("t [s]")
    ax[2].set_title("the linearised closed loop from the same tilt diverges", fontsize=9)
    if path:
        fig.savefig(path, dpi=dpi)
    return fig


def fig_3_2(path: str | None = None, data_dir: str = DATA_DIR, dpi: int = 80, t_final: float = 8.0):
    """Fig. 3.2: the 6 V input disturbance, pole placement (dashed), LQ (dotted) and H2 (solid)."""
    ext = evaluation_plants()["extended"]
    fig, ax = _new(2, 1, (7.5, 6.0))
    for name, design in (("pole_placement", pole_placement()), ("lq", lq()), ("h2", h2())):
        sim = disturbance_response(design.K, ext, d=6.0, t_final=t_final)
        rec = load_recording(name, data_dir)
        ls = STYLES[name]
        if rec is not None:
            ax[0].plot(rec.t, rec.phi - np.pi, ls, color="C0", lw=0.9, label=f"{name} 1: rig")
            ax[1].plot(rec.t, rec.u, ls, color="C0", lw=0.6)
        ax[0].plot(sim.t, sim.phi - np.pi, ls, color="C1", lw=0.9, label=f"{name} 2: simulation")
        ax[1].plot(sim.t, sim.u, ls, color="C1", lw=0.6)
    ax[0].set_ylabel("phi - pi [rad]")
    ax[0].set_ylim(-1.05, 1.05)
    ax[0].set_title("6 V input disturbance: dashed pole placement (falls), dotted LQ, solid H2", fontsize=9)
    ax[0].legend(fontsize=7, ncol=3, loc="lower right")
    ax[1].set_ylabel("u (commanded, incl. d) [V]")
    ax[1].set_ylim(-25, 25)
    ax[1].set_xlabel("t [s]")
    if path:
        fig.savefig(path, dpi=dpi)
    return fig


def fig_3_2_motors(path: str | None = None, data_dir: str = DATA_DIR, dpi: int = 80, runs=None):
    """Fig. 3.2 on the course motor (left) and the strong-motor variant (right), the same designs in
    torque terms (:mod:`pendcon_course.designs.motor_strength`); on the right also the reference rig's
    strong-motor logs. ``runs``: {motor: motor_runs(...)} if already computed."""
    from .motor_strength import MOTORS, motor_runs
    runs = runs or {m: motor_runs(p) for m, p in MOTORS.items()}
    fig, ax = _new(1, 2, (10.0, 3.6))
    for a, (motor, params) in zip(ax, MOTORS.items()):
        for name, run in runs[motor].items():
            res = run["result"]
            end = f" (falls at {res.t[-1]:.2f} s)" if res.aborted else ""
            a.plot(res.t, res.phi - np.pi, STYLES[name], color="C1", lw=0.9, label=f"{name} 2: simulation{end}")
            rec = load_recording(f"strong_motor_{name}", data_dir) if motor == "strong" else None
            if rec is not None:
                a.plot(rec.t, rec.phi - np.pi, STYLES[name], color="C0", lw=0.9, label=f"{name} 1: rig log")
        a.set_ylim(-1.05, 1.05)
        a.set_xlim(0, 8)
        a.set_xlabel("t [s]")
        a.set_title(f"{motor} motor: c_a = {params.c_a:g} N m/A, 6 V = {params.k * params.d_step:.2f} N m",
                    fontsize=9)
        a.legend(fontsize=7, loc="lower right")
    ax[0].set_ylabel("phi - pi [rad]")
    if path:
        fig.savefig(path, dpi=dpi)
    return fig


def fig_sigma_w(path: str | None = None, sigmas=SIGMA_W_GRID, dpi: int = 80, rows=None):
    """The sigma_w trade-off: IdHFDyn sensitivity and Nyquist distance against sigma_w."""
    rows = sigma_w_tradeoff(sigmas) if rows is None else rows
    s = np.array([r["sigma_w"] for r in rows])
    fig, ax = _new(1, 2, (9.0, 3.4))
    res = np.array([r["resonance_pole_real"] for r in rows])
    ax[0].semilogx(s, res, "o-")
    ax[0].axhline(0, color="k", lw=0.6)
    ax[0].set_xlabel("sigma_w [N^2 m^2 s]")
    ax[0].set_ylabel("Re of the resonance pole [1/s]")
    ax[0].set_title("with IdHFDyn: > 0 is unstable", fontsize=9)
    ax[1].semilogx(s, [r["nyquist_distance"] for r in rows], "o-", label="min |1 + L_i| (nominal)")
    peak = [r.get("peak_phi", np.nan) if r.get("survives") else np.nan for r in rows]
    ax[1].semilogx(s, peak, "s--", label="peak |phi - pi| at 6 V [rad]")
    fell = [r["sigma_w"] for r in rows if r.get("survives") is False]
    if fell:
        ax[1].plot(fell, np.zeros(len(fell)), "kx", label="falls at 6 V")
    ax[1].set_xlabel("sigma_w [N^2 m^2 s]")
    ax[1].legend(fontsize=7)
    ax[1].set_title("small sigma_w: Nyquist curve nears -1", fontsize=9)
    if path:
        fig.savefig(path, dpi=dpi)
    return fig
