"""Figures of Sect. II (the paper's Fig. 2.2 and Fig. 2.3) from the bundled records and a diagnosis.

* :func:`fig_2_2`: the long step, measured against the nominal simulation;
* :func:`fig_2_3`: the fast-sampled step (left) and the 2470 rad/s sine (right), measured against the
  nominal and the extended simulation.
"""
from __future__ import annotations

import numpy as np

__all__ = ["fig_2_2", "fig_2_3", "record_by_stem"]


def record_by_stem(diag_records, stem):
    """(index, record) of the first record whose file name starts with ``stem``; (None, None) if none."""
    for i, r in enumerate(diag_records):
        if r.name.startswith(stem):
            return i, r
    return None, None


def _plt():
    import matplotlib.pyplot as plt
    return plt


def fig_2_2(records, diag, path=None, dpi=80):
    """Long step: measured (1) and nominal simulation (2), phi and delta [rad] over t [s]."""
    plt = _plt()
    i, r = record_by_stem(records, "step_long")
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 4.2), sharex=True)
    if r is not None:
        ys = diag.simulations["nominal"][i]
        for ax, j, name in ((axes[0], 0, "phi"), (axes[1], 1, "delta")):
            ax.plot(r.t, r.columns[name], lw=1.0, label="1: measured")
            ax.plot(r.t, ys[:, j], "--", lw=1.0, label="2: nominal simulation")
            ax.set_ylabel(f"{name} [rad]")
            ax.grid(alpha=0.3)
        axes[0].legend(loc="best", fontsize=8)
        axes[0].set_title(f"Fig. 2.2: step response ({r.meta['amplitude']:g} V), down-down")
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    if path:
        fig.savefig(path, dpi=dpi)
        plt.close(fig)
    return fig


def fig_2_3(records, diag, path=None, dpi=80):
    """Fast step (left) and 2470 rad/s sine (right): delta measured, nominal and extended."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 3.4))
    for ax, stem, span in ((axes[0], "step_fast", (0.0, 0.016)), (axes[1], "sine_2470", (0.1, 0.11))):
        i, r = record_by_stem(records, stem)
        if r is None:
            ax.set_visible(False)
            continue
        sl = (r.t >= span[0]) & (r.t <= span[1])
        t = r.t[sl] * 1e3
        ax.plot(t, r.delta[sl], lw=1.0, label="1: measured")
        ax.plot(t, diag.simulations["final"][i][sl, 1], "--", lw=1.0, label="2: extended model")
        ax.plot(t, diag.simulations["nominal"][i][sl, 1], ":", lw=1.2, label="nominal model")
        ax.set_xlabel("t [ms]")
        ax.set_ylabel("delta [rad]")
        ax.grid(alpha=0.3)
        ax.set_title(f"step {r.meta['amplitude']:g} V at {1e3 * r.t[np.argmax(r.u != 0)]:g} ms, fast sampling" if stem == "step_fast" else
                     f"sine {r.meta['frequency']:g} rad/s, {r.meta['amplitude']:g} V", fontsize=9)
    axes[0].legend(loc="best", fontsize=7)
    fig.suptitle("Fig. 2.3: measured (1) and simulated (2) responses", fontsize=10)
    fig.tight_layout()
    if path:
        fig.savefig(path, dpi=dpi)
        plt.close(fig)
    return fig
