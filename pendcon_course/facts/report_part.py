"""The facts' part of ``python -m pendcon_course report``: ``summary["facts"]``, the paper's claims as
``facts --json`` gives them for the rig the report runs on (so the report and ``facts`` cannot
disagree)."""
from __future__ import annotations

from . import check_all, facts_json

__all__ = ["contribute"]


def contribute(ctx, ids=None) -> None:
    """Add ``summary["facts"]`` (the CONTRACT's facts object) for the active rig to ``ctx``."""
    from .. import parameters
    name = "course"
    try:
        from .. import rigs
        name = rigs.active().name
    except Exception:  # noqa: BLE001 - without rig profiles the course's rig is the only one
        pass
    ctx.summary["facts"] = facts_json(check_all(parameters.NOMINAL, ids=ids), name)
