"""A matplotlib figure for the notebooks' slider callbacks: Agg-backed and outside pyplot, so it works
under any backend, is never displayed twice by the notebook, and supports the blitted redraw. It is
drawn in the course style (:mod:`pendcon_course.figstyle`) whatever the global rcParams are, and
:func:`png_bytes` encodes its canvas for the browser."""
from __future__ import annotations

import io

import numpy as np

from .figstyle import DPI, STYLE

__all__ = ["agg_figure", "png_bytes", "styled", "Blitter", "fit_limits"]


def styled():
    """A context manager applying the course style (artists created inside take its fonts)."""
    import matplotlib
    return matplotlib.rc_context(STYLE)


def agg_figure(figsize, dpi: float | None = None, ncols: int = 1, nrows: int = 1, **adjust):
    """A Figure with its own Agg canvas and ``nrows`` x ``ncols`` axes; ``dpi`` default
    :data:`pendcon_course.figstyle.DPI`; ``adjust`` goes to ``subplots_adjust`` (left, right, bottom,
    top, wspace, hspace)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    with styled():
        fig = Figure(figsize=figsize, dpi=DPI if dpi is None else dpi)
        FigureCanvasAgg(fig)
        fig.subplots(nrows, ncols)
    fig.subplots_adjust(**adjust)
    return fig


def png_bytes(fig, render: bool = True) -> bytes:
    """The Agg canvas of ``fig`` as PNG bytes: one render (skipped with ``render=False`` when the
    canvas is already up to date, e.g. after a blit), then Pillow's light zlib level 1 (about 20 ms
    for an 1100 x 560 px figure, 95 kB; ``benchmarks/bench_browser.py`` times it)."""
    from PIL import Image
    if render:
        fig.canvas.draw()
    buf = np.asarray(fig.canvas.buffer_rgba())
    out = io.BytesIO()
    Image.fromarray(buf[..., :3]).save(out, format="png", compress_level=1)
    return out.getvalue()


class Blitter:
    """Redraw only the changing artists of a figure whose axes (limits, ticks, labels) stay fixed.

    The static part (axes, ticks, grids, labels: most of the render time, e.g. 0.3 s of a 2 x 2
    log-log figure) is rendered once and kept as a pixel background; :meth:`png` restores it, draws
    the ``artists`` (curves, titles that change) and encodes the canvas. Call :meth:`invalidate`
    after changing anything static (axis limits).

    Examples
    --------
    >>> fig = agg_figure((4, 3))
    >>> line, = fig.axes[0].plot([0, 1], [0, 1])
    >>> b = Blitter(fig, [line])
    >>> b.png()[:4] == b"\\x89PNG"
    True
    """

    def __init__(self, fig, artists):
        self.fig, self.artists = fig, list(artists)
        for a in self.artists:
            a.set_animated(True)
        self._bg = None

    def add(self, artist) -> None:
        """Make ``artist`` one of the redrawn ones (e.g. a curve added later)."""
        artist.set_animated(True)
        self.artists.append(artist)

    def invalidate(self) -> None:
        """The static part changed: render it again on the next :meth:`png`."""
        self._bg = None

    def png(self) -> bytes:
        """Background (rendered only if invalidated) plus the artists, as PNG bytes."""
        canvas = self.fig.canvas
        if self._bg is None:
            canvas.draw()
            self._bg = canvas.copy_from_bbox(self.fig.bbox)
        canvas.restore_region(self._bg)
        for a in self.artists:
            self.fig.draw_artist(a)
        return png_bytes(self.fig, render=False)


def fit_limits(ax, lo: float, hi: float, log: bool, margin: float = 0.05) -> bool:
    """Widen (never shrink) the y limits of ``ax`` so [lo, hi] fits; True if they changed (then the
    :class:`Blitter` background must be re-rendered). Shrinking is left out on purpose: limits that
    jump on every slider step make curves hard to compare."""
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return False
    y0, y1 = ax.get_ylim()
    if lo >= y0 and hi <= y1:
        return False
    if log:
        lo, hi = max(lo, 1e-12), max(hi, 1e-12)
        f = 10 ** margin
        ax.set_ylim(min(y0, lo / f), max(y1, hi * f))
    else:
        d = margin * max(hi - lo, 1e-12)
        ax.set_ylim(min(y0, lo - d), max(y1, hi + d))
    return True
