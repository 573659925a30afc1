"""Notebook callbacks for 05_hinf and 06_mu: re-synthesis, redraw, progress; tested without a browser.

Everything a slider does is a plain function here (:func:`hinf_update`, :func:`mu_analysis_update`,
:func:`mu_run`) returning a view object with the numbers and curves; the widget builders
(:func:`hinf_widget`, :func:`mu_widget`) only wire ipywidgets to them and draw. Infeasible or
invalid weights give a view with ``ok = False`` and a one-line ``message``: the notebook keeps working.
"""
from __future__ import annotations

import html
import time
from dataclasses import dataclass, field

import numpy as np

from ..agg_figure import Blitter, agg_figure, fit_limits, styled
from ..sliders import Busy, SliderSpec, make_slider, slider_row
from .analysis import design_mechanics, gso_ti
from .design import hinf_design, mu_design, robustness
from .hinf import HinfError
from .weights import DEFAULT_WEIGHTS, HinfWeights

__all__ = ["HinfView", "hinf_update", "draw_hinf", "hinf_widget", "MuView", "mu_run",
           "mu_analysis_update", "draw_mu", "mu_widget", "WEIGHT_SLIDERS", "WEIGHT_SPECS",
           "HinfFigure", "MuFigure"]

OMEGA = np.logspace(-1, 4.5, 300)
"""Frequencies of the interactive Bode plots [rad/s]."""

WEIGHT_SLIDERS = {   # name: (min, max) on a log scale, the default from DEFAULT_WEIGHTS
    "k1": (40.0, 4000.0), "w_N1": (1e-6, 1e-2), "w_N2": (10.0, 1000.0), "w_Z1": (0.03, 3.0),
    "k2": (1200.0, 120000.0), "w_N": (1.0, 300.0), "W_d": (10.0, 10000.0)}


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


WEIGHT_SPECS = {
    "k1": SliderSpec("$k_1$", "-", *WEIGHT_SLIDERS["k1"], 0.05,
                     "level of 1/w1 at 0 and infinity: the allowed |S_o| outside the band", log=True),
    "w_N1": SliderSpec(r"$\omega_{N1}$", "rad/s", *WEIGHT_SLIDERS["w_N1"], 0.05,
                       "first pole of 1/w1: tiny acts as the integrator for the 6 V step", log=True),
    "w_N2": SliderSpec(r"$\omega_{N2}$", "rad/s", *WEIGHT_SLIDERS["w_N2"], 0.05,
                       "second pole of 1/w1: upper end of the band where |S_o| is pressed down", log=True),
    "w_Z1": SliderSpec(r"$\omega_{Z1}$", "rad/s", *WEIGHT_SLIDERS["w_Z1"], 0.05,
                       "first zero of 1/w1: how deep |S_o| must go inside the band", log=True),
    "k2": SliderSpec("$k_2$", "V/rad", *WEIGHT_SLIDERS["k2"], 0.05,
                     "level of 1/W2 at low frequency: the allowed controller gain |K S_o|", log=True),
    "w_N": SliderSpec(r"$\omega_N$", "rad/s", *WEIGHT_SLIDERS["w_N"], 0.05,
                      "corner of 1/W2: where the controller must roll off (keeps 2600 rad/s out)",
                      log=True),
    "W_d": SliderSpec("$W_d$", "V", *WEIGHT_SLIDERS["W_d"], 0.05,
                      "weight of the input disturbance d1: large makes rejecting it count more",
                      log=True),
}
"""Slider name -> :class:`pendcon_course.sliders.SliderSpec` of the H-infinity weights (Fig. 4.1)."""
TA_SPEC = SliderSpec("$T_A$", "s", 0.0, 0.01, 0.0005,
                     "time constant of the all-pass before the amplifier (0: none)", fmt=".4f")
"""The all-pass slider of the H-infinity explorer (linear, 0 allowed)."""
TA_MU_SPEC = SliderSpec("$T_A$", "s", 10 ** -3.3, 10 ** -1.7, 0.05,
                        "all-pass time constant: sets the uncertainty weight W_Delta", log=True)
"""The all-pass slider of the mu explorer (log: W_Delta scales with it)."""


class HinfFigure:
    """The H-infinity explorer's figure: |G S_o|, |T_i| (top), phi and u (bottom) on one Agg canvas
    whose axes are made once; a slider change only replaces the curves and redraws them over the
    kept background (:class:`~pendcon_course.agg_figure.Blitter`); the axes' limits only widen, when
    a curve leaves them. The first view's curves stay as a grey reference."""

    def __init__(self, reference: HinfView | None = None):
        with styled():
            self.fig = agg_figure((11.0, 5.6), None, 2, 2, left=0.075, right=0.985, bottom=0.09,
                                  top=0.9, wspace=0.22, hspace=0.42)
            ax = np.asarray(self.fig.axes).reshape(2, 2)
            self.ax = ax
            self.l_gso, = ax[0, 0].loglog([], [], color="C0", label="current")
            self.l_ti, = ax[0, 1].loglog([], [], color="C0", label="current")
            self.l_phi, = ax[1, 0].plot([], [], color="C0")
            self.l_u, = ax[1, 1].plot([], [], color="C1")
            self.ref = [a.plot([], [], color="0.6", ls="--", lw=1.0, label="default weights")[0]
                        for a in ax.ravel()]
            ax[0, 0].set_title("$|G S_o|$ [rad/V]")
            ax[0, 1].set_title("$|T_i|$ [-]")
            for a in ax[0]:
                a.set_xlabel(r"$\omega$ [rad/s]")
                a.grid(True, which="both", alpha=0.3)
                a.set_xlim(OMEGA[0], OMEGA[-1])
                a.legend(loc="lower left")
            ax[1, 0].set_ylabel(r"$\varphi - \pi$ [rad]")
            ax[1, 1].set_ylabel("$u$ [V]")
            for a in ax[1]:
                a.set_xlabel("t [s]")
                a.grid(alpha=0.3)
            self.title = self.fig.suptitle("", fontsize=11)
            self.msg = self.fig.text(0.5, 0.5, "", ha="center", va="center", fontsize=11, color="C3",
                                     bbox={"fc": "w", "ec": "C3"}, visible=False, wrap=True)
        ax[0, 0].set_ylim(1e-4, 1.0)
        ax[0, 1].set_ylim(1e-4, 10.0)
        ax[1, 0].set_ylim(-0.2, 0.2)
        ax[1, 1].set_ylim(-12.0, 12.0)
        if reference is not None and reference.ok:
            for line, (x, y) in zip(self.ref, ((reference.omega, reference.gso),
                                               (reference.omega, reference.ti),
                                               (reference.t, reference.phi), (reference.t, reference.u))):
                line.set_data(x, y)
            for a in ax[1]:
                a.set_xlim(0.0, float(reference.t[-1]))
            self._fit(reference)
        self.blit = Blitter(self.fig, [self.l_gso, self.l_ti, self.l_phi, self.l_u, self.title, self.msg])

    def _fit(self, view) -> bool:
        """Widen the y limits to ``view``'s curves; True if any changed."""
        changed = False
        for a, y, log in ((self.ax[0, 0], view.gso, True), (self.ax[0, 1], view.ti, True),
                          (self.ax[1, 0], view.phi, False), (self.ax[1, 1], view.u, False)):
            y = np.asarray(y, float)
            y = y[np.isfinite(y) & ((y > 0) if log else True)]
            if y.size:
                changed |= fit_limits(a, float(y.min()), float(y.max()), log)
        return changed

    def show(self, view: HinfView) -> None:
        """Put ``view``'s curves (or its message) on the figure."""
        lines = (self.l_gso, self.l_ti, self.l_phi, self.l_u)
        if not view.ok:
            for line in lines:
                line.set_data([], [])
            self.msg.set_text(view.message)
            self.msg.set_visible(True)
            self.title.set_text("no controller")
            return
        self.msg.set_visible(False)
        for line, (x, y) in zip(lines, ((view.omega, view.gso), (view.omega, view.ti),
                                        (view.t, view.phi), (view.t, view.u))):
            line.set_data(x, y)
        if self._fit(view):
            self.blit.invalidate()
        self.title.set_text(view.message)
        self.title.set_color("C3" if not view.survives else "k")

    def png(self) -> bytes:
        """The figure as PNG bytes (the curves over the kept background)."""
        return self.blit.png()


def _weight_box(sliders: dict, specs: dict, extra=()):
    import ipywidgets as w
    return w.VBox([slider_row(s, specs[k]) for k, s in sliders.items()] + list(extra))


def hinf_widget():
    """Sliders for k1, w_N1, w_N2, w_Z1, k2, w_N, W_d and T_A (symbols, units, one line each); each
    change re-synthesises and redraws the curves on one persistent figure, shown as an
    ``ipywidgets.Image`` (one PNG per change: no figure rebuilt, no second render, no Output-widget
    round trip); the status line says when a synthesis is running."""
    import ipywidgets as w
    sliders = {k: make_slider(spec, getattr(DEFAULT_WEIGHTS, k)) for k, spec in WEIGHT_SPECS.items()}
    ta = make_slider(TA_SPEC, 0.0)
    status = w.HTML(layout=w.Layout(min_height="1.6em"))
    image = w.Image(format="png")
    plot = HinfFigure(reference=hinf_update())

    def redraw(_=None):
        with Busy(status, "synthesising the H-infinity controller"):
            view = hinf_update(T_A=ta.value, **{k: s.value for k, s in sliders.items()})
            plot.show(view)
            png = plot.png()
        color = "crimson" if not (view.ok and view.survives) else "black"
        status.value = (f"<b style='color:{color}'>{html.escape(view.message)}</b> "
                        f"<span style='color:#666'>(synthesis and simulation {view.seconds:.2f} s)</span>")
        image.value = png

    for s in list(sliders.values()) + [ta]:
        s.observe(redraw, names="value")
    redraw()
    box = w.VBox([_weight_box(sliders, WEIGHT_SPECS, [slider_row(ta, TA_SPEC)]), status, image])
    box.sliders, box.ta, box.status, box.redraw, box.image, box.plot = sliders, ta, status, redraw, image, plot
    return box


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
        curves = {k: robustness(K, wt, T_A, omega=np.logspace(-2, 5, 120), method="golden")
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


class MuFigure:
    """The mu explorer's figure: RS, RP (NP dotted) and the all-pass disturbance runs on one Agg canvas
    made once; a slider change replaces the curves (one line set per controller) and redraws them over
    the kept background (:class:`~pendcon_course.agg_figure.Blitter`); limits only widen."""

    def __init__(self):
        with styled():
            self.fig = agg_figure((11.0, 3.9), None, 3, left=0.055, right=0.985, bottom=0.15, top=0.88,
                                  wspace=0.34)
            ax = self.fig.axes
            self.ax = ax
            ax[0].set_title("robust stability ($\\mu$)")
            ax[1].set_title("robust performance (NP dotted)")
            ax[2].set_ylabel(r"$\varphi - \pi$ [rad]")
            ax[2].set_xlabel("t [s]")
            ax[2].set_ylim(-1, 1)
            for a in ax[:2]:
                a.set_xscale("log")
                a.axhline(1.0, color="k", lw=0.8)
                a.set_xlabel(r"$\omega$ [rad/s]")
                a.grid(True, which="both", alpha=0.3)
            ax[2].grid(alpha=0.3)
            self.t_title = ax[2].set_title("")
            self.msg = self.fig.text(0.5, 0.5, "", ha="center", va="center", fontsize=11, color="C3",
                                     bbox={"fc": "w", "ec": "C3"}, visible=False)
            for a in ax[:2]:
                a.set_xlim(1e-2, 1e5)
                a.set_ylim(0.0, 1.6)
            ax[2].set_xlim(0.0, 2.0)
        self.lines = {}
        self.blit = Blitter(self.fig, [self.t_title, self.msg])

    def _lines(self, label, i):
        if label not in self.lines:
            c = f"C{i}"
            a = self.ax
            with styled():
                self.lines[label] = (a[0].plot([], [], c, label=label)[0],
                                     a[1].plot([], [], c, label=label)[0],
                                     a[1].plot([], [], c + ":")[0],
                                     a[2].plot([], [], c, label=label)[0])
                for ax in a:
                    ax.legend(loc="upper left", fontsize=8.5)
            for line in self.lines[label]:
                self.blit.add(line)
            self.blit.invalidate()       # the legends changed
        return self.lines[label]

    def show(self, view: MuView) -> None:
        """Put ``view``'s curves (or its message) on the figure."""
        for ls in self.lines.values():
            for line in ls:
                line.set_data([], [])
        if not view.ok:
            self.msg.set_text(view.message)
            self.msg.set_visible(True)
            return
        self.msg.set_visible(False)
        for i, (label, rb) in enumerate(view.curves.items()):
            rs, rp, np_, run = self._lines(label, i)
            rs.set_data(rb["omega"], rb["RS"]["mu"])
            rp.set_data(rb["omega"], rb["RP"]["mu"])
            np_.set_data(rb["omega"], rb["NP"]["mu"])
            if label in view.responses:
                t, e, _ = view.responses[label]
                run.set_data(t, e)
        top = max(float(np.nanmax(rb[k]["mu"])) for rb in view.curves.values() for k in ("RS", "RP", "NP"))
        changed = False
        for a in self.ax[:2]:
            changed |= fit_limits(a, 0.0, top, log=False)
        t_end = max((float(r[0][-1]) for r in view.responses.values()), default=2.0)
        if t_end > self.ax[2].get_xlim()[1]:
            self.ax[2].set_xlim(0.0, t_end)
            changed = True
        if changed:
            self.blit.invalidate()
        self.t_title.set_text(f"6 V disturbance, all-pass $T_A$ = {view.T_A * 1e3:.1f} ms")

    def png(self) -> bytes:
        """The figure as PNG bytes (the curves over the kept background)."""
        return self.blit.png()


def mu_widget(controllers: dict, weights: HinfWeights | None = None):
    """Sliders for the performance weights and T_A redraw the RS/NP/RP curves of ``controllers``
    (label -> K) and their all-pass disturbance responses (no synthesis) on one persistent figure
    (an ``ipywidgets.Image``); the button re-runs the D-K iteration for the current weights and T_A,
    showing each iteration as it finishes, and adds the new controller."""
    import ipywidgets as w
    base = weights or DEFAULT_WEIGHTS
    sliders = {k: make_slider(spec, getattr(base, k)) for k, spec in WEIGHT_SPECS.items()}
    ta = make_slider(TA_MU_SPEC, 0.004)
    button = w.Button(description="run D-K iteration (current weights and T_A)",
                      layout=w.Layout(width="auto"), button_style="primary")
    log, status = w.HTML(), w.HTML(layout=w.Layout(min_height="1.6em"))
    image = w.Image(format="png")
    plot = MuFigure()
    ctrl = dict(controllers)

    def current():
        return base.with_(**{k: s.value for k, s in sliders.items()})

    def redraw(_=None):
        with Busy(status, "mu analysis and the all-pass runs"):
            view = mu_analysis_update(ctrl, current(), ta.value)
            plot.show(view)
            png = plot.png()
        status.value = (f"<b>{html.escape(view.message)}</b> "
                        f"<span style='color:#666'>({view.seconds:.2f} s)</span>")
        image.value = png

    def run(_):
        lines = []

        def progress(text):
            lines.append(html.escape(text))
            log.value = "<pre style='margin:0'>" + "\n".join(lines) + "</pre>"

        button.disabled = True
        button.description = "D-K iteration running ..."
        progress(f"D-K iteration for T_A = {ta.value * 1e3:.2f} ms started")
        try:
            d = mu_run(current(), ta.value, progress=progress)
        finally:
            button.disabled = False
            button.description = "run D-K iteration (current weights and T_A)"
        if d is not None:
            ctrl[f"mu (T_A = {ta.value * 1e3:.1f} ms)"] = d.K
            redraw()

    for s in list(sliders.values()) + [ta]:
        s.observe(redraw, names="value")
    button.on_click(run)
    redraw()
    box = w.VBox([_weight_box(sliders, WEIGHT_SPECS, [slider_row(ta, TA_MU_SPEC)]), button, log,
                  status, image])
    box.sliders, box.ta, box.button, box.dk_log, box.status = sliders, ta, button, log, status
    box.redraw, box.run, box.image, box.plot = redraw, run, image, plot
    return box
