"""``python -m pendcon_course report``: the whole course, headless, on the bundled data.

Writes ``DIR/plant.json``, ``DIR/controllers.json``, ``DIR/summary.json`` and the figures (PNG) as
``docs/reference.md`` describes, for the active rig profile (both JSON files record its name and the
sha256 of its file under ``"rig"``). The plant part is here; the other parts are contributed, in this order, by

1. :mod:`pendcon_course.identification.report_part` (the extension, fit_before/fit_after per file),
2. :mod:`pendcon_course.designs.report_part` (pole placement, LQ, H2 and their Sect. III figures),
3. :mod:`pendcon_course.robust.report_part` (H-infinity, mu, Fig. 4.2-4.5),
4. :mod:`pendcon_course.oscillatory.report_part` (the Sect. V bar designs and the notch W_d, Fig. 5.1-5.3),
5. :mod:`pendcon_course.facts.report_part` (``summary["facts"]``: every claim of the paper, as ``facts``),

each a ``contribute(ctx: ReportContext) -> None``. Every controller's closed-loop facts come from the
one evaluation :func:`pendcon_course.evaluation.controller_facts`, so they are comparable. Every JSON
file is strict JSON (:func:`strict_json`): a number that is not finite (a spring run that fell has no
rho) is written as null, and its path and reason go to the file's top-level ``"null_reasons"``.
"""
from __future__ import annotations

import importlib
import json
import os
from dataclasses import dataclass, field

import numpy as np

from .extension import identified_resonance
from .linearize import up_up
from .mechanics import state_names
from .parameters import NOMINAL
from .rigs import active as active_rig

__all__ = ["ReportContext", "run_report", "plant_json", "PARTS", "controller_json", "strict_json",
           "NULL_REASONS"]

PARTS = ("pendcon_course.identification.report_part",
         "pendcon_course.designs.report_part",
         "pendcon_course.robust.report_part",
         "pendcon_course.oscillatory.report_part",
         "pendcon_course.facts.report_part")


@dataclass
class ReportContext:
    """What the parts share: the output folder and the three JSON documents being built."""

    out: str
    plant: dict = field(default_factory=dict)
    controllers: dict = field(default_factory=dict)   # NAME -> CONTRACT entry
    summary: dict = field(default_factory=lambda: {"controllers": {}, "data": {}})
    figures: list = field(default_factory=list)        # paths written
    objects: dict = field(default_factory=dict)        # NAME -> control.StateSpace, for later parts

    def figure_path(self, name: str) -> str:
        """Where a figure called ``name`` (no extension) goes; registers it."""
        path = os.path.join(self.out, f"{name}.png")
        self.figures.append(path)
        return path


def _ss_json(sys, states):
    return {"A": np.asarray(sys.A).tolist(), "B": np.asarray(sys.B).tolist(),
            "C": np.asarray(sys.C).tolist(), "D": np.asarray(sys.D).tolist(), "states": states}


def plant_json(p=NOMINAL) -> dict:
    """The CONTRACT's ``plant.json`` (linearised mechanics alone at up-up, three configurations)."""
    res, source = identified_resonance()
    return {
        "parameters": p.as_dict() | {"k": p.k},
        "encoder_resolution": p.encoder_resolution,
        "pwm_time_constant": p.T_pwm,
        "u_max": p.u_max,
        "extension": {"omega": res.omega, "damping": res.damping, "k": res.k, "source": source},
        "up_up": _ss_json(up_up(p, "double"), state_names("double")),
        "up_up_bar": _ss_json(up_up(p, "bar"), state_names("bar")),
        "up_up_spring": _ss_json(up_up(p, "spring"), state_names("spring")),
        "conventions": {"input": "u [V], torque k*u about D1 (k = c_a k_i)",
                        "outputs": ["delta [rad]", "phi - pi [rad]"],
                        "states": "deviations from up-up (phi = pi, delta = 0); z [m], z_dot [m/s]"},
    }


def controller_json(K, settings: dict) -> dict:
    """One CONTRACT ``controllers.json`` entry for a StateSpace K (u = K y, y = (delta, phi))."""
    return {"A": np.asarray(K.A).tolist(), "B": np.asarray(K.B).tolist(),
            "C": np.asarray(K.C).tolist(), "D": np.asarray(K.D).tolist(),
            "sign": "u = K y", "inputs": ["delta", "phi"], "output": "u", "settings": settings}


NULL_REASONS = {
    "rho": "A_spring / A_friction is undefined: the friction run fell or the spring run ended before the "
           "lock-in window",
    "friction_amplitude": "the run kicked by 0.02 rad fell, so there is no permanent friction oscillation",
    "phi_spring_amplitude": "the deflection run ended before the lock-in window (0.5..3.5 s)",
    "measured_frequency": "the deflection run ended before the lock-in window (0.5..3.5 s)",
    "resonance_pole_real": "the loop has no pole above 1000 rad/s",
    "gain_margin": "the loop has no phase crossover",
    "phase_margin_deg": "the loop has no gain crossover",
}
"""Why a number of ``summary.json`` can be missing, by key (others get a generic reason)."""


def strict_json(obj, path: str = "", reasons: dict | None = None):
    """``(copy, reasons)``: ``obj`` with every non-finite float (NaN, +-Infinity, which strict JSON
    parsers refuse) replaced by None; ``reasons`` maps each such value's path ("a.b[2]") to one line
    saying why it is missing (:data:`NULL_REASONS`, else the value it had)."""
    reasons = {} if reasons is None else reasons
    if isinstance(obj, (np.floating, float)) and not np.isfinite(obj):
        key = path.rsplit(".", 1)[-1].split("[", 1)[0]
        reasons[path] = f"{NULL_REASONS.get(key, 'not a finite number')} (was {float(obj)!r})"
        return None, reasons
    if isinstance(obj, dict):
        return {k: strict_json(v, f"{path}.{k}" if path else str(k), reasons)[0] for k, v in obj.items()}, reasons
    if isinstance(obj, (list, tuple)):
        return [strict_json(v, f"{path}[{i}]", reasons)[0] for i, v in enumerate(obj)], reasons
    if isinstance(obj, np.ndarray):
        return strict_json(obj.tolist(), path, reasons)
    return obj, reasons


def write_json(path, obj):
    """Write ``obj`` to ``path`` as strict JSON (allow_nan=False): non-finite numbers become null, and their reasons
    go to a top-level ``"null_reasons"`` {path: reason} when there are any."""
    clean, reasons = strict_json(obj)
    if reasons and isinstance(clean, dict):
        clean["null_reasons"] = reasons
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(clean, fh, indent=1, default=_jsonable, allow_nan=False)
        fh.write("\n")


def _jsonable(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.bool_,)):
        return bool(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def run_report(out: str = "report") -> list[str]:
    """Run every part and write the JSON files and figures; returns the paths written."""
    os.makedirs(out, exist_ok=True)
    import matplotlib
    matplotlib.use("Agg")
    ctx = ReportContext(out)
    ctx.plant = plant_json()
    rig = active_rig().as_json()  # which profile (name and content hash) produced this report
    ctx.plant["rig"] = rig
    ctx.summary["rig"] = rig
    for name in PARTS:
        importlib.import_module(name).contribute(ctx)
    paths = []
    for fname, obj in (("plant.json", ctx.plant), ("controllers.json", ctx.controllers),
                       ("summary.json", ctx.summary)):
        path = os.path.join(out, fname)
        write_json(path, obj)
        paths.append(path)
    return paths + ctx.figures
