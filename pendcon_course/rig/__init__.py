"""The rig adapter: one interface for the simulated rig, the real rig (serial or socket) and replays.

>>> from pendcon_course.rig import connect
>>> rig = connect()                      # the simulated reference rig, as fast as possible
>>> type(rig).__name__
'SimulatedRig'

``connect(url)``: ``None`` or ``"sim://"`` the simulated rig (``sim://?seed=3&realtime``); a serial
device (``/dev/ttyUSB0``, ``COM3``, with ``baudrate``) or ``socket://127.0.0.1:PORT`` the real rig or
its emulator (``python -m pendcon_course rig-emulator --port PORT``) over the wire protocol of
``docs/rig-protocol.md``; a recorded ``.csv`` file a replay rig.
"""
from __future__ import annotations

import os
from urllib.parse import parse_qs, urlparse

from .base import Measurement, Recording, Rig, RigError, RigFault, RigWarning, Status
from .experiment import Experiment, discretise

__all__ = ["connect", "Rig", "Measurement", "Recording", "RigError", "RigFault", "RigWarning",
           "Status", "Experiment", "discretise"]


def connect(url: str | None = None, *, seed: int | None = None, realtime: bool | None = None,
            baudrate: int = 921600, timeout: float = 2.0, **kw) -> Rig:
    """The rig at ``url`` (not yet opened: use ``with connect(...) as rig:``).

    Parameters
    ----------
    url : ``None`` / ``"sim://[?seed=N&realtime]"``: the simulated reference rig; a serial device
        or ``socket://host:port``: the real rig or the emulator; a ``.csv`` path: a replay rig.
    seed, realtime : for the simulated rig (override the URL's).
    baudrate : serial baud rate [bit/s] (ignored for sockets).
    timeout : [s] for the device's answers.
    """
    if url is None or str(url).startswith("sim://"):
        from .simulated import SimulatedRig
        q = parse_qs(urlparse(url or "sim://").query, keep_blank_values=True)
        s = seed if seed is not None else int(q.get("seed", ["0"])[0])
        rt = realtime if realtime is not None else ("realtime" in q)
        return SimulatedRig(seed=s, realtime=rt, **kw)
    url = os.fspath(url)
    if url.lower().endswith(".csv") or (os.path.isfile(url) and not url.startswith("/dev/")):
        from .replay import ReplayRig
        return ReplayRig(url, realtime=bool(realtime), **kw)
    from .serial_rig import SerialRig
    return SerialRig(url, baudrate=baudrate, timeout=timeout, **kw)
