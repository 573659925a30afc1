"""Exercise 09 "another lab's log": the student gets a log from a rig drawn for them, in a logger
format drawn for them, writes the ``import`` map and START from the logger's datasheet, and calibrates.

Everything here is **synthesized**: the rig is drawn by :func:`pendcon_course.calibration.foreign.draw_rig`
around the course's parameters (masses and lengths +-30 %, two geared motors, the elbow one driven with
a known torque, encoder zero offsets of a few counts), and its logs are made by
:func:`pendcon_course.calibration.foreign.record_log` (the course's simulator, a jittered control loop,
quantised encoders). No real rig stands behind a log.

The personal variant (:func:`variant`, from ``STUDENT_ID``): the rig; the loop period; and the logger's
format: column names, time in s or ms, angles in rad, degrees or encoder counts, each angle and torque
counted with or against the course's sign, the elbow logged as the relative angle delta or as the
absolute angle psi of the upper link, torques in N m or mN m. :func:`datasheet` describes it in words,
as another lab would; :func:`write_log` writes the student's log.

Graders (each on *fresh* logs of the student's rig in the student's format, never the one they saw):

* :func:`check_import` imports a fresh log with the student's ``--map`` list and compares every column
  with the truth (the log's own values on the course's grid, :func:`~pendcon_course.calibration.foreign.to_course`),
  naming a wrong sign, a wrong unit, psi taken for delta, a missing column;
* :func:`check_calibration` calls the student's ``calibrate_log(path)`` on a fresh log and compares the
  fitted base parameters with the rig's (:data:`JUDGED`): each within twice the half-width of its
  reported 95 % interval (with six parameters judged, a correct calibration would miss a plain 95 %
  interval about one time in four) and each interval no wider than :data:`MAX_HALF_WIDTH`.
"""
from __future__ import annotations

import os
import tempfile
from functools import lru_cache

import numpy as np

from ..calibration.base import base_from_named
from ..calibration.foreign import draw_rig, record_log, to_course
from ..dataio import DataError
from ..parameters import COURSE
from .checks import Feedback, call
from .variant import rng as variant_rng, student_id

__all__ = ["EXERCISE", "DURATION", "JUDGED", "MAX_HALF_WIDTH", "variant", "logger_format", "datasheet", "write_log",
           "log_truth", "check_import", "check_calibration"]

EXERCISE = "ex09_import_calibrate"
DURATION = 10.0
"""[s] length of every log (10 s with a driven elbow pins the base parameters to well under 1 %)."""
JUDGED = ("M11", "M22", "b", "M12c", "a1", "a2")
"""The base parameters the calibration grader judges (inertias, coupling, gravity)."""
MAX_HALF_WIDTH = 0.05
"""Largest relative half-width of a judged 95 % interval, except M12c's (the course's calibration of a
10 s log reaches 0.1-0.6 % for M11, M22, b, a1, a2; M12c, the elbow rotor's small coupling term, is
only judged by its interval: its half-width is 0.4-35 % of it, depending on the rig)."""

_COUNTS = (2048, 4096, 8192)
_NAMES = {"t": ("time", "stamp", "clock", "t_log"), "phi": ("enc_a", "q1", "pos_lower", "theta1"),
          "elbow": ("enc_b", "q2", "pos_upper", "theta2"), "u": ("cmd_a", "tau1_cmd", "drive1", "m1_set"),
          "u2": ("cmd_b", "tau2_cmd", "drive2", "m2_set")}
_ANGLE = {"rad": 1.0, "deg": np.pi / 180.0}           # [rad per logged unit]; counts: the resolution
_TORQUE = {"N m": 1.0, "mN m": 1e-3}                  # [N m per logged unit]
_TIME = {"s": 1.0, "ms": 1e-3}                        # [s per logged unit]


def variant(student: str | None = None) -> dict:
    """The student's rig (``rig``: named parameters, SI; the truth) and logger format (``format``)."""
    return _variant(student_id(student))


@lru_cache(maxsize=64)
def _variant(student: str) -> dict:
    rng = variant_rng(student, EXERCISE)
    counts = int(rng.choice(_COUNTS))
    start = COURSE.with_(encoder_resolution=2 * np.pi / counts)
    rig = draw_rig((EXERCISE, student_id(student)), start, "torque")
    fmt = {
        "sample_time": float(rng.choice([0.002, 0.0025, 0.004, 0.005])),
        "jitter": float(np.round(rng.uniform(0.03, 0.08), 2)),
        "counts": counts,
        "t": {"unit": str(rng.choice(list(_TIME)))},
        "phi": {"unit": str(rng.choice(["rad", "deg", "counts"])), "sign": int(rng.choice([-1, 1]))},
        "elbow": {"unit": str(rng.choice(["rad", "deg", "counts"])), "sign": int(rng.choice([-1, 1])),
                  "kind": str(rng.choice(["delta", "psi"]))},
        "u": {"unit": str(rng.choice(list(_TORQUE))), "sign": int(rng.choice([-1, 1]))},
        "u2": {"unit": str(rng.choice(list(_TORQUE))), "sign": 1},
    }
    for key, names in _NAMES.items():
        fmt[key]["name"] = str(rng.choice(names)) + (f"_{fmt['t']['unit']}" if key == "t" else "")
    return {"rig": rig, "format": fmt}


def _per_unit(spec, counts):
    """[SI per logged unit] of a column spec."""
    if spec["unit"] == "counts":
        return 2 * np.pi / counts
    return {**_ANGLE, **_TORQUE}[spec["unit"]]


def logger_format(student: str | None = None) -> dict:
    """The datasheet of :func:`datasheet` as data (nothing hidden: the same facts): ``sample_time``
    [s], ``counts`` per revolution, the signed gear ratios ``gear1``, ``gear2``, and per course column
    (``t``, ``phi``, ``elbow``, ``u``, ``u2``) the log's column ``name``, its ``unit`` and ``sign``
    (+1: the course's sense); ``elbow`` also its ``kind`` (``"delta"`` or ``"psi"``)."""
    v = variant(student)
    f = {k: dict(val) if isinstance(val, dict) else val for k, val in v["format"].items()}
    f.update(gear1=float(np.round(v["rig"]["gear1"], 3)), gear2=float(np.round(v["rig"]["gear2"], 3)))
    return f


def datasheet(student: str | None = None) -> str:
    """The other lab's description of its rig and logger, in words (what the student works from)."""
    v = variant(student)
    f, r = v["format"], v["rig"]
    sense = {1: "positive in the same sense as the course's", -1: "positive in the *opposite* sense to the course's"}

    def angle(spec):
        unit = f"encoder counts ({f['counts']} per revolution)" if spec["unit"] == "counts" else \
            {"rad": "radians", "deg": "degrees"}[spec["unit"]]
        return unit

    elbow = ("the elbow angle between the links (the course's delta)" if f["elbow"]["kind"] == "delta" else
             "the upper link's absolute angle from hanging (the course's psi)")
    rot = {1: "turns with the joint", -1: "turns against the joint"}
    return "\n".join([
        "Rig and logger of the other lab (a synthesized rig: the course's simulator made its logs):",
        f"  * control loop period {1e3 * f['sample_time']:g} ms, not real-time (each row up to "
        f"+-{100 * f['jitter']:.0f} % early or late); the log starts while the pendulum swings",
        "  * the computer commands the *torque* at D1 directly (no voltage amplifier); the elbow motor is "
        "driven too, with a known torque",
        f"  * D1 gearbox ratio {abs(r['gear1']):.3f}:1, its rotor {rot[int(np.sign(r['gear1']))]}; "
        f"D2 gearbox ratio {abs(r['gear2']):.3f}:1, its rotor {rot[int(np.sign(r['gear2']))]} (relative "
        "to link 1, on which the D2 motor sits)",
        f"  * encoders: {f['counts']} counts per revolution at both joints",
        "Columns of the log:",
        f"  {f['t']['name']}: the computer's clock [{f['t']['unit']}], starting at an arbitrary value",
        f"  {f['phi']['name']}: the lower link's angle from hanging, in {angle(f['phi'])}, "
        f"{sense[f['phi']['sign']]} phi",
        f"  {f['elbow']['name']}: {elbow}, in {angle(f['elbow'])}, {sense[f['elbow']['sign']]} angle",
        f"  {f['u']['name']}: the torque commanded at D1 [{f['u']['unit']}], {sense[f['u']['sign']]} phi",
        f"  {f['u2']['name']}: the torque of the elbow motor [{f['u2']['unit']}], positive in the "
        "course's sense of delta",
    ])


@lru_cache(maxsize=16)
def _log(student: str, run: str):
    v = variant(student)
    return record_log(v["rig"], (EXERCISE, student, run), duration=DURATION,
                      sample_time=v["format"]["sample_time"], jitter=v["format"]["jitter"], u2_on=True)


def write_log(student: str | None, path, run: str = "yours") -> str:
    """Write the student's log (``run`` names the recording: by default the student's own,
    ``"yours"``; the graders record fresh ones, "grade-import" and "grade-calibration") to ``path``
    in the other lab's format; returns the path. Every recording is used as made: the calibration
    copes with spinning elbows and coarse encoders (tests/test_calibration_robust.py)."""
    sid = student_id(student)
    f = variant(sid)["format"]
    log = _log(sid, run)
    counts = f["counts"]
    elbow = log.delta_m if f["elbow"]["kind"] == "delta" else log.phi_m + log.delta_m
    cols = [(f["t"]["name"], (log.t + log.t0) / _TIME[f["t"]["unit"]], "{:.6f}")]
    for key, values in (("phi", log.phi_m), ("elbow", elbow), ("u", log.cmd), ("u2", log.u2)):
        spec = f[key]
        logged = spec["sign"] * values / _per_unit(spec, counts)
        fmt = "{:.0f}" if spec["unit"] == "counts" else "{:.9g}"
        cols.append((spec["name"], logged, fmt))
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(f"# other lab's logger (synthesized by the PendCon course's simulator, student "
                 f"{sid!r}, run {run!r}); not a real measurement\n")
        fh.write(",".join(c[0] for c in cols) + "\n")
        for i in range(log.t.size):
            fh.write(",".join(fmt.format(v[i]) for _, v, fmt in cols) + "\n")
    return os.fspath(path)


def log_truth(student: str | None, run: str):
    """The truth of a log on the course's grid: a ``dataio.Record`` with t, phi, delta, u, u2 (SI)."""
    return to_course(_log(student_id(student), run))


# --- the import map ----------------------------------------------------------------------------------

_SLIPS = ((-1.0, "has the wrong sign: the datasheet counts it the other way"),
          (180 / np.pi, "is in degrees: scale it to radians"), (np.pi / 180, "is scaled the wrong way round"),
          (1e3, "is 1000 times too large: the logged unit is milli-"),
          (1e-3, "is 1000 times too small"))


def _compare(fb, name, got, want, tol):
    """Fail with a hint when ``got`` is not ``want`` within ``tol``; True when it matches."""
    if np.max(np.abs(got - want)) <= tol:
        return True
    scale = float(np.dot(got, want) / max(np.dot(want, want), 1e-300))
    for factor, text in _SLIPS:
        if np.isclose(scale, factor, rtol=0.02) and np.max(np.abs(got - factor * want)) <= 50 * abs(factor) * tol:
            fb.fail(f"{name} {text}")
            return False
    fb.fail(f"{name} differs from the rig's by up to {np.max(np.abs(got - want)):.3g} (scale "
            f"{scale:.4g}); check the column, its unit and its sign against the datasheet"
            + (" (encoder counts: multiply by 2 pi / counts per revolution)" if abs(scale) > 100 else ""))
    return False


def check_import(maps, student: str | None = None) -> Feedback:
    """``maps``: the ``import`` command's ``--map`` list (or a function returning it). A fresh log
    of the student's rig, imported with it at the datasheet's period and ``start="measured"``, must
    give the rig's t, phi, delta, u and u2 (angles within a hundredth of an encoder count)."""
    from ..logimport import import_log
    fb = Feedback("the import map")
    sid = student_id(student)
    if callable(maps):
        maps, err = call(fb, maps)
        if err is not None:
            return fb
    if isinstance(maps, str) or not isinstance(maps, (list, tuple)) or not all(isinstance(m, str) for m in maps):
        return fb.fail('return a list of --map strings, e.g. ["t=clock/1000", "phi=-q1", ...]')
    f = variant(sid)["format"]
    run = "grade-import"
    with tempfile.TemporaryDirectory(prefix="ex09-") as tmp:
        path = write_log(sid, os.path.join(tmp, "fresh_log.csv"), run=run)
        try:
            rec = import_log(path, list(maps), sample_time=f["sample_time"], start="measured")
        except DataError as exc:
            msg = str(exc).replace(path, "the log")
            hint = ("; is the time in seconds (the clock is logged in ms)?" if "gap" in msg or "grid" in msg
                    else "")
            return fb.fail(f"import refused your map: {msg}{hint}")
    truth = log_truth(sid, run)
    if len(rec) != len(truth):
        return fb.fail(f"the imported record has {len(rec)} samples, the log covers {len(truth)} at "
                       f"{1e3 * f['sample_time']:g} ms: is the time in seconds?")
    res = 2 * np.pi / f["counts"]
    ok = _compare(fb, "t", rec.t, truth.t, 1e-9)
    uses_psi = any(m.replace(" ", "").startswith("psi=") for m in maps)
    for name, tol in (("phi", 0.01 * res), ("delta", 0.01 * res)):
        got = getattr(rec, name)
        if name == "delta" and uses_psi and not ok:
            break                         # delta = psi - phi inherits phi's error: phi's hint says it
        if name == "delta" and not np.max(np.abs(got - truth.delta)) <= tol \
                and np.max(np.abs(got - (truth.phi + truth.delta))) <= 50 * tol:
            fb.fail(f"the elbow column is the absolute angle psi, not delta: map it as psi=... (the "
                    "import computes delta = psi - phi)")
            ok = False
            continue
        ok = _compare(fb, name, got, getattr(truth, name), tol) and ok
    ok = _compare(fb, "u", rec.u, truth.u, 1e-6 * max(1.0, float(np.max(np.abs(truth.u))))) and ok
    u2 = rec.columns.get("u2")
    if u2 is None or not np.any(u2):
        return fb.fail("no u2: the log has the elbow motor's torque; map it to u2 (a known torque at D2 "
                       "pins link 2's terms)")
    ok = _compare(fb, "u2", u2, truth.u2, 1e-6 * max(1.0, float(np.max(np.abs(truth.u2))))) and ok
    if ok:
        fb.note("a fresh log of your rig imports to the rig's own angles and torques (t, phi, delta, u, u2)")
    return fb


# --- the calibration ---------------------------------------------------------------------------------

def check_calibration(func, student: str | None = None) -> Feedback:
    """``func(path) -> Calibration`` (what :func:`pendcon_course.calibration.calibrate` returns) for a
    log file in the other lab's format, called on a fresh log of the student's rig; its base
    parameters :data:`JUDGED` against the rig's (see the module docstring)."""
    fb = Feedback("the calibration of your rig")
    sid = student_id(student)
    truth = base_from_named(variant(sid)["rig"])
    with tempfile.TemporaryDirectory(prefix="ex09-") as tmp:
        path = write_log(sid, os.path.join(tmp, "fresh_log.csv"), run="grade-calibration")
        cal, err = call(fb, func, path)
    if err is not None:
        return fb
    base, iv = getattr(cal, "base", None), getattr(cal, "intervals", None)
    if not isinstance(base, dict) or not isinstance(iv, dict):
        return fb.fail("return what calibrate(records, start) returns (a Calibration with base and intervals)")
    start = getattr(cal, "start", {}) or {}
    if start.get("input", "voltage") != "torque":
        return fb.fail("START's input is a voltage (the course's amplifier): this rig commands the torque "
                       "at D1, so START needs input=\"torque\" (u in N m)")
    if float(start.get("gear2", 1.0)) in (0.0, 1.0):
        return fb.fail("START's gear2 is the course's 1, which makes M12c = J_rotor2 gear2 (1 - gear2) "
                       "zero: the datasheet gives this rig's D2 gear ratio and its sign")
    ratios = []
    for name in JUDGED:
        if name not in base or name not in iv or iv[name] is None:
            return fb.fail(f"the calibration has no {name} with an interval")
        lo, hi = (float(x) for x in iv[name])
        got, true = float(base[name]), truth[name]
        ratios.append(got / true)
        half = 0.5 * (hi - lo)
        if name != "M12c" and half > MAX_HALF_WIDTH * abs(true):
            fb.fail(f"{name}'s 95 % interval is +-{100 * half / abs(true):.0f} % wide: that pins nothing "
                    "(use the whole log and its elbow torque u2)")
        elif abs(got - true) > 2 * half:
            far = f"{abs(got - true) / half:.1f}" if half > 0 else "infinitely many"
            fb.fail(f"{name} = {got:.4g} is {far} half-widths of its interval from the rig's")
    if not fb.passed:
        r = np.array(ratios)
        if np.all(np.abs(r / r.mean() - 1) < 0.02) and abs(r.mean() - 1) > 0.05:
            fb.note(f"every base parameter is off by the same factor {r.mean():.3g}: the torque's unit "
                    "fixes the scale of all of them (N m or mN m?)")
        elif np.any(r < 0):
            fb.note("a base parameter has the wrong sign: check the signs of the torques against the angles")
        return fb
    fb.note(f"on a fresh log of your rig every judged base parameter ({', '.join(JUDGED)}) is within "
            "twice its interval's half-width of the rig's, each interval under "
            f"+-{100 * MAX_HALF_WIDTH:.0f} % (M12c: within its interval)")
    return fb
