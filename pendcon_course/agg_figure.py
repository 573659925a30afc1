"""A matplotlib figure for the notebooks' slider callbacks: Agg-backed and outside pyplot, so it works
under any backend, is never displayed twice by the notebook, and supports the blitted redraw."""
from __future__ import annotations

__all__ = ["agg_figure"]


def agg_figure(figsize, dpi, ncols: int, **adjust):
    """A Figure with its own Agg canvas and one row of ``ncols`` axes; ``adjust`` goes to
    ``subplots_adjust`` (left, right, bottom, top, wspace)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    fig.subplots(1, ncols)
    fig.subplots_adjust(**adjust)
    return fig
