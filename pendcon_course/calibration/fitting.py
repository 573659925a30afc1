"""``calibrate``: the rig's mechanics from its records, in two steps, judged on held-out segments.

1. :mod:`.linear_fit`: global linear least squares on the inverse dynamics (all records, training
   segments only);
2. :mod:`.shooting`: output-error refinement by multiple shooting from that estimate, which gives the
   estimate and its cluster-robust covariance (:mod:`.intervals`).

The fit is judged on the held-out segments (every 4th segment of each record, never used to fit
a parameter): each is simulated open loop with START's and with the fitted parameters, from the
initial state that fits that segment best for those parameters (4 numbers per 0.2 s segment, as
a "# start: measured" record gets its start); ``fit_before`` and
``fit_after`` are the CONTRACT's NRMSE fits [%] (mean over phi and delta) over a file's held-out
samples. The *noise floor* a perfect model would reach on them is estimated from the fitted model's
residual on the training segments: ``100 (1 - sigma / std(y))``.

What fixes the scale of the homogeneous equations: a torque rig's ``u`` (torque at D1), else a
recorded ``u2`` (a known torque at D2, then k is fitted), else START's torque constant k = c_a k_i.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import linear_fit, shooting
from .base import BASE, CalibrationError, base_from_named, m12c_structural_zero, named_from_base, \
    named_start
from .intervals import (NEXT_EXPERIMENT, interval_halfwidth, named_intervals, not_identifiable,
                        poorly_determined)
from .model_error import held_out_model_error, uncertainty_model_error
from .records import from_record
from .segment_sim import N_TH

__all__ = ["Calibration", "calibrate", "held_out_fit", "held_out_predictions", "MIN_SEGMENTS"]

MIN_SEGMENTS = 20
"""Fewest training segments (0.2 s each) calibration accepts: some 5 s of data."""


@dataclass
class Calibration:
    """What :func:`calibrate` found (the JSON of the ``calibrate`` command is :meth:`to_json`)."""

    named: dict                      # the fitted profile's named parameters (SI)
    start: dict                      # START's
    base: dict                       # fitted base parameters
    base_start: dict
    intervals: dict                  # {name: [low, high]} for base and adjusted named parameters
    fit_before: dict
    fit_after: dict
    noise_floor: dict
    not_identifiable: list
    poorly_determined: list
    representatives: dict
    scale: str
    evidence: str = ""
    linear: dict = field(default_factory=dict)    # the linear fit's base parameters
    n_segments: int = 0
    n_held_out: int = 0
    iterations: int = 0
    input_timing: dict = field(default_factory=dict)  # [s] per record: how late the inputs act
    model_errors: dict = field(default_factory=dict)  # [-] per record: held-out relative model error
    model_error: float | None = None                  # [-] the profile's model_error (the larger of
    model_error_uncertainty: float = 0.0              #   those and this: the parameters' spread)
    refined_from: str = "the linear fit"              # where the output-error refinement started

    def changed(self) -> dict:
        """Named parameters whose value differs from START's."""
        return {k: v for k, v in self.named.items()
                if isinstance(v, float) and v != self.start.get(k)}

    def to_json(self) -> dict:
        r = lambda d: {k: float(f"{v:.6g}") for k, v in d.items()}  # noqa: E731
        params = {k: self.named[k] for k in sorted(set(self.representatives.values()))}
        return {"parameters": r(params), "base_parameters": r(self.base),
                "intervals": {k: [float(f"{a:.6g}"), float(f"{b:.6g}")] for k, (a, b) in
                              self.intervals.items()},
                "fit_before": {k: round(v, 3) for k, v in self.fit_before.items()},
                "fit_after": {k: round(v, 3) for k, v in self.fit_after.items()},
                "noise_floor": {k: round(v, 3) for k, v in self.noise_floor.items()},
                "not_identifiable": list(self.not_identifiable),
                "poorly_determined": list(self.poorly_determined), "scale": self.scale,
                "input_timing": {k: float(f"{v:.6g}") for k, v in self.input_timing.items()},
                "model_error": None if self.model_error is None else float(f"{self.model_error:.3g}"),
                "model_errors": {k: float(f"{v:.3g}") for k, v in self.model_errors.items()},
                "model_error_uncertainty": float(f"{self.model_error_uncertainty:.3g}"),
                "evidence": self.evidence}


def _nrmse(y, yhat):
    den = np.linalg.norm(y - y.mean())
    return float(100.0 * (1.0 - np.linalg.norm(y - yhat) / den)) if den > 0 else float("nan")


def held_out_fits(cal_records, th, offsets, seg_all, tau=None) -> dict:
    """CONTRACT fit [%] per record on its held-out segments, each simulated with the parameters
    ``th``, ``offsets`` from its own best initial state (:func:`.shooting.fit_initial_states`)."""
    return {name: float(np.mean([_nrmse(y[:, c], yhat[:, c]) for c in range(2)]))
            for name, y, yhat in _held_out(cal_records, th, offsets, seg_all, tau)}


def _held_out(cal_records, th, offsets, seg_all, tau=None):
    """(record name, measured (n, 2), predicted (n, 2)) over each record's held-out samples."""
    out = []
    for r, rec in enumerate(cal_records):
        sel = seg_all.rec == r
        if not np.any(sel):
            continue
        seg = seg_all.subset(sel)
        if tau is not None:        # every record's inputs at its own fitted timing
            seg.u_sat, seg.ue0, seg.u2 = seg_all.inputs(tau)
        seg.bounds = ()
        seg.x0_guess = shooting.initial_states(rec, seg.starts - _offset_of(cal_records, r), offsets)
        x0 = shooting.fit_initial_states(th, offsets, seg)
        yhat = shooting.predict(th, offsets, x0, seg)
        m = seg.mask
        out.append((rec.name, seg.y[m], yhat[m]))
    return out


def held_out_fit(records, start, base: dict) -> dict:
    """The held-out fit [%] per record of any base parameter set ``base`` (the judgement
    :func:`calibrate` applies to START and to its fit; tests apply it to the truth: the noise floor)."""
    st = named_start(start)
    cal = [from_record(rec, st) for rec in records]
    held = shooting.build_segments(cal, held_out=True, offsets=(base["offset_phi"], base["offset_delta"]))
    return held_out_fits(cal, _theta(base), (base["offset_phi"], base["offset_delta"]), held)


def held_out_predictions(record, start, base: dict, tau: float = 0.0):
    """Every held-out segment of one record as ``(t [s], measured (n, 2), predicted (n, 2))`` for the
    base parameters ``base`` (phi, delta [rad]; the prediction from the segment's best start), to
    plot what :func:`calibrate` judged."""
    st = named_start(start)
    c = from_record(record, st)
    off = (base["offset_phi"], base["offset_delta"])
    seg = shooting.build_segments([c], held_out=True, offsets=off)
    if tau:
        seg.u_sat, seg.ue0, seg.u2 = seg.inputs([tau])
        seg.bounds = ()
    x0 = shooting.fit_initial_states(_theta(base), off, seg)
    y = shooting.predict(_theta(base), off, x0, seg)
    return [((s + np.arange(n)) * c.sample_time, seg.y[i, :n], y[i, :n])
            for i, (s, n) in enumerate(zip(seg.starts, seg.n_samp))]


def _offset_of(recs, r):
    return int(sum(len(x) for x in recs[:r]))


def _theta(base):
    return np.array([base[n] for n in BASE[:N_TH]])


def calibrate(records, start) -> Calibration:
    """Calibrate the mechanics to ``records`` (``dataio.Record``s, open or closed loop, any start),
    starting from ``start`` (a PlantParameters or a dict of named parameters)."""
    st = named_start(start)
    torque = st.get("input", "voltage") == "torque"
    cal = [from_record(rec, st) for rec in records]
    names = [c.name for c in cal]
    if len(set(names)) != len(names):
        cal = [from_record(rec, st, f"{i}:{c.name}") for i, (rec, c) in enumerate(zip(records, cal))]
    has_u2 = any(np.any(c.u2 != 0) for c in cal)
    base_start = base_from_named(st)
    if torque:
        fixed, scale = {"k": 1.0}, "the torque at D1 (input = \"torque\": u is in N m)"
    elif has_u2:
        fixed, scale = {}, "the recorded torque u2 at D2 (the torque constant k is fitted)"
    else:
        fixed, scale = {"k": base_start["k"]}, (f"START's torque constant k = c_a k_i = "
                                                f"{base_start['k']:.4g} N m/V (no known torque in the "
                                                f"records: every inertia, gravity and friction term is "
                                                f"relative to it)")
    drop = ("M12c",) if m12c_structural_zero(st) else ()
    train = shooting.build_segments(cal, held_out=False)
    if train.starts.size < MIN_SEGMENTS:
        raise CalibrationError(f"too little data: {train.starts.size} training segments of 0.2 s, "
                               f"calibration needs at least {MIN_SEGMENTS} (some 5 s of motion)")
    _check_motion(cal, st)
    lin = linear_fit.fit(cal, fixed, drop, (st["offset_phi"], st["offset_delta"]))
    res_floor = st["encoder_resolution"] / np.sqrt(12.0)
    theta0, offsets, train, refined_from = _refinement_start(cal, lin.base, dict(base_start, **fixed),
                                                             set(fixed) | set(drop), res_floor)
    free = [i for i, n in enumerate(BASE[:N_TH]) if n not in fixed and n not in drop]
    ref = shooting.refine(theta0, offsets, train, free, res_floor)
    base = dict(zip(BASE[:N_TH], map(float, ref.theta)))
    for n, v in fixed.items():
        base[n] = float(v)
    base["offset_phi"], base["offset_delta"] = ref.offsets
    timing = [f"input_timing:{c.name}" for c in cal]
    fitted_names = [BASE[i] for i in free] + ["offset_phi", "offset_delta"] + timing
    base_t = dict(base, **dict(zip(timing, map(float, ref.tau))))
    dof = ref.n_segments - len(fitted_names)
    hw = interval_halfwidth(ref.cov, dof)
    _check_determined(base, dict(zip(fitted_names, hw)))
    intervals = {n: [base_t[n] - w, base_t[n] + w] for n, w in zip(fitted_names, hw)}
    named, reps = named_from_base(st, base)
    q = hw[0] / np.sqrt(max(ref.cov[0, 0], 1e-300))
    intervals.update(named_intervals(st, base_t, fitted_names, ref.cov, q, reps))
    clipped = [key for key in ("r_phi_c", "r_phi_v", "r_psi_c", "r_psi_v") if named[key] < 0]
    for key in clipped:               # a profile cannot hold a negative friction: written as 0, said so
        named[key] = 0.0
    held = shooting.build_segments(cal, held_out=True, offsets=offsets)
    before = held_out_fits(cal, _theta(base_start), (st["offset_phi"], st["offset_delta"]), held)
    after = held_out_fits(cal, ref.theta, ref.offsets, held, ref.tau)
    # the model error the calibrated model leaves on held-out records: the rig's tolerance in the
    # diagnosis (profile parameter model_error; START's is kept if no record's response is visible)
    errors = held_out_model_error(_held_out(cal, ref.theta, ref.offsets, held, ref.tau), cal)
    spread = uncertainty_model_error(st, base, fitted_names, ref.cov)
    model_error = max([spread, *errors.values()])
    named["model_error"] = float(min(model_error, 0.99))
    floor = {}
    for r, c in enumerate(cal):
        sel = held.rec == r
        if np.any(sel):
            y = held.y[sel][held.mask[sel]]
            floor[c.name] = float(np.mean([100 * (1 - ref.sigma[i] / np.std(y[:, i])) for i in range(2)]))
    result = Calibration(named, st, base, base_start, intervals, before, after, floor,
                         not_identifiable(st, reps, "k" in fixed and not torque),
                         poorly_determined(base_t, fitted_names, hw), reps, scale,
                         linear=dict(lin.base), n_segments=ref.n_segments,
                         n_held_out=int(held.starts.size), iterations=ref.iterations,
                         input_timing={c.name: float(t) for c, t in zip(cal, ref.tau)},
                         model_errors=errors, model_error=named["model_error"],
                         model_error_uncertainty=spread, refined_from=refined_from)
    result.evidence = evidence(result)
    if clipped:
        result.evidence += (" Fitted below zero (their intervals say how far) and written as 0 in the profile: "
                            + ", ".join(clipped) + ".")
    return result


MOTION_COUNTS = 20
"""Fewest encoder counts [-] each link must move (range over all records) for a calibration: below
that the records cannot show an inertia or a gravity term."""

NEEDED = ("M11", "M22", "b", "a1", "a2")
"""Base parameters every calibration must determine (positive, 95 % half-width under their value)."""


def _check_motion(cal, st):
    """Refuse records in which a link hardly moves (fewer than :data:`MOTION_COUNTS` counts)."""
    res = st["encoder_resolution"]
    still = [name for name, span in (
        ("phi", max(np.ptp(c.phi_m) for c in cal)),
        ("delta", max(np.ptp(c.delta_m) for c in cal))) if span < MOTION_COUNTS * res]
    if still:
        verb = "moves" if len(still) == 1 else "move"
        raise CalibrationError(f"the records do not excite the mechanics: {' and '.join(still)} {verb} by "
                               f"fewer than {MOTION_COUNTS} encoder counts (record larger swings of both "
                               "links, and an elbow torque u2 if the rig has one)")


def _plausible(base) -> bool:
    """A physically possible base parameter set: positive inertias and gravity terms, and a mass
    matrix positive definite at every elbow angle (M11 M22 > (|b| + |M12c|)^2)."""
    if not all(np.isfinite(base[k]) and base[k] > 0 for k in NEEDED):
        return False
    return base["M11"] * base["M22"] > (abs(base["b"]) + abs(base["M12c"])) ** 2


SCALES = 10.0 ** np.arange(-3.0, 3.01, 0.25)
"""Common factors [-] tried on START's base parameters (those not fixed) as refinement starts: a
factor c on every inertia, gravity and friction term is the same motion as the torques divided by c,
so this finds a START whose torque scale is wrong (say N m for mN m) or whose rig is much larger."""


def _refinement_start(cal, lin_base, start_base, fixed, res_floor):
    """(theta, offsets, training segments, which) the output-error refinement starts from: the linear
    fit's estimate, or START's with all its free terms multiplied by a common factor from
    :data:`SCALES` (1 included), whichever predicts the training segments best
    (:func:`.shooting.prediction_cost`).

    The linear fit differentiates the angles twice; where that is poor (a coarse encoder at a slow
    sample rate, or an elbow spinning at tens of rad/s, whose centripetal terms b sin(delta) psi'^2
    dwarf the torques) its errors-in-variables shrink every estimate towards zero, and a refinement
    started there diverges. START (within some 30 % of a real rig, up to its scale) is then the better
    start."""
    tried = []
    free = np.array([n not in fixed for n in BASE[:N_TH]])
    cands = [("the linear fit", _theta(lin_base), lin_base)] if _plausible(lin_base) else []
    th_start = _theta(start_base)
    for c in SCALES:
        name = "START" if c == 1.0 else f"START x {c:.3g}"
        cands.append((name, np.where(free, c * th_start, th_start), start_base))
    segs = {}
    for which, th, base in cands:
        offsets = (base["offset_phi"], base["offset_delta"])
        if offsets not in segs:
            segs[offsets] = shooting.build_segments(cal, held_out=False, offsets=offsets)
        tried.append((shooting.prediction_cost(th, offsets, segs[offsets], res_floor), which, th, offsets))
    cost, which, th, offsets = min(tried, key=lambda c: c[0])
    if not np.isfinite(cost):
        raise CalibrationError("neither the linear fit nor START at any scale predicts the records (their "
                               "short simulations diverge): measure the rig's masses, lengths and gears again")
    return th, offsets, segs[offsets], which


def _check_determined(base, halfwidth):
    """Refuse a refinement that leaves an inertia or gravity term non-positive or undetermined."""
    bad = [n for n in NEEDED if not (base[n] > 0 and np.isfinite(halfwidth.get(n, 0.0))
                                      and halfwidth.get(n, 0.0) < abs(base[n]))]
    if bad:
        raise CalibrationError(
            "the records do not excite the mechanics: " + ", ".join(
                f"{n} = {base[n]:.3g} +- {halfwidth.get(n, float('nan')):.2g}" for n in bad)
            + " (try " + "; ".join(NEXT_EXPERIMENT[n] for n in bad) + ")")


def evidence(c: Calibration) -> str:
    """Two or three sentences a student can read: how well, what changed most, what is not known."""
    fb = np.mean(list(c.fit_before.values())) if c.fit_before else float("nan")
    fa = np.mean(list(c.fit_after.values())) if c.fit_after else float("nan")
    fl = np.mean(list(c.noise_floor.values())) if c.noise_floor else float("nan")
    rel = []
    for n in ("M11", "M22", "b", "a1", "a2", "k"):
        if n in c.intervals and c.base_start[n] != 0:
            lo, hi = c.intervals[n]
            rel.append((abs(c.base[n] / c.base_start[n] - 1), n,
                        f"{n} {100 * (c.base[n] / c.base_start[n] - 1):+.1f} % "
                        f"(95 % interval +-{50 * (hi - lo) / abs(c.base[n]):.2g} %)"))
    rel.sort(reverse=True)
    s = (f"On held-out segments the model's fit rose from {fb:.1f} % (START) to {fa:.2f} % (the noise "
         f"floor is about {fl:.2f} %); largest changes: {', '.join(r[2] for r in rel[:3])}. ")
    if c.model_error is not None:
        held = max(c.model_errors.values()) if c.model_errors else 0.0
        s += (f"Model error written to the profile (the diagnosis's tolerance): {100 * c.model_error:.2g} % "
              f"of the response (held-out segments leave {100 * held:.2g} % beyond the encoder noise; the "
              f"parameters' uncertainty moves a 3 s step by {100 * c.model_error_uncertainty:.2g} %). ")
    s += (f"Scale fixed by {c.scale}. Records determine only combinations of the masses, lengths and "
          f"inertias: {', '.join(c.not_identifiable)} are not identifiable and kept from START.")
    if c.poorly_determined:
        s += " Poorly determined by these records: " + "; ".join(
            f"{n} (try {NEXT_EXPERIMENT.get(n, 'a richer excitation')})" for n in c.poorly_determined) + "."
    return s

