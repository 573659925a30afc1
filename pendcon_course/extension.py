"""The model extension the course identified from the bundled data (``data/``).

:func:`identified_resonance` is what ``simulate --model extended`` and ``plant.json``'s ``extension``
use. It reads ``pendcon_course/identified_extension.json``, written by
``python -m pendcon_course.identification.regenerate`` from the bundled data; without that file it
falls back to the paper's values (and says so in ``source``).
"""
from __future__ import annotations

import json
import os

from .actuator import PAPER_RESONANCE, Resonance

__all__ = ["identified_resonance", "EXTENSION_FILE"]

EXTENSION_FILE = os.path.join(os.path.dirname(__file__), "identified_extension.json")


def identified_resonance() -> tuple[Resonance, str]:
    """(H(s) parameters, where they came from)."""
    if os.path.exists(EXTENSION_FILE):
        with open(EXTENSION_FILE, encoding="utf-8") as fh:
            d = json.load(fh)
        return Resonance(d["omega"], d["damping"], d["k"]), d.get("source", EXTENSION_FILE)
    return PAPER_RESONANCE, "paper eq. (2.3) (no identification result bundled)"
