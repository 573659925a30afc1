"""The course's slider look: a symbol and a unit, a wide track, an engineering readout, one line saying
what the parameter does, and a busy line while a callback runs. Every explorer builds its sliders here.

ipywidgets renders ``$...$`` in a description with MathJax, so the symbols are the paper's
(``$\\lambda$``, ``$\\sigma_w$``, ``$W_d$``). Log sliders (a weight spanning decades) read out in SI
prefix notation (d3 format ``.3s``: ``10.0µ``, ``12.0k``), so a readout is never ``0.0000100``.
The track is :data:`TRACK_WIDTH` wide: on the 480 px track a 30 px drag moves lambda by about 0.08.
"""
from __future__ import annotations

import html
from dataclasses import dataclass

import numpy as np

__all__ = ["SliderSpec", "make_slider", "slider_row", "Busy", "TRACK_WIDTH", "DESCRIPTION_WIDTH"]

TRACK_WIDTH = "520px"
"""CSS width of a slider (description, track and readout)."""
DESCRIPTION_WIDTH = "110px"
"""CSS width of a slider's description (symbol and unit)."""


@dataclass(frozen=True)
class SliderSpec:
    """One slider: ``symbol`` (LaTeX allowed), ``unit`` ([-] for none), range, and a one-line ``help``.

    ``log``: ``lo``/``hi`` are the values themselves (not exponents) and ``step`` is in decades.
    """

    symbol: str
    unit: str
    lo: float
    hi: float
    step: float
    help: str
    log: bool = False
    fmt: str = ".2f"

    def description(self) -> str:
        """The slider's label, e.g. ``$\\lambda$ [-]``."""
        return f"{self.symbol} [{self.unit}]"


def make_slider(spec: SliderSpec, value: float, continuous_update: bool = False):
    """The ipywidgets slider of ``spec`` at ``value``."""
    import ipywidgets as w
    common = {"description": spec.description(), "continuous_update": continuous_update,
              "layout": w.Layout(width=TRACK_WIDTH), "style": {"description_width": DESCRIPTION_WIDTH},
              "tooltip": spec.help}
    if spec.log:
        return w.FloatLogSlider(value=value, base=10, min=float(np.log10(spec.lo)),
                                max=float(np.log10(spec.hi)), step=spec.step, readout_format=".3s",
                                **common)
    return w.FloatSlider(value=value, min=spec.lo, max=spec.hi, step=spec.step, readout_format=spec.fmt,
                         **common)


def slider_row(slider, spec: SliderSpec):
    """The slider with its one-line explanation to the right."""
    import ipywidgets as w
    note = w.HTML(f"<span style='color:#555'>{html.escape(spec.help)}</span>",
                  layout=w.Layout(margin="0 0 0 12px"))
    return w.HBox([slider, note])


class Busy:
    """Shows "computing ..." in an HTML status widget while a callback runs (``with Busy(status):``).

    The message goes to the browser before the computation starts (a widget update is sent at once),
    so the student sees that work is going on; the callback then overwrites the status with its result.
    """

    def __init__(self, status, what: str = "computing"):
        self.status, self.what = status, what

    def __enter__(self):
        self.status.value = (f"<span style='color:#666'>&#8987; {html.escape(self.what)} &hellip;</span>")
        return self

    def __exit__(self, *exc):
        return False
