"""Reading, validating and writing rig profiles (the package :mod:`pendcon_course.rigs` explains them)."""
from __future__ import annotations

import hashlib
import math
import os
import tomllib
from dataclasses import dataclass, fields

from ..dataio import DataError, read_bytes

__all__ = ["RigError", "RigProfile", "load", "loads", "active", "active_path", "course", "bundled",
           "BUNDLED", "dumps", "save", "show", "ENV", "FORMAT"]

FORMAT = 1
"""The profile format version this course reads (the ``pendcon-rig`` key)."""
ENV = "PENDCON_RIG"
"""Environment variable naming the active profile file."""
INPUTS = ("voltage", "torque")
BUNDLED = ("course", "former_course", "strong_motor", "short_link", "other_lab")
"""Profiles shipped with the course (files ``pendcon_course/rigs/NAME.toml``)."""
_HERE = os.path.dirname(os.path.abspath(__file__))  # the bundled NAME.toml files
_TOP_KEYS = ("pendcon-rig", "name", "input", "parameters")


class RigError(DataError):
    """An unusable rig profile; the message is one line: ``FILE: what is wrong``."""


RigError.__module__ = "pendcon_course.rigs"


@dataclass(frozen=True)
class RigProfile:
    """One physical rig: its name, its parameter set (SI), where it came from, and a content hash."""

    name: str
    parameters: PlantParameters
    path: str | None
    sha256: str
    given: tuple = ()
    """Names of the parameters the file itself sets (the rest are the course's)."""

    @property
    def input(self) -> str:
        """``"voltage"`` (u is the amplifier input [V]) or ``"torque"`` (u is the torque at D1 [N m])."""
        return getattr(self.parameters, "input", "voltage")

    def as_json(self) -> dict:
        """What a report records about the rig that produced it."""
        return {"name": self.name, "input": self.input, "sha256": self.sha256,
                "file": os.path.basename(self.path) if self.path else None}


# --- physical plausibility, by the unit each parameter carries (parameters.py is the one list) ---
_NONNEG_UNITS = {"kg": "a mass", "m": "a length", "kg m^2": "an inertia", "N m": "a friction coefficient",
                 "N m s/rad": "a friction coefficient"}
_POSITIVE = {"L": "a length", "c_a": "a torque constant", "k_i": "an amplifier gain",
             "encoder_resolution": "an encoder resolution", "u_max": "an input limit"}


def _parameters_module():
    """pendcon_course.parameters, imported on use: parameters.py imports this module to resolve NOMINAL,
    so it may be partially initialized here (PlantParameters and COURSE exist by then)."""
    from .. import parameters

    return parameters


def _param_fields():
    return {f.name: f for f in fields(_parameters_module().PlantParameters)}


def _check_value(where, name, value, field_):
    unit = field_.metadata.get("unit", "")
    shown = f"{value!r} {unit}".strip()
    if field_.type in (str, "str"):
        if not isinstance(value, str):
            raise RigError(f"{where}: parameter '{name}' must be a string, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RigError(f"{where}: parameter '{name}' must be a number [{unit}], got {value!r}")
    value = float(value)
    if name in _POSITIVE and not (math.isfinite(value) and value > 0) and not (
            name == "u_max" and value == math.inf):
        raise RigError(f"{where}: parameter '{name}' = {shown}: {_POSITIVE[name]} must be finite and > 0")
    if unit in _NONNEG_UNITS and not (math.isfinite(value) and value >= 0):
        raise RigError(f"{where}: parameter '{name}' = {shown}: {_NONNEG_UNITS[unit]} must be finite and >= 0")
    if not math.isfinite(value) and name != "u_max":
        raise RigError(f"{where}: parameter '{name}' = {shown}: must be finite")
    if name == "model_error" and not (0.0 <= value < 1.0):
        raise RigError(f"{where}: parameter 'model_error' = {value!r}: a relative model error must be "
                       f"in [0, 1) (0.03 for 3 % of the response)")
    if name.startswith("gear") and value == 0.0:
        raise RigError(f"{where}: parameter '{name}' = 0: a gear ratio must be non-zero (signed)")
    return value


def _hash(raw: bytes) -> str:
    return hashlib.sha256(raw).hexdigest()


def loads(text: str | bytes, path: str = "<string>") -> RigProfile:
    """Parse and validate a profile's text; ``path`` is only used in messages and the record."""
    raw = text.encode("utf-8") if isinstance(text, str) else text
    where = path
    try:
        doc = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise RigError(f"{where}: not UTF-8 text (a rig profile is a TOML text file)") from None
    except tomllib.TOMLDecodeError as exc:
        raise RigError(f"{where}: not valid TOML ({exc})") from None
    for key in doc:
        if key not in _TOP_KEYS:
            raise RigError(f"{where}: unknown key '{key}' (a profile has {', '.join(_TOP_KEYS)})")
    if "pendcon-rig" not in doc:
        raise RigError(f"{where}: missing 'pendcon-rig = {FORMAT}' (is this a PendCon rig profile?)")
    version = doc["pendcon-rig"]
    if isinstance(version, bool) or version != FORMAT:
        raise RigError(f"{where}: unsupported pendcon-rig = {version!r} (this course reads {FORMAT})")
    name = doc.get("name", os.path.splitext(os.path.basename(path))[0])
    if not isinstance(name, str) or not name.strip():
        raise RigError(f"{where}: 'name' must be a non-empty string, got {name!r}")
    kind = doc.get("input", "voltage")
    if kind not in INPUTS:
        raise RigError(f"{where}: unknown input {kind!r}: use \"voltage\" or \"torque\"")
    table = doc.get("parameters", {})
    if not isinstance(table, dict):
        raise RigError(f"{where}: 'parameters' must be a table ([parameters]), got {table!r}")
    known = _param_fields()
    changes = {}
    for key, value in table.items():
        if key == "input":
            raise RigError(f"{where}: 'input' goes at the top of the profile, not under [parameters]")
        if key not in known:
            raise RigError(f"{where}: unknown parameter '{key}' (see 'python -m pendcon_course rig show')")
        if isinstance(value, dict):
            raise RigError(f"{where}: parameter '{key}' must be a number, got a table")
        changes[key] = _check_value(where, key, value, known[key])
    if "input" in known:
        changes["input"] = kind
    elif kind != "voltage":  # pragma: no cover - the model grows torque input with the rotor terms
        raise RigError(f"{where}: input = \"torque\" is not supported by this version of the model")
    if kind == "torque" and "u_max" not in table:
        changes["u_max"] = math.inf  # CONTRACT: a torque rig without u_max has no limit
    try:
        params = _parameters_module().COURSE.with_(**changes)
    except (TypeError, ValueError) as exc:  # PlantParameters' own checks
        raise RigError(f"{where}: {exc}") from None
    given = tuple(k for k in table)
    return RigProfile(name=name.strip(), parameters=params, path=path, sha256=_hash(raw), given=given)


def load(path) -> RigProfile:
    """Read and validate one profile file; raise :class:`RigError` (one line) if unusable."""
    path = os.fspath(path)
    raw = read_bytes(path, "rig profile", RigError, missing="no such rig profile")
    return loads(raw, path)


def bundled(name: str) -> RigProfile:
    """One of the profiles shipped with the course (:data:`BUNDLED`)."""
    if name not in BUNDLED:
        raise RigError(f"{name}: no bundled rig of that name (bundled: {', '.join(BUNDLED)})")
    return load(os.path.join(_HERE, f"{name}.toml"))


def course() -> RigProfile:
    """The course's own rig (the reference rig that synthesized ``data/``)."""
    return bundled("course")


def active_path() -> str | None:
    """The file the active profile comes from: ``$PENDCON_RIG``, or None for the course's own rig."""
    value = os.environ.get(ENV, "").strip()
    return value or None


def course_rig_error(what: str) -> str | None:
    """The one-line refusal for ``what`` (a command that writes the course's own recordings from the
    course's reference rig) while another rig is active; None when the course's rig is active."""
    path = active_path()
    if path is None:
        return None
    return (f"{what} writes the course's bundled recordings, made by the course's own reference rig; "
            f"PENDCON_RIG names another rig ({path}): unset it first")


def active() -> RigProfile:
    """The active profile: ``$PENDCON_RIG`` (set by ``--rig FILE`` on the command line) or the course's."""
    path = active_path()
    return load(path) if path else course()


def _toml_value(v):
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if v == math.inf:
        return "inf"
    return repr(float(v))


def dumps(parameters: PlantParameters, name: str, notes: dict | None = None,
          only_changed: bool = False) -> str:
    """A profile's TOML text for ``parameters``; ``notes[NAME]`` becomes a comment beside NAME.

    With ``only_changed`` only the parameters that differ from the course's are written.
    """
    notes = notes or {}
    P = _parameters_module()
    kind = getattr(parameters, "input", "voltage")
    lines = ["pendcon-rig = 1", f"name = {_toml_value(name)}", f"input = {_toml_value(kind)}",
             "[parameters]"]
    for f in fields(P.PlantParameters):
        if f.name == "input":
            continue
        value = getattr(parameters, f.name)
        if value is None or (only_changed and value == getattr(P.COURSE, f.name)):
            continue
        if kind == "torque" and f.name == "u_max" and value == math.inf:
            continue  # absent means no limit on a torque rig
        line = f"{f.name} = {_toml_value(value)}"
        comment = f"[{f.metadata.get('unit', '')}]"
        if f.name in notes:
            comment += f" {notes[f.name]}"
        lines.append(f"{line:32s} # {comment}")
    return "\n".join(lines) + "\n"


def save(path, parameters: PlantParameters, name: str, notes: dict | None = None) -> RigProfile:
    """Write a profile file (every parameter, with its unit and an optional note) and read it back."""
    text = dumps(parameters, name, notes)
    try:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
    except OSError as exc:
        raise RigError(f"{path}: cannot write ({exc.strerror or exc})") from None
    return load(path)


def show(profile: RigProfile) -> str:
    """Every parameter with unit, value and source, as ``rig show`` prints it."""
    where = profile.path if profile.path else "course"
    head = [f"rig: {profile.name}", f"file: {where}", f"input: {profile.input}",
            f"sha256: {profile.sha256}", ""]
    rows = [f"{'name':20s} {'value':>14s} {'unit':10s} source"]
    for f in fields(_parameters_module().PlantParameters):
        if f.name == "input":
            continue
        value = getattr(profile.parameters, f.name)
        source = (f"profile {os.path.basename(profile.path)}" if f.name in profile.given
                  else f"course: {f.metadata.get('source', '')}")
        rows.append(f"{f.name:20s} {value:>14.6g} {f.metadata.get('unit', ''):10s} {source}")
    return "\n".join(head + rows)


def _bundled_parameters(name: str) -> PlantParameters:
    return bundled(name).parameters


def _active_parameters() -> PlantParameters:
    return active().parameters
