"""A visible "working ..." line for notebook cells that take more than a couple of seconds.

``with working("diagnosing the 7 records"):`` shows, under the cell, an hourglass, what is being
done and the elapsed time, ticking every :data:`TICK` s while the block runs, then "done in 6.3 s"
(or "failed after ..."). In a notebook it is an ipywidgets HTML line updated from a small timer
thread (widget updates travel on their own comm channel, so they reach the browser while the cell is
still running); without a notebook (plain Python, scripts) it prints one line when starting and one
when done.
"""
from __future__ import annotations

import html
import sys
import threading
import time
from contextlib import contextmanager

__all__ = ["working", "TICK"]

TICK = 0.25
"""Refresh interval of the elapsed time [s]."""


def _in_notebook() -> bool:
    try:
        from IPython import get_ipython
        ip = get_ipython()
        return ip is not None and getattr(ip, "kernel", None) is not None
    except ImportError:  # pragma: no cover
        return False


@contextmanager
def working(what: str, tick: float = TICK):
    """Show that ``what`` is being computed, with the elapsed time, while the block runs.

    Examples
    --------
    >>> with working("adding two numbers"):  # doctest: +ELLIPSIS
    ...     x = 1 + 1
    adding two numbers ...
    adding two numbers: done in ... s
    """
    t0 = time.perf_counter()
    if not _in_notebook():
        print(f"{what} ...", flush=True)
        try:
            yield
        except BaseException:
            print(f"{what}: failed after {time.perf_counter() - t0:.1f} s", flush=True)
            raise
        print(f"{what}: done in {time.perf_counter() - t0:.1f} s", flush=True)
        return
    import ipywidgets as w
    from IPython.display import display
    label = html.escape(what)
    line = w.HTML(f"<span style='color:#666'>&#8987; {label} &hellip;</span>")
    display(line)
    stop = threading.Event()

    def tick_loop():
        while not stop.wait(tick):
            line.value = (f"<span style='color:#666'>&#8987; {label} &hellip; "
                          f"{time.perf_counter() - t0:.1f} s</span>")

    th = threading.Thread(target=tick_loop, daemon=True)
    th.start()
    try:
        yield
    except BaseException:
        stop.set()
        th.join()
        line.value = (f"<span style='color:crimson'>&#10007; {label}: failed after "
                      f"{time.perf_counter() - t0:.1f} s</span>")
        raise
    stop.set()
    th.join()
    line.value = (f"<span style='color:#2a7a2a'>&#10003; {label}: done in "
                  f"{time.perf_counter() - t0:.1f} s</span>")
    sys.stdout.flush()
