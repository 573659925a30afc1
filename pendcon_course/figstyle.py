"""The course-wide figure style: one set of sizes, resolution and fonts for every figure a student sees.

At 100 % browser zoom a CSS pixel is one image pixel of an inline PNG, so text is readable when its
height in image pixels is: at :data:`DPI` = 100 a 10 pt tick label is about 14 px high (1 pt = DPI/72
px), a 9 pt legend 12.5 px. The default figure width (:data:`WIDTH` = 9.6 in, 960 px) fills the text
column of JupyterLab on a 1280 px wide screen without scaling. Earlier figures were drawn at 60-72 dpi
with 6-7 pt legends: 6-7 px text.

:func:`use` applies :data:`STYLE` to matplotlib's global rcParams; the notebooks call it once, in
their first cell (the inline backend adds no rc of its own in the pinned matplotlib-inline). The explorers' own Agg
figures take :data:`STYLE` through :func:`pendcon_course.agg_figure.agg_figure`, whatever the global
state. Change the look of the course here, nowhere else.
"""
from __future__ import annotations

__all__ = ["DPI", "WIDTH", "STYLE", "use", "figsize"]

DPI = 100
"""Resolution [dots per inch] of every figure shown in a notebook (1 in = DPI image pixels)."""
WIDTH = 9.6
"""Default figure width [in] (960 px at :data:`DPI`)."""

STYLE = {
    "figure.dpi": DPI,
    "savefig.dpi": DPI,
    "figure.figsize": (WIDTH, 3.6),
    "font.size": 10.5,
    "axes.titlesize": 11,
    "axes.labelsize": 10.5,
    "xtick.labelsize": 10,
    "ytick.labelsize": 10,
    "legend.fontsize": 9,
    "legend.framealpha": 0.85,
    "figure.titlesize": 11,
    "lines.linewidth": 1.3,
    "axes.grid": False,
    "grid.alpha": 0.3,
    "axes.spines.top": True,
    "axes.spines.right": True,
    "mathtext.fontset": "dejavusans",
}
"""matplotlib rcParams of the course style."""


def figsize(height: float, width: float = WIDTH) -> tuple[float, float]:
    """(width, height) [in] of a course figure ``height`` inches high."""
    return (float(width), float(height))


def use() -> None:
    """Apply :data:`STYLE` to matplotlib's global rcParams.

    Examples
    --------
    >>> import matplotlib
    >>> from pendcon_course import figstyle
    >>> figstyle.use()
    >>> matplotlib.rcParams["figure.dpi"] == figstyle.DPI
    True
    """
    import matplotlib
    matplotlib.rcParams.update(STYLE)
