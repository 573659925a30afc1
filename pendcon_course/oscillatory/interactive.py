"""The notch-weight slider of notebook 07, in the package so it is tested.

:class:`NotchExplorer` re-synthesises ``hinf_notch`` for the slider values (w_s, d_N, w_d) and redraws
three panels: the singular value of G S_o and |T_i| (Fig. 5.1's quantities) against the constant-W_d
design, the closed-loop poles near the spring frequency on the spring plant (the spring pair marked),
and the *linear* response of phi to the spring released from z_max (the closed loop on the linearised
spring plant, computed exactly with the matrix exponential: milliseconds, unlike the nonlinear run).
A status line says, in words, the spring-pole damping and which of criteria 1-2 hold, and the spring's
share of phi at z_max (the mode shape, see :mod:`pendcon_course.oscillatory.criteria`). Any failure
(a refused weight, no H-infinity controller) becomes a message in the status line and the figure,
never a traceback; the explorer keeps working for the next values.
"""
from __future__ import annotations

import html

import numpy as np
from scipy.linalg import expm

from ..agg_figure import Blitter, agg_figure, styled
from ..figstyle import DPI
from ..sliders import Busy, SliderSpec, make_slider, slider_row
from ..evaluation import closed_loop_matrix, closed_loop_poles
from ..parameters import NOMINAL
from .criteria import MODERATE_SHIFT, SMALL_DAMPING, mode_shape_ratio, pendulum_pole_shift, spring_mode
from .designs import NOTCH_DEFAULTS, hinf_bar, hinf_notch
from .figures import gso_ti
from .plants import spring_frequency, spring_plant

__all__ = ["NotchExplorer", "SLIDERS", "linear_deflection", "FIG_DPI"]

FIG_DPI = DPI
"""Resolution of the explorer's figure: the course style's (:mod:`pendcon_course.figstyle`)."""
SLIDERS = {
    "w_s": SliderSpec(r"$\omega_s$", "rad/s", 10.0, 25.0, 0.1,
                      "centre of the notch in W_d: where the spring is weighted heavily"),
    "d_N": SliderSpec(r"$d_N$", "-", 0.05, 0.9, 0.05,
                      "damping of the notch: small is a narrow, deep notch"),
    "w_d": SliderSpec(r"$w_d$", "V", 10.0, 1000.0, 10.0,
                      "height of W_d at the notch: large rejects the spring harder", fmt=".0f"),
}
"""Slider name -> :class:`pendcon_course.sliders.SliderSpec` (symbol, unit, range, one-line help)."""
_OMEGA = np.logspace(-1, 4, 300)


def linear_deflection(K, t_final: float = 8.0, dt: float = 0.005, z0: float | None = None):
    """(t [s], phi - pi [rad], z [m]) of the linearised spring loop released from z = ``z0`` at rest.

    Exact discretisation x_{k+1} = expm(A dt) x_k of the closed loop (plant, actuator and controller
    states) with the voltage limit and friction left out.
    """
    z0 = NOMINAL.z_max if z0 is None else float(z0)
    A, _, C, _ = closed_loop_matrix(K, spring_plant())
    labels = list(spring_plant().linear("up-up").state_labels)
    x = np.zeros(A.shape[0])
    x[labels.index("z")] = z0
    Ad = expm(A * dt)
    n = int(round(t_final / dt)) + 1
    X = np.empty((n, x.size))
    for k in range(n):
        X[k] = x
        x = Ad @ x
    return np.arange(n) * dt, X @ C[1], X[:, labels.index("z")]


class NotchExplorer:
    """Slider callback state for the notch weight W_d of ``hinf_notch``.

    Examples
    --------
    >>> from pendcon_course.oscillatory.interactive import NotchExplorer
    >>> ex = NotchExplorer()
    >>> ex.update(d_N=2.0).startswith("DESIGN FAILED")
    True
    """

    def __init__(self, fig=None):
        self.values = dict(NOTCH_DEFAULTS)
        self._ref = gso_ti(hinf_bar().K, _OMEGA)
        if fig is None:
            fig = agg_figure((11.0, 3.8), FIG_DPI, 3, left=0.06, right=0.985, bottom=0.15, top=0.9,
                             wspace=0.32)
        self.fig = fig
        self.ax_f, self.ax_p, self.ax_t = fig.axes[:3]
        self._setup()
        self.status = ""
        self.last = None

    def _setup(self):
        with styled():
            self._setup_styled()

    def _setup_styled(self):
        a = self.ax_f
        ws = spring_frequency()
        a.loglog(_OMEGA, self._ref[0], color="0.6", ls="--", lw=0.8, label="$G S_o$, const $W_d$")
        a.loglog(_OMEGA, self._ref[1], color="0.6", ls=":", lw=0.8, label="$T_i$, const $W_d$")
        self.l_g, = a.loglog([], [], color="C3", label="$G S_o$ [rad/V]")
        self.l_t, = a.loglog([], [], color="C0", label="$T_i$ [-]")
        a.axvline(ws, color="0.7", lw=0.8)
        a.set_xlim(_OMEGA[0], _OMEGA[-1])
        a.set_ylim(1e-4, 20)
        a.set_xlabel(r"$\omega$ [rad/s]")
        a.legend(loc="lower left", fontsize=8.5)
        a.set_title("notch design vs constant $W_d$")
        p = self.ax_p
        p.axvline(0, color="k", lw=0.6)
        p.axhline(ws, color="0.7", lw=0.8, ls=":")
        self.l_pp, = p.plot([], [], "x", color="C0", ms=5, label="closed loop (spring plant)")
        self.l_ps, = p.plot([], [], "o", mfc="none", color="C3", ms=8, label="spring pair")
        p.set_xlim(-8, 2)
        p.set_ylim(0, 25)
        p.set_xlabel("Re s [1/s]")
        p.set_ylabel("Im s [rad/s]")
        p.legend(loc="upper left", fontsize=8.5)
        p.set_title("poles near the spring frequency")
        t = self.ax_t
        self.l_phi, = t.plot([], [], color="C0", lw=0.8)
        t.set_xlim(0, 8)
        t.set_ylim(-0.05, 0.05)
        t.set_xlabel("t [s]")
        t.set_ylabel(r"$\varphi - \pi$ [rad]")
        self.t_title = t.set_title("linear loop, spring released from $z_{max}$")
        self.msg = self.fig.text(0.5, 0.5, "", ha="center", va="center", fontsize=11, color="C3",
                                 bbox={"fc": "w", "ec": "C3"}, visible=False)
        # fixed limits: only the curves, the poles, the panel title and the message are redrawn
        self.blit = Blitter(self.fig, [self.l_g, self.l_t, self.l_pp, self.l_ps, self.l_phi, self.t_title,
                                       self.msg])

    def compute(self, **values) -> dict:
        """Synthesise and evaluate for ``values`` (merged into the current ones); raises on failure."""
        unknown = set(values) - set(SLIDERS)
        if unknown:
            raise ValueError(f"unknown notch parameter(s) {', '.join(sorted(unknown))}: use w_s, d_N, w_d")
        vals = {**self.values, **values}
        d = hinf_notch(**vals)
        K = d.K
        poles = closed_loop_poles(K, spring_plant())
        mode = spring_mode(K)
        t, phi, _ = linear_deflection(K)
        g, ti = gso_ti(K, _OMEGA)
        return {"values": vals, "design": d, "poles": poles, "mode": mode, "t": t, "phi": phi,
                "gso": g, "ti": ti, "shift": pendulum_pole_shift(K),
                "a_spring": NOMINAL.z_max * mode_shape_ratio(mode.pole)}

    def verdict(self, r: dict) -> str:
        """The status line, in words."""
        m = r["mode"]
        unstable = np.max(r["poles"].real) >= 0
        head = ("UNSTABLE on the spring plant" if unstable else "STABLE on the spring plant")
        c1 = "holds" if r["shift"] <= MODERATE_SHIFT else "fails"
        c2 = "holds" if 0 < m.damping <= SMALL_DAMPING else "fails"
        return (f"{head}: spring poles {m.decay:.3f} +- {m.frequency:.2f}j 1/s, damping {m.damping:+.4f} "
                f"(criterion 2 {c2}); pendulum-pole shift {r['shift']:.2f} (criterion 1 {c1}); "
                f"spring's share of phi at z_max {1e3 * r['a_spring']:.1f} mrad; gamma "
                f"{r['design'].info['gamma']:.3g}, synthesis {r['design'].info['seconds']:.2f} s")

    def update(self, **values) -> str:
        """The slider callback: re-synthesise, update the artists, return the status line."""
        try:
            r = self.compute(**values)
        except Exception as exc:  # noqa: BLE001 - a student's setting must never raise in the widget
            text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            self.status = f"DESIGN FAILED: {text}"
            self.last = None
            for line in (self.l_g, self.l_t, self.l_pp, self.l_ps, self.l_phi):
                line.set_data([], [])
            self.msg.set_text("\n".join(self.status[i:i + 70] for i in range(0, len(self.status), 70)))
            self.msg.set_visible(True)
            return self.status
        self.values, self.last = r["values"], r
        self.msg.set_visible(False)
        self.l_g.set_data(_OMEGA, r["gso"])
        self.l_t.set_data(_OMEGA, r["ti"])
        p = r["poles"]
        self.l_pp.set_data(p.real, p.imag)
        self.l_ps.set_data([r["mode"].decay], [r["mode"].frequency])
        self.l_phi.set_data(r["t"], r["phi"])
        self.status = self.verdict(r)
        self.t_title.set_color("C3" if self.status.startswith("UNSTABLE") else "k")
        return self.status

    def snapshot_png(self) -> bytes:
        """The figure as PNG bytes: the changing artists over the kept background, light compression."""
        return self.blit.png()

    def widget(self):
        """An ipywidgets VBox: three sliders (symbol, unit, one-line help), the status line and the
        figure (an ``ipywidgets.Image`` holding a PNG: one binary message per change, saved with the
        notebook's widget state). The status line says when a synthesis is running."""
        import ipywidgets as w
        sliders = {k: make_slider(spec, self.values[k]) for k, spec in SLIDERS.items()}
        status = w.HTML(layout=w.Layout(min_height="2.6em"))
        image = w.Image(format="png")

        def redraw(change=None):
            with Busy(status, "synthesising the notch H-infinity controller"):
                text = self.update(**{k: s.value for k, s in sliders.items()})
                png = self.snapshot_png()
            color = "crimson" if text.startswith(("UNSTABLE", "DESIGN FAILED")) else "black"
            status.value = f"<b style='color:{color}'>{html.escape(text)}</b>"
            image.value = png

        for s in sliders.values():
            s.observe(redraw, names="value")
        redraw()
        box = w.VBox([*(slider_row(sliders[k], SLIDERS[k]) for k in sliders), status, image])
        box.sliders, box.status, box.redraw, box.image = sliders, status, redraw, image
        return box
