"""Model extensions by cause (the CONTRACT's diagnose vocabulary), and the one the course identified
from the bundled data (``data/``).

:func:`with_extension` builds a plant with an extension named as ``diagnose`` names it (the registry
:data:`pendcon_course.causes.CAUSES`: ``resonance``, ``delay``, ``actuator_lag``, ``gain``,
``friction``, ``parameters``, ``none``). The reference rig hides effects and the diagnosis fits
candidates through the same registry.

:func:`identified_resonance` is what ``simulate --model extended`` and ``plant.json``'s ``extension``
use. It reads ``pendcon_course/identified_extension.json``, written by
``python -m pendcon_course.identification.regenerate`` from the bundled data; without that file it
falls back to the paper's values (and says so in ``source``).
"""
from __future__ import annotations

import json
import os

from .actuator import PAPER_RESONANCE, Resonance
from .causes import CAUSES, get

__all__ = ["identified_resonance", "EXTENSION_FILE", "with_extension", "EXTENSION_CAUSES"]

EXTENSION_CAUSES = tuple(c.name for c in CAUSES.values() if c.kind != "verdict" or c.name == "none")
"""The causes a plant can be built with (the registry :data:`pendcon_course.causes.CAUSES` less
``unexplained``)."""


def with_extension(plant, cause: str, p: dict):
    """``plant`` (a :class:`pendcon_course.plant.Plant`) with the extension ``cause``, parameters ``p``
    (:meth:`pendcon_course.causes.Cause.apply`)."""
    c = get(cause)
    if c.name not in EXTENSION_CAUSES:
        raise ValueError(f"{cause!r} is a verdict, not a model change: use one of {', '.join(EXTENSION_CAUSES)}")
    return c.apply(plant, p)

EXTENSION_FILE = os.path.join(os.path.dirname(__file__), "identified_extension.json")


def identified_resonance() -> tuple[Resonance, str]:
    """(H(s) parameters, where they came from)."""
    if os.path.exists(EXTENSION_FILE):
        with open(EXTENSION_FILE, encoding="utf-8") as fh:
            d = json.load(fh)
        return Resonance(d["omega"], d["damping"], d["k"]), d.get("source", EXTENSION_FILE)
    return PAPER_RESONANCE, "paper eq. (2.3) (no identification result bundled)"
