"""Notebook callbacks for 05_hinf and 06_mu: re-synthesis, redraw, progress; tested without a browser.

Everything a slider does is a plain function here (:func:`hinf_update`, :func:`mu_analysis_update`,
:func:`mu_run`) returning a view object with the numbers and curves; the widget builders
(:func:`hinf_widget`, :func:`mu_widget`) only wire ipywidgets to them and draw. Infeasible or
invalid weights give a view with ``ok = False`` and a one-line ``message``: the notebook keeps working.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .analysis import design_mechanics, gso_ti
from .design import hinf_design, mu_design, robustness
from .hinf import HinfError
from .weights import DEFAULT_WEIGHTS, HinfWeights

__all__ = ["HinfView", "hinf_update", "draw_hinf", "hinf_widget", "MuView", "mu_run",
           "mu_analysis_update", "draw_mu", "mu_widget", "WEIGHT_SLIDERS"]

OMEGA = np.logspace(-1, 4.5, 300)
"""Frequencies of the interactive Bode plots [rad/s]."""

WEIGHT_SLIDERS = {   # name: (min, max) on a log scale, the default from DEFAULT_WEIGHTS
    "k1": (40.0, 4000.0), "w_N1": (1e-6, 1e-2), "w_N2": (10.0, 1000.0), "w_Z1": (0.03, 3.0),
    "k2": (1200.0, 120000.0), "w_N": (1.0, 100.0), "W_d": (3.0, 300.0)}


@dataclass
class HinfView:
    """What one H-infinity slider change produced (``ok = False``: see ``message``)."""

    ok: bool
    message: str
    weights: HinfWeights
    T_A: float = 0.0
    gamma: float = float("nan")
    norm: float = float("nan")
    seconds: float = 0.0
    omega: np.ndarray = field(default_factory=lambda: OMEGA)
    gso: np.ndarray | None = None
    ti: np.ndarray | None = None
    t: np.ndarray | None = None
    phi: np.ndarray | None = None
    u: np.ndarray | None = None
    survives: bool = False
    peak_phi: float = float("nan")
    K: object = None


def _simulate(K, T_A, t_final):
    from ..evaluation import disturbance_response, evaluation_plants
    plant = evaluation_plants()["extended"]
    if T_A > 0:
        plant = plant.with_(allpass=T_A)
    return disturbance_response(K, plant, t_final=t_final)


def hinf_update(weights: HinfWeights | None = None, T_A: float = 0.0, t_final: float = 2.0,
                **changes) -> HinfView:
    """Re-synthesise the H-infinity controller for ``weights`` (changed by ``changes``) and compute
    the G S_o and T_i curves and the 6 V disturbance response (extended plant, plus the all-pass
    G_el if T_A > 0 [s]). Never raises for bad weights: returns ``ok = False`` with the reason."""
    t0 = time.perf_counter()
    try:
        wt = (weights or DEFAULT_WEIGHTS).with_(**changes)
        if not (np.isfinite(T_A) and T_A >= 0):
            raise ValueError(f"T_A must be >= 0 s, got {T_A!r}")
        d = hinf_design(wt)
    except (HinfError, ValueError, TypeError) as exc:
        return HinfView(False, f"no controller: {exc}", weights or DEFAULT_WEIGHTS, T_A,
                        seconds=time.perf_counter() - t0)
    gso, ti = gso_ti(d.K, design_mechanics(), OMEGA)
    r = _simulate(d.K, T_A, t_final)
    e = r.phi - np.pi
    msg = (f"gamma = {d.info['gamma']:.3f} (sweep {d.info['norm_sweep']:.3f}); 6 V disturbance"
           f"{' with all-pass' if T_A > 0 else ''}: "
           + (f"peak |phi - pi| = {np.max(np.abs(e)):.3f} rad" if not r.aborted
              else f"the pendulum falls at t = {r.t[-1]:.2f} s"))
    return HinfView(True, msg, wt, T_A, d.info["gamma"], d.info["norm_sweep"],
                    time.perf_counter() - t0, OMEGA, gso, ti, r.t, e, r.u, not r.aborted,
                    float(np.max(np.abs(e))), d.K)


def draw_hinf(view: HinfView, fig=None):
    """Draw a view: |G S_o|, |T_i| (top), phi and u (bottom). Returns the figure."""
    import matplotlib.pyplot as plt
    if fig is None:
        fig = plt.figure(figsize=(9, 5.5))
    fig.clf()
    ax = fig.subplots(2, 2)
    if not view.ok:
        for a in ax.ravel():
            a.axis("off")
        ax[0, 0].text(0.0, 0.5, view.message, fontsize=10, color="C3", wrap=True)
        return fig
    ax[0, 0].loglog(view.omega, view.gso)
    ax[0, 0].set_title("|G S_o| [rad/V]")
    ax[0, 1].loglog(view.omega, view.ti)
    ax[0, 1].set_title("|T_i|")
    for a in ax[0]:
        a.set_xlabel("omega [rad/s]")
        a.grid(True, which="both", alpha=0.3)
    ax[1, 0].plot(view.t, view.phi)
    ax[1, 0].set_ylabel("phi - pi [rad]")
    ax[1, 1].plot(view.t, view.u)
    ax[1, 1].set_ylabel("u [V]")
    for a in ax[1]:
        a.set_xlabel("t [s]")
        a.grid(alpha=0.3)
    fig.suptitle(view.message, fontsize=9)
    fig.tight_layout()
    return fig


def _log_slider(name, lo, hi, value):
    import ipywidgets as w
    return w.FloatLogSlider(value=value, base=10, min=np.log10(lo), max=np.log10(hi), step=0.05,
                            description=name, continuous_update=False)


def hinf_widget():
    """Sliders for k1, w_N1, w_N2, w_Z1, k2, w_N, W_d and T_A; each change re-synthesises and
    redraws (an Output widget holds the figure)."""
    import ipywidgets as w
    import matplotlib.pyplot as plt
    from IPython.display import display
    sliders = {k: _log_slider(k, lo, hi, getattr(DEFAULT_WEIGHTS, k))
               for k, (lo, hi) in WEIGHT_SLIDERS.items()}
    ta = w.FloatSlider(value=0.0, min=0.0, max=0.01, step=0.0005, readout_format=".4f",
                       description="T_A [s]", continuous_update=False)
    out, status = w.Output(), w.Label()

    def redraw(_=None):
        view = hinf_update(T_A=ta.value, **{k: s.value for k, s in sliders.items()})
        status.value = f"{view.message}   ({view.seconds:.2f} s)"
        with out:
            out.clear_output(wait=True)
            fig = draw_hinf(view)
            display(fig)
            plt.close(fig)

    for s in list(sliders.values()) + [ta]:
        s.observe(redraw, names="value")
    redraw()
    return w.VBox([w.HBox([w.VBox(list(sliders.values())[:4]), w.VBox(list(sliders.values())[4:] + [ta])]),
                   status, out])


@dataclass
class MuView:
    """mu curves (RS, NP, RP) of the H-infinity and the mu controller for one T_A and weights."""

    ok: bool
    message: str
    T_A: float
    curves: dict = field(default_factory=dict)     # label -> robustness() dict
    seconds: float = 0.0
    responses: dict = field(default_factory=dict)  # label -> (t, phi - pi, u) with the all-pass


def mu_run(weights: HinfWeights | None = None, T_A: float = 0.004, progress=print, **kw):
    """Run the D-K iteration, reporting each iteration (iteration, gamma, peak mu) to ``progress``.

    Returns the mu Design, or None (after reporting why) when no controller exists."""
    def cb(rec):
        progress(f"D-K iteration {rec['iteration']}: gamma = {rec['gamma']:.4f}, "
                 f"peak mu = {rec['mu_peak']:.4f}, D-scale orders {rec['d_orders']}, "
                 f"{rec['seconds']:.2f} s")
    try:
        d = mu_design(weights or DEFAULT_WEIGHTS, T_A=T_A, callback=cb, **kw)
    except (HinfError, ValueError) as exc:
        progress(f"no mu controller: {exc}")
        return None
    progress(f"done: peak mu = {d.info['mu_peak']:.4f} ({d.info['stop']}); controller order "
             f"{d.info['order_full']} -> {d.info['order']}; {d.info['seconds']:.1f} s")
    return d


def mu_analysis_update(controllers: dict, weights: HinfWeights | None = None,
                       T_A: float = 0.004, simulate: bool = True, t_final: float = 2.0,
                       **changes) -> MuView:
    """RS/NP/RP mu curves of every controller (label -> K) for the uncertainty of T_A [s] and the
    performance weights (``weights`` changed by ``changes``), and, with ``simulate``, each one's 6 V
    disturbance response with the all-pass T_A before the amplifier. No synthesis: fast enough to
    follow a slider. Never raises for bad input: ``ok = False`` and a one-line message."""
    t0 = time.perf_counter()
    try:
        wt = (weights or DEFAULT_WEIGHTS).with_(**changes)
        curves = {k: robustness(K, wt, T_A, omega=np.logspace(-2, 5, 120))
                  for k, K in controllers.items()}
    except (ValueError, TypeError, HinfError) as exc:
        return MuView(False, f"cannot analyse: {exc}", T_A, seconds=time.perf_counter() - t0)
    responses = {}
    if simulate:
        for k, K in controllers.items():
            r = _simulate(K, T_A, t_final)
            responses[k] = (r.t, r.phi - np.pi, r.u)
    msg = "; ".join(f"{k}: RS {c['RS']['peak']:.2f}, NP {c['NP']['peak']:.2f}, RP {c['RP']['peak']:.2f}"
                    for k, c in curves.items())
    return MuView(True, msg, T_A, curves, time.perf_counter() - t0, responses)


def draw_mu(view: MuView, fig=None):
    """RS (left) and RP with NP dotted (middle) over frequency, and the all-pass disturbance
    responses (right) of a MuView. Returns the figure."""
    import matplotlib.pyplot as plt
    if fig is None:
        fig = plt.figure(figsize=(11, 3.6))
    fig.clf()
    if not view.ok:
        fig.text(0.05, 0.5, view.message, color="C3")
        return fig
    ax = fig.subplots(1, 3)
    for i, (label, rb) in enumerate(view.curves.items()):
        c = f"C{i}"
        ax[0].semilogx(rb["omega"], rb["RS"]["mu"], c, label=label)
        ax[1].semilogx(rb["omega"], rb["RP"]["mu"], c, label=label)
        ax[1].semilogx(rb["omega"], rb["NP"]["mu"], c + ":")
        if label in view.responses:
            t, e, _ = view.responses[label]
            ax[2].plot(t, e, c, label=label)
    ax[0].set_title("robust stability (mu)")
    ax[1].set_title("robust performance (NP dotted)")
    ax[2].set_title(f"6 V disturbance, all-pass T_A = {view.T_A * 1e3:.1f} ms")
    ax[2].set_ylabel("phi - pi [rad]")
    ax[2].set_xlabel("t [s]")
    ax[2].set_ylim(-1, 1)
    for a in ax[:2]:
        a.axhline(1.0, color="k", lw=0.8)
        a.set_xlabel("omega [rad/s]")
        a.grid(True, which="both", alpha=0.3)
    for a in ax:
        a.legend(fontsize=7)
    ax[2].grid(alpha=0.3)
    fig.tight_layout()
    return fig


def mu_widget(controllers: dict, weights: HinfWeights | None = None):
    """Sliders for the performance weights and T_A redraw the RS/NP/RP curves of ``controllers``
    (label -> K) and their all-pass disturbance responses (no synthesis, well under 1 s); the button
    re-runs the D-K iteration for the current weights and T_A, printing each iteration, and adds the
    new controller."""
    import ipywidgets as w
    import matplotlib.pyplot as plt
    from IPython.display import display
    base = weights or DEFAULT_WEIGHTS
    sliders = {k: _log_slider(k, lo, hi, getattr(base, k)) for k, (lo, hi) in WEIGHT_SLIDERS.items()}
    ta = w.FloatLogSlider(value=0.004, base=10, min=-3.3, max=-1.7, step=0.05,
                          description="T_A [s]", continuous_update=False)
    button = w.Button(description="run D-K (weights, T_A)")
    out, log, status = w.Output(), w.Output(), w.Label()
    ctrl = dict(controllers)

    def current():
        return base.with_(**{k: s.value for k, s in sliders.items()})

    def redraw(_=None):
        view = mu_analysis_update(ctrl, current(), ta.value)
        status.value = f"{view.message}   ({view.seconds:.2f} s)"
        with out:
            out.clear_output(wait=True)
            fig = draw_mu(view)
            display(fig)
            plt.close(fig)

    def run(_):
        with log:
            log.clear_output()
            d = mu_run(current(), ta.value)
        if d is not None:
            ctrl[f"mu (T_A = {ta.value * 1e3:.1f} ms)"] = d.K
            redraw()

    for s in list(sliders.values()) + [ta]:
        s.observe(redraw, names="value")
    button.on_click(run)
    redraw()
    return w.VBox([w.HBox([w.VBox(list(sliders.values())[:4]), w.VBox(list(sliders.values())[4:] + [ta])]),
                   button, status, log, out])
