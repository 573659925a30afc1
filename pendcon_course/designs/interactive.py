"""The slider callbacks of notebooks 03 and 04, in the package so they are tested and benchmarked.

:class:`DesignExplorer` redesigns a controller for the slider values, then redraws three panels:
the closed-loop pole map on the plant with the IdHFDyn (and the nominal one), the Nyquist curve of
L_i = -K G with the circle of radius 1 around -1 (paper Sect. III), and the response to the 6 V input
disturbance on the nonlinear plant with the IdHFDyn and the voltage limit. A status line says, in
words, whether the design is stable. A ``motor`` switch (``"course"`` or ``"strong"``, see
:mod:`pendcon_course.designs.motor_strength`) puts the same design, in torque terms, on the
strong-motor variant: the slider values stay those of the course motor (r is converted with
:func:`~pendcon_course.designs.motor_strength.torque_equivalent_r`), so the poles and the Nyquist curve
do not move and only the 6 V run changes. Any failure (a refused setting, a Riccati equation without a
solution, a simulation error) becomes a message in the status line and in the figure, never a
traceback, and the explorer keeps working for the next slider value.

Speed: the preview run uses the integration step 1/rho (rho the spectral radius of the loop's linear
part, so |h lambda| <= 1 as the simulator requires) instead of the simulator's default
min(1e-4 s, 1/rho), over :data:`PREVIEW_T_FINAL` s; ``tests/test_designs_interactive.py`` checks it
against the full-accuracy run. ``benchmarks/bench_sliders.py`` times a slider change to the redrawn
figure.
"""
from __future__ import annotations

import html
from functools import lru_cache

import numpy as np

from matplotlib.ticker import FixedFormatter, FixedLocator

try:  # small matrices: a multi-threaded BLAS only adds overhead (10x here); optional
    from threadpoolctl import threadpool_limits
except ImportError:  # pragma: no cover - without it the callback is just slower
    from contextlib import nullcontext

    def threadpool_limits(*_a, **_k):
        return nullcontext()

from ..agg_figure import agg_figure, png_bytes, styled
from ..figstyle import DPI
from ..sliders import Busy, SliderSpec, make_slider, slider_row
from ..actuator import chain_lti
from ..mechanics import V_EPS
from ..evaluation import (FALL_ANGLE, closed_loop_poles, evaluation_plants, loop_response,
                          settling_time)
from ..simulate import _spectral_radius, simulate
from .h2 import H2_DEFAULTS, h2
from .lq import LQ_DEFAULTS, lq
from .motor_strength import MOTORS, torque_equivalent_r
from .pole_placement import pole_placement

__all__ = ["DesignExplorer", "KINDS", "PREVIEW_T_FINAL", "preview_response", "SLIDERS"]

PREVIEW_T_FINAL = 4.0
"""Length [s] of the disturbance preview."""
FIG_DPI = DPI
"""Resolution of the explorer's figure: the course style's (:mod:`pendcon_course.figstyle`)."""
PREVIEW_H_MAX = 5e-4
"""Largest integration step [s] of the preview (the simulator makes it divide the sample time)."""
PREVIEW_SAMPLE_TIME = 2e-3
"""Log (and controller input) sample time [s] of the preview; the controller is continuous."""

KINDS = {
    "pole_placement": (pole_placement, {"lam": 0.5, "gamma": 0.05}),
    "lq": (lq, {"r": LQ_DEFAULTS["r"], "q_e": LQ_DEFAULTS["q_e"], "gamma": LQ_DEFAULTS["gamma"]}),
    "h2": (h2, {"sigma_w": H2_DEFAULTS["sigma_w"], "r": H2_DEFAULTS["r"], "q_e": H2_DEFAULTS["q_e"]}),
}
"""Design kind -> (design function, default slider values)."""

SLIDERS = {
    "lam": SliderSpec(r"$\lambda$", "-", 0.2, 1.5, 0.02,
                      "pole radii = lambda x (omega_1, omega_2): larger is faster and stiffer"),
    "gamma": SliderSpec(r"$\gamma$", "-", 0.01, 0.5, 0.01,
                        "differentiator lag T_0/T_D: small is a sharper derivative, more noise"),
    "r": SliderSpec(r"$r$", "m²/V²", 1e-6, 10.0, 0.25,
                    "weight of u² in the LQ cost: large is cheap, slow control", log=True),
    "q_e": SliderSpec(r"$q_e$", "m/(rad s)", 1e-2, 10.0, 0.1,
                      "weight of the integrator state: large removes the offset faster", log=True),
    "sigma_w": SliderSpec(r"$\sigma_w$", "N²m²s", 1e-11, 1e-3, 0.25,
                          "torque-noise density of the Kalman filter: large is fast, LQ-like", log=True),
}
"""Slider name -> :class:`pendcon_course.sliders.SliderSpec` (symbol, unit, range, one-line help)."""


@lru_cache(maxsize=16)
def _chain_radius(actuator) -> float:
    c = chain_lti(actuator.with_(delay=0.0))
    return float(np.max(np.abs(np.linalg.eigvals(c.A)))) if c.nstates else 0.0


def preview_step(K, plant, poles=None) -> float:
    """The preview's integration step [s]: min(PREVIEW_H_MAX, 1/rho), rho the largest |eigenvalue|
    of the loop's linear parts (actuator chain, controller, linearised closed loop, regularised
    friction), as :mod:`pendcon_course.simulate` estimates it."""
    if poles is None:
        return min(PREVIEW_H_MAX, 1.0 / max(_spectral_radius(plant, K, "up-up"), 1e-9))
    p = plant.params
    rho = [_chain_radius(plant.actuator), float(np.max(np.abs(poles)))]
    if K.nstates:
        rho.append(float(np.max(np.abs(np.linalg.eigvals(K.A)))))
    if plant.friction:
        rho.append(max(p.r_phi_c, p.r_psi_c) / V_EPS / min(p.J2, p.J1(plant.config)))
    return min(PREVIEW_H_MAX, 1.0 / max(max(rho), 1e-9))


def preview_response(K, plant, d: float = 6.0, t_final: float = PREVIEW_T_FINAL, poles=None):
    """The fast disturbance run of the widget (see the module docstring for the step); ``poles``:
    the closed-loop eigenvalues on ``plant`` if already known."""
    h = preview_step(K, plant, poles)
    return simulate(plant, controller=K, t_final=t_final, sample_time=PREVIEW_SAMPLE_TIME, disturbance=d,
                    equilibrium="up-up", h=h, abort_angle=FALL_ANGLE)


def _squash(x):
    """The pole map's coordinate: sign(x) log10(1 + |x|) (linear near 0, logarithmic far out)."""
    x = np.asarray(x, float)
    return np.sign(x) * np.log10(1.0 + np.abs(x))


class DesignExplorer:
    """Slider callback state for one design kind (``pole_placement``, ``lq`` or ``h2``).

    Parameters
    ----------
    kind : which design.
    fig : a matplotlib Figure to draw into (default: a new 9 x 3.2 inch figure with three axes).

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> from pendcon_course.designs.interactive import DesignExplorer
    >>> ex = DesignExplorer("pole_placement")
    >>> ex.update(lam=1.0).startswith("UNSTABLE")
    True
    >>> ex.update(gamma=2.0).startswith("DESIGN FAILED")
    True
    """

    def __init__(self, kind: str = "pole_placement", fig=None, t_final: float = PREVIEW_T_FINAL,
                 motor: str = "course"):
        if kind not in KINDS:
            raise ValueError(f"unknown design kind {kind!r}: use one of {', '.join(KINDS)}")
        self.kind = kind
        self.design_fn, defaults = KINDS[kind]
        self.values = dict(defaults)
        self.t_final = float(t_final)
        self.set_motor(motor)
        # log grid plus a dense band around the IdHFDyn resonance (its loop has a sharp peak there)
        res = self.plant.actuator.resonance
        w0 = res.omega if res is not None else 2600.0
        self.omega = np.unique(np.concatenate([np.logspace(-1, 4.5, 400),
                                               np.linspace(0.6 * w0, 1.5 * w0, 400)]))
        if fig is None:
            fig = agg_figure((11.0, 3.8), FIG_DPI, 3, left=0.065, right=0.945, bottom=0.15, top=0.9,
                             wspace=0.5)
        self.fig = fig
        self.ax_pz, self.ax_ny, self.ax_t = fig.axes[:3]
        self._setup_axes()
        self.status = ""
        self.last = None

    def set_motor(self, motor: str) -> None:
        """Switch to the ``"course"`` motor or the ``"strong"``-motor variant (same designs in torque terms)."""
        if motor not in MOTORS:
            raise ValueError(f"unknown motor {motor!r}: use one of {', '.join(MOTORS)}")
        self.motor, self.params = motor, MOTORS[motor]
        plants = evaluation_plants(params=self.params)
        self.plant, self.nominal = plants["extended"], plants["nominal"]

    def _design_args(self, vals: dict) -> dict:
        """The design function's arguments for slider values given in course-motor terms."""
        args = dict(vals, params=self.params)
        if "r" in args:
            args["r"] = torque_equivalent_r(args["r"], self.params)
        return args

    # ----- drawing -----
    def _setup_axes(self):
        with styled():
            self._setup_axes_styled()

    def _setup_axes_styled(self):
        a = self.ax_pz
        self.l_pn, = a.plot([], [], "o", mfc="none", color="C0", ms=5, label="nominal")
        self.l_pe, = a.plot([], [], "x", color="C3", ms=6, label="with IdHFDyn")
        a.axvline(0, color="k", lw=0.6)
        # fixed limits and ticks in the compressed coordinate (fast redraw, poles from 0.1 to 1e4)
        ticks = np.array([-1000.0, -100.0, -10.0, -1.0, 0.0, 1.0, 10.0, 100.0, 1000.0])
        labels = ["-1e3", "", "-10", "", "0", "", "10", "", "1e3"]
        for axis in (a.xaxis, a.yaxis):
            axis.set_major_locator(FixedLocator(_squash(ticks)))
            axis.set_major_formatter(FixedFormatter(labels))
        a.set_xlim(_squash(-5000.0), _squash(500.0))
        a.set_ylim(_squash(-5000.0), _squash(5000.0))
        a.set_xlabel("Re s [1/s] (log-compressed)")
        a.set_ylabel("Im s [rad/s] (log-compressed)")
        a.legend(loc="upper left")
        a.set_title("closed-loop poles")
        n = self.ax_ny
        th = np.linspace(0, 2 * np.pi, 200)
        n.plot(-1 + np.cos(th), np.sin(th), ":", color="0.5", lw=0.8)
        n.plot([-1], [0], "k+")
        self.l_ny, = n.plot([], [], color="C0", lw=1.0)
        self.l_ny2, = n.plot([], [], color="C0", lw=0.6, ls="--")
        n.set_xlim(-4, 2)
        n.set_ylim(-3, 3)
        n.set_aspect("equal", adjustable="box")
        n.set_xlabel("Re $L_i$")
        n.set_ylabel("Im $L_i$")
        n.set_title("Nyquist of $L_i$ (with IdHFDyn)")
        t = self.ax_t
        self.l_phi, = t.plot([], [], color="C0", lw=1.0, label=r"$\varphi - \pi$ [rad]")
        self.ax_u = t.twinx()
        self.l_u, = self.ax_u.plot([], [], color="C1", lw=0.6, label="$u$ [V]")
        t.set_xlim(0, self.t_final)
        t.set_ylim(-1.05, 1.05)
        self.ax_u.set_ylim(-25, 25)
        t.yaxis.set_major_locator(FixedLocator([-1, -0.5, 0, 0.5, 1]))
        self.ax_u.yaxis.set_major_locator(FixedLocator([-20, -10, 0, 10, 20]))
        n.xaxis.set_major_locator(FixedLocator([-4, -2, 0, 2]))
        n.yaxis.set_major_locator(FixedLocator([-2, 0, 2]))
        t.set_xlabel("t [s]")
        t.set_ylabel(r"$\varphi - \pi$ [rad]", color="C0")
        self.ax_u.set_ylabel("$u$ [V]", color="C1")
        self.t_title = t.text(0.5, 1.02, "6 V disturbance", transform=t.transAxes, ha="center",
                              va="bottom", fontsize=11)
        self.msg = self.fig.text(0.5, 0.5, "", ha="center", va="center", fontsize=11, color="C3",
                                 bbox={"fc": "w", "ec": "C3"}, visible=False)
        self._animated = [self.l_pn, self.l_pe, self.l_ny, self.l_ny2, self.l_phi, self.l_u,
                          self.t_title, self.msg]
        for a in self._animated:
            a.set_animated(True)
        self._bg = None

    def _clear(self):
        for line in (self.l_pn, self.l_pe, self.l_ny, self.l_ny2, self.l_phi, self.l_u):
            line.set_data([], [])

    # ----- the callback -----
    def compute(self, **values) -> dict:
        """Design and evaluate for ``values`` (merged into the current ones); raises on failure."""
        vals = {**self.values, **values}
        with threadpool_limits(1):
            design = self.design_fn(**self._design_args(vals))
            K = design.K
            pe = closed_loop_poles(K, self.plant)
            pn = closed_loop_poles(K, self.nominal)
            L = loop_response(K, self.plant, self.omega)
            run = preview_response(K, self.plant, t_final=self.t_final, poles=pe)
        return {"values": vals, "design": design, "poles_ext": pe, "poles_nom": pn, "L": L, "run": run}

    def verdict(self, r: dict) -> str:
        """The status line, in words."""
        pe, pn, run = r["poles_ext"], r["poles_nom"], r["run"]
        ie = int(np.argmax(pe.real))
        stable_e, stable_n = pe[ie].real < 0, np.max(pn.real) < 0
        dist = float(np.min(np.abs(1.0 + r["L"])))
        if stable_e:
            head = f"STABLE with the IdHFDyn (slowest pole Re = {pe[ie].real:.3g} 1/s)"
        else:
            head = (f"UNSTABLE with the IdHFDyn: pole at {pe[ie].real:.3g} {'+-' if pe[ie].imag else '+'}"
                    f" {abs(pe[ie].imag):.4g}j 1/s")
        nom = "stable" if stable_n else "unstable"
        err = run.phi - np.pi
        if run.aborted:
            dist_txt = f"6 V disturbance: the pendulum FALLS at t = {run.t[-1]:.2f} s"
        else:
            ts = settling_time(run.t, err)
            dist_txt = (f"6 V disturbance: survives, peak |phi - pi| = {np.max(np.abs(err)):.3f} rad, "
                        + (f"settles in {ts:.2f} s" if ts is not None else "not settled in the run"))
        motor = "" if self.motor == "course" else f" (strong motor, c_a = {self.params.c_a:g} N m/A)"
        return f"{head}; nominal model: {nom}; Nyquist distance to -1: {dist:.2f}; {dist_txt}{motor}"

    def update(self, **values) -> str:
        """The slider callback: redesign, redraw (artists only) and return the status line.
        ``motor="course"|"strong"`` among the values switches the motor first."""
        try:
            if "motor" in values:
                self.set_motor(values.pop("motor"))
            r = self.compute(**values)
        except Exception as exc:  # noqa: BLE001 - a student's setting must never raise in the widget
            text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            self.status = f"DESIGN FAILED: {text}"
            self.last = None
            self._clear()
            self.msg.set_text("\n".join(self.status[i:i + 70] for i in range(0, len(self.status), 70)))
            self.msg.set_visible(True)
            self.t_title.set_text("no design")
            return self.status
        self.values = r["values"]
        self.last = r
        self.msg.set_visible(False)
        pe, pn = r["poles_ext"], r["poles_nom"]
        self.l_pn.set_data(_squash(pn.real), _squash(pn.imag))
        self.l_pe.set_data(_squash(pe.real), _squash(pe.imag))
        L = r["L"]
        self.l_ny.set_data(L.real, L.imag)
        self.l_ny2.set_data(L.real, -L.imag)
        run = r["run"]
        self.l_phi.set_data(run.t, run.phi - np.pi)
        self.l_u.set_data(run.t, run.u)
        self.status = self.verdict(r)
        ok = self.status.startswith("STABLE") and not run.aborted
        where = "IdHFDyn" if self.motor == "course" else "IdHFDyn, strong motor"
        self.t_title.set_text(f"6 V disturbance, {where}: " + ("survives" if not run.aborted else "FALLS"))
        self.t_title.set_color("C2" if ok else "C3")
        return self.status

    def redraw(self) -> None:
        """Redraw the figure on its canvas: the static parts once, then only the changing artists
        (blitting: the axes' limits and ticks are fixed, so the background never changes)."""
        canvas = self.fig.canvas
        if not getattr(canvas, "supports_blit", False):
            canvas.draw_idle()
            return
        size = canvas.get_width_height()
        if self._bg is None or self._bg_size != size:
            canvas.draw()
            self._bg, self._bg_size = canvas.copy_from_bbox(self.fig.bbox), size
        canvas.restore_region(self._bg)
        for a in self._animated:
            self.fig.draw_artist(a)
        canvas.blit(self.fig.bbox)

    def snapshot_png(self) -> bytes:
        """The canvas as PNG bytes after :meth:`redraw` (the blit is the render; light compression)."""
        self.redraw()
        return png_bytes(self.fig, render=not getattr(self.fig.canvas, "supports_blit", False))

    # ----- the widget -----
    def widget(self, output_figure: bool = True):
        """An ipywidgets VBox: one slider per design parameter (symbol, unit, one-line help), the motor
        switch, the status line and the figure.

        ``output_figure=True``: the figure is an ``ipywidgets.Image`` holding a PNG of the blitted
        canvas (:meth:`snapshot_png`): one binary message per slider change, works with the inline
        backend, and its last picture is saved with the notebook's widget state.
        ``False``: the figure's own canvas is redrawn (blitting; use with ``%matplotlib widget`` and
        show ``explorer.fig.canvas`` next to the box).
        While a callback runs the status line says so.
        """
        import ipywidgets as w
        sliders = {name: make_slider(SLIDERS[name], value) for name, value in self.values.items()}
        motor = w.ToggleButtons(options=list(MOTORS), value=self.motor, description="motor",
                                tooltips=[f"c_a = {p.c_a:g} N m/A" for p in MOTORS.values()],
                                style={"description_width": "110px"})
        status = w.HTML(layout=w.Layout(min_height="2.6em"))
        image = w.Image(format="png")

        def redraw(change=None):
            vals = {k: s.value for k, s in sliders.items()}
            with Busy(status, "redesigning and simulating the 6 V disturbance"):
                text = self.update(motor=motor.value, **vals)
                if output_figure:
                    png = self.snapshot_png()
                else:
                    self.redraw()
            # green only when the loop is stable AND the pendulum survives the 6 V run (as the panel title)
            ok = text.startswith("STABLE") and self.last is not None and not self.last["run"].aborted
            color = "green" if ok else "crimson"
            status.value = f"<b style='color:{color}'>{html.escape(text)}</b>"
            if output_figure:
                image.value = png

        for s in (*sliders.values(), motor):
            s.observe(redraw, names="value")
        redraw()
        rows = [slider_row(sliders[k], SLIDERS[k]) for k in sliders]
        box = w.VBox([*rows, motor, status] + ([image] if output_figure else []))
        box.sliders, box.motor, box.status, box.redraw, box.image = sliders, motor, status, redraw, image
        return box
