"""Model extensions by cause (the CONTRACT's diagnose vocabulary), and the one the course identified
from the bundled data (``data/``).

:func:`with_extension` builds a plant with an extension named as ``diagnose`` names it: ``resonance``
(omega [rad/s], damping, k of H(s)), ``delay`` (tau [s]), ``actuator_lag`` (T [s]), ``gain``
(factor), ``friction`` (r_c [N m], r_v [N m s/rad] of joint 1), ``none``. The reference rig hides
effects and the diagnosis fits candidates through this one function.

:func:`identified_resonance` is what ``simulate --model extended`` and ``plant.json``'s ``extension``
use. It reads ``pendcon_course/identified_extension.json``, written by
``python -m pendcon_course.identification.regenerate`` from the bundled data; without that file it
falls back to the paper's values (and says so in ``source``).
"""
from __future__ import annotations

import json
import os

from .actuator import PAPER_RESONANCE, Resonance

__all__ = ["identified_resonance", "EXTENSION_FILE", "with_extension", "EXTENSION_CAUSES"]

EXTENSION_CAUSES = ("none", "resonance", "delay", "actuator_lag", "gain", "friction")


def with_extension(plant, cause: str, p: dict):
    """``plant`` (a :class:`pendcon_course.plant.Plant`) with the extension ``cause``, parameters ``p``."""
    if cause == "resonance":
        return plant.with_(resonance=Resonance(p["omega"], p["damping"], p["k"]))
    if cause == "delay":
        return plant.with_(delay=p["tau"])
    if cause == "actuator_lag":
        return plant.with_(lag=p["T"])
    if cause == "gain":
        return plant.with_(gain=p["factor"])
    if cause == "friction":
        return plant.with_(params=plant.params.with_(r_phi_c=p["r_c"], r_phi_v=p["r_v"]))
    if cause == "none":
        return plant
    raise ValueError(f"unknown cause {cause!r}: use one of {', '.join(EXTENSION_CAUSES)}")

EXTENSION_FILE = os.path.join(os.path.dirname(__file__), "identified_extension.json")


def identified_resonance() -> tuple[Resonance, str]:
    """(H(s) parameters, where they came from)."""
    if os.path.exists(EXTENSION_FILE):
        with open(EXTENSION_FILE, encoding="utf-8") as fh:
            d = json.load(fh)
        return Resonance(d["omega"], d["damping"], d["k"]), d.get("source", EXTENSION_FILE)
    return PAPER_RESONANCE, "paper eq. (2.3) (no identification result bundled)"
