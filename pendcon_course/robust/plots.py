"""The figures of Sect. IV (matplotlib), shared by the report and the notebooks.

* :func:`fig_4_2`: singular values of G S_o and T_i for pole placement (1), H2 (2), H-infinity (3),
  with the T_i roll-off measured over 1e3..1e4 rad/s in the legend;
* :func:`fig_4_3`: the 6 V disturbance with the H-infinity controller (extended plant);
* :func:`fig_4_4`: the disturbance under the all-pass (T_A = 4 ms): u and the motor current for
  H-infinity (left) and mu (right), with the response without the all-pass dashed;
* :func:`fig_4_5`: robust stability and robust performance (mu upper bounds) of both;
* :func:`fig_w_delta`: |G_el - 1| and its cover |W_Delta|.
"""
from __future__ import annotations

import numpy as np

from .analysis import design_mechanics, disturbance_metrics, gso_ti, rolloff
from .uncertainty import allpass, w_delta

__all__ = ["fig_4_2", "fig_4_3", "fig_4_4", "fig_4_5", "fig_w_delta", "OMEGA_PLOT"]

OMEGA_PLOT = np.logspace(-1, 4.5, 700)
"""Frequencies of the Bode plots [rad/s]."""


def _save(fig, path, dpi=90):
    if path:
        fig.savefig(path, dpi=dpi)
    return fig


def fig_4_2(controllers: dict, path=None, plant=None):
    """Singular values of G S_o (left) and T_i (right); ``controllers`` maps a label to K."""
    import matplotlib.pyplot as plt
    plant = design_mechanics() if plant is None else plant
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for i, (label, K) in enumerate(controllers.items(), 1):
        gso, ti = gso_ti(K, plant, OMEGA_PLOT)
        slope = rolloff(K)
        ax[0].loglog(OMEGA_PLOT, gso, label=f"({i}) {label}")
        ax[1].loglog(OMEGA_PLOT, ti, label=f"({i}) {label}: {slope:.0f} dB/dec")
    ax[0].set_title("G S_o: input disturbance [V] -> (delta, phi) [rad]")
    ax[1].set_title("T_i (roll-off over 1e3..1e4 rad/s)")
    for a in ax:
        a.set_xlabel("omega [rad/s]")
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=8)
    ax[0].set_ylabel("singular value")
    fig.tight_layout()
    return _save(fig, path)


def _plot_run(ax, r, label, style="-"):
    ax[0].plot(r.t, r.phi - np.pi, style, label=label)
    ax[1].plot(r.t, r.u, style, label=label)


def fig_4_3(K, path=None, t_final=3.0, others: dict | None = None):
    """Disturbance rejection with the H-infinity controller (others, e.g. H2, for comparison)."""
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for label, k in {"H-infinity": K, **(others or {})}.items():
        r, m = disturbance_metrics(k, "extended", t_final)
        _plot_run(ax, r, f"{label}: peak {m['peak_phi']:.3f} rad" + ("" if m["survives"] else " (falls)"))
    ax[0].set_ylabel("phi - pi [rad]")
    ax[1].set_ylabel("u [V]")
    ax[1].set_xlabel("t [s]")
    ax[0].set_title("6 V input disturbance, extended plant (simulated)")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def fig_4_4(K_hinf, K_mu, path=None, t_final=2.0):
    """u, motor current and phi under the all-pass (solid) and without it (dashed): H-infinity | mu.

    The current's first milliseconds (the 6 V step through the IdHFDyn, some hundred A in the model)
    are clipped so the shape that differs is visible.
    """
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(3, 2, figsize=(10, 6.5), sharex=True)
    for j, (label, K) in enumerate((("H-infinity", K_hinf), ("mu", K_mu))):
        for plant, style in (("allpass", "-"), ("extended", "--")):
            r, m = disturbance_metrics(K, plant, t_final)
            tag = f"{plant}: peak phi {m['peak_phi']:.3f} rad" + ("" if m["survives"] else ", falls")
            ax[0, j].plot(r.t, r.u, style, label=tag)
            ax[1, j].plot(r.t, r.i, style, label=tag)
            ax[2, j].plot(r.t, r.phi - np.pi, style, label=tag)
        ax[0, j].set_title(f"{label} controller, all-pass T_A = 4 ms")
        ax[0, j].set_ylabel("u [V]")
        ax[0, j].set_ylim(-12, 12)
        ax[1, j].set_ylabel("current i [A] (clipped)")
        ax[1, j].set_ylim(-8, 8)
        ax[2, j].set_ylabel("phi - pi [rad]")
        ax[2, j].set_xlabel("t [s]")
        ax[2, j].set_ylim(-1.0, 1.0)
        for a in ax[:, j]:
            a.grid(alpha=0.3)
        ax[2, j].legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)


def fig_4_5(rob: dict, path=None):
    """Robust stability (left) and robust performance (right); ``rob`` maps a label to the dict of
    :func:`pendcon_course.robust.design.robustness`."""
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for i, (label, rb) in enumerate(rob.items(), 1):
        ax[0].semilogx(rb["omega"], rb["RS"]["mu"], label=f"({i}) {label}: peak {rb['RS']['peak']:.2f}")
        ax[1].semilogx(rb["omega"], rb["RP"]["mu"], label=f"({i}) {label}: peak {rb['RP']['peak']:.2f}")
        ax[1].semilogx(rb["omega"], rb["NP"]["mu"], ":", color=ax[1].lines[-1].get_color(),
                       label=f"    NP: peak {rb['NP']['peak']:.2f}")
    ax[0].set_title("robust stability: mu of the W_Delta channel")
    ax[1].set_title("robust performance: mu (NP dotted)")
    for a in ax:
        a.axhline(1.0, color="k", lw=0.8)
        a.set_xlabel("omega [rad/s]")
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def fig_w_delta(T_A=0.004, path=None):
    """|G_el(j w) - 1| and |W_Delta(j w)| (the cover), with the paper's printed constants dotted."""
    import control as ct
    import matplotlib.pyplot as plt
    w = np.logspace(0, 5, 400)
    ge = np.abs(ct.frequency_response(allpass(T_A), w).complex.ravel() - 1)
    wd = np.abs(ct.frequency_response(w_delta(T_A), w).complex.ravel())
    wp = np.abs(ct.frequency_response(ct.tf([1.0, 0.3], [1.0, 300.0]), w).complex.ravel())
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.loglog(w, ge, label="|G_el - 1|")
    ax.loglog(w, wd, label="|W_Delta| (ours: W_inf 2.1, w* = 1/T_A)")
    ax.loglog(w, wp, ":", label="|W_Delta| as printed (W_inf 1, w* 300)")
    ax.set_xlabel("omega [rad/s]")
    ax.set_title(f"all-pass T_A = {T_A * 1e3:.1f} ms and its cover")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)
