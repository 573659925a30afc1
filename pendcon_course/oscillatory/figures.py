"""The Sect. V figures.

* :func:`fig_5_1`: singular values of G S_o (input disturbance d [V] -> (delta, phi) [rad]) and |T_i|
  on the bar design plant (extended), for the H2 controller and the H-infinity controller with the
  dynamic W_d (and, dashed, the H-infinity controller with the constant W_d), with sqrt(c/m0) marked;
* :func:`fig_5_2`: the nonlinear deflection run with the H2 controller (unstable: the spring grows
  until the pendulum falls);
* :func:`fig_5_3`: the same run with the H-infinity notch controller (stable, the spring's part in phi
  small against the friction oscillation).

Each returns the matplotlib Figure (and saves it when ``path`` is given, at a modest dpi).
"""
from __future__ import annotations

import numpy as np

from ..evaluation import closed_loop, loop_response
from ..parameters import NOMINAL
from .criteria import deflection_run, spring_mode
from .plants import bar_plant, spring_frequency

__all__ = ["fig_5_1", "fig_5_2", "fig_5_3", "gso_ti", "deflection_figure", "DPI", "OMEGA"]

DPI = 80
"""Resolution of the saved PNGs."""
OMEGA = np.logspace(-1, 4, 800)
"""Frequency grid [rad/s] of Fig. 5.1 (0.1 .. 1e4)."""


def gso_ti(K, omega=OMEGA):
    """(sigma(G S_o)(j omega) [rad/V], |T_i(j omega)| [-]) on the extended bar plant.

    G S_o is the column from the input disturbance d to (delta, phi), so its one singular value is the
    column's 2-norm; T_i = L_i / (1 + L_i) with L_i = -K G (the loop broken at the plant input).
    """
    plant = bar_plant()
    cl = closed_loop(K, plant)
    s = 1j * np.asarray(omega, float)
    A, B, C = (np.asarray(M, complex) for M in (cl.A, cl.B, cl.C))
    n = A.shape[0]
    X = np.linalg.solve(s[:, None, None] * np.eye(n)[None] - A[None], np.broadcast_to(B, (s.size, n, 1)))
    Y = (C[None, :2] @ X)[:, :, 0] + np.asarray(cl.D, complex)[None, :2, 0]
    gso = np.linalg.norm(Y, axis=1)
    L = loop_response(K, plant, omega)
    return gso, np.abs(L / (1.0 + L))


def fig_5_1(designs: dict, path: str | None = None, fig=None):
    """Fig. 5.1 for ``designs`` = {"h2_bar": K, "hinf_notch": K[, "hinf_bar": K]}."""
    import matplotlib.pyplot as plt
    fig = fig or plt.figure(figsize=(9, 3.6))
    ax1, ax2 = fig.subplots(1, 2)
    styles = {"h2_bar": ("C0", "-", "(1) H2"), "hinf_notch": ("C3", "-", "(2) H-inf, dynamic W_d"),
              "hinf_bar": ("C2", "--", "H-inf, constant W_d")}
    for name, K in designs.items():
        col, ls, lab = styles.get(name, ("k", ":", name))
        g, t = gso_ti(K)
        ax1.loglog(OMEGA, g, color=col, ls=ls, label=lab)
        ax2.loglog(OMEGA, t, color=col, ls=ls, label=lab)
    ws = spring_frequency()
    for ax, title in ((ax1, "G S_o  [rad/V]"), (ax2, "T_i  [-]")):
        ax.axvline(ws, color="0.6", lw=0.8, ls=":")
        ax.set_xlabel("omega [rad/s]")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
    ax1.text(ws * 1.1, ax1.get_ylim()[0] * 2, "sqrt(c/m0)", color="0.4", fontsize=8)
    ax1.legend(fontsize=8)
    fig.tight_layout()
    if path:
        fig.savefig(path, dpi=DPI)
    return fig


FIG_5_2_DEFLECTION = 0.02
"""Deflection [m] from which the spring is released in Fig. 5.2 (H2). The paper says only "deflected
manually"; from the end stop z_max = 0.05 m the spring's torque (L0 c z_max = 0.25 N m) drives the
H2 loop into the voltage limit and the pendulum falls within about 1.2 s, before any growth is
visible; from 2 cm the oscillation grows (negative damping) until it falls after about 9 s, the
paper's picture (it falls 11 s after the deflection). Fig. 5.3 is released from z_max, as the paper's."""


def deflection_figure(K, title: str, t_final: float = 14.0, path: str | None = None, fig=None, run=None,
                      z0: float | None = None):
    """phi - pi, z and u of the deflection run of controller K (spring released from ``z0`` [m] at
    t = 0, default z_max)."""
    import matplotlib.pyplot as plt
    run = deflection_run(K, z0=z0, t_final=t_final) if run is None else run
    z_rel = float(run.z[0])
    fig = fig or plt.figure(figsize=(8, 5))
    axs = fig.subplots(3, 1, sharex=True)
    axs[0].plot(run.t, run.phi - np.pi, lw=0.8)
    axs[0].set_ylabel("phi - pi [rad]")
    axs[1].plot(run.t, 1e3 * run.z, lw=0.8, color="C1")
    axs[1].axhline(1e3 * NOMINAL.z_max, color="0.5", ls=":", lw=0.8)
    axs[1].axhline(-1e3 * NOMINAL.z_max, color="0.5", ls=":", lw=0.8)
    axs[1].set_ylabel("z [mm]")
    if np.max(np.abs(run.z)) > NOMINAL.z_max * 1.001:
        axs[1].text(0.01, 0.95, "beyond the dotted end stops (+-z_max): the model has none; the rig's "
                    "spring would hit them", transform=axs[1].transAxes, va="top", fontsize=7)
    axs[2].plot(run.t, np.clip(run.u, -15, 15), lw=0.6, color="C2")
    axs[2].set_ylabel("u [V]")
    axs[2].set_xlabel(f"t [s] (spring released from z = {1e3 * z_rel:.0f} mm at t = 0; "
                      f"end stops +-{1e3 * NOMINAL.z_max:.0f} mm)")
    m = spring_mode(K)
    state = f"fell at {run.t[-1]:.1f} s" if run.aborted else "stays up"
    axs[0].set_title(f"{title}: spring pole damping {m.damping:+.3f}, {state}")
    for ax in axs:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    if path:
        fig.savefig(path, dpi=DPI)
    return fig


def fig_5_2(K_h2, path: str | None = None, fig=None):
    """Fig. 5.2: the unstable case, the H2 controller, released from :data:`FIG_5_2_DEFLECTION`."""
    return deflection_figure(K_h2, "H2 on the spring plant", path=path, fig=fig, z0=FIG_5_2_DEFLECTION)


def fig_5_3(K_notch, path: str | None = None, fig=None):
    """Fig. 5.3: the stable case, H-infinity with the dynamic W_d."""
    return deflection_figure(K_notch, "H-inf with notch W_d on the spring plant", path=path, fig=fig)
