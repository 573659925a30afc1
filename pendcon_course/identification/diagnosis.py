"""The diagnosis: compare the nominal simulation with every recorded file, name what it gets wrong,
fit the extension for that cause and measure the gain (CONTRACT ``diagnose``).

Steps (each in its own module):

1. :mod:`.comparison`: simulate the nominal plant with every file's input; NRMSE fit per file;
2. :mod:`.frequency`: measured / simulated ratios at the sine frequencies (lock-in) and over the
   broadband records (Welch), on the fit segments only; they seed the candidates' fits;
3. :mod:`.candidates`: every candidate fitted by output error on the fit segments;
4. :mod:`.mechanics_fit`: the ``parameters`` cause, a linear fit of the mechanics' base parameters;
   :mod:`.selection`: validation misfit against the error floor (noise and the tolerated model
   error), AIC and a significance test decide;
5. the chosen cause is refitted from two other starts (:data:`RESTART_FACTORS`): a better optimum is
   taken, and one that explains the held-out data as well with different parameters is reported in
   the evidence (the data do not determine them: e.g. a single fast step for a resonance);
6. :mod:`.intervals`: 95 % profile-likelihood intervals for the chosen cause's parameters; where
   the records cannot pin the cause (ties) or its parameters (an interval open at a search bound, or
   wider than the cause's tolerance allows), ``next_experiment`` names the experiment that would
   (the cause's own rule in :mod:`pendcon_course.causes`);
7. :mod:`.residuals`: whiteness and input-independence of what the chosen model leaves.

Only open-loop records (step, sine, chirp, free) enter the identification: an open-loop simulation of
a closed-loop log from its recorded ``u`` says nothing reliable about the plant (the loop is open in
the simulation, and at up-up the open loop is unstable). They still get a fit before/after.
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import numpy as np

from ..causes import CAUSES, MECHANICS, get as get_cause
from ..dataio import DataError
from ..parameters import NOMINAL, PlantParameters
from ..plant import Plant
from . import selection as sel
from .candidates import CANDIDATES, FitResult, fit_candidate
from .intervals import profile_intervals
from .mechanics_fit import base_parameters, fit_mechanics, mechanics_candidate
from .comparison import measured, record_fit, simulate_record
from .frequency import amplitude_error_db, lockin_ratio, welch_ratio
from .residuals import autocorrelation_test, cross_correlation_test

__all__ = ["Diagnosis", "diagnose", "OPEN_LOOP", "FAST_SAMPLE_TIME"]

OPEN_LOOP = ("step", "sine", "chirp", "free")
MIN_SAMPLES = 20
"""Fewest samples an open-loop record needs to enter the diagnosis (it is split into a fit and a
validation segment, and the noise level is estimated from it)."""
RESTART_FACTORS = (0.5, 2.0)
"""The chosen cause is refitted from its fitted parameters with the first one (omega, tau, T, factor,
r_c) scaled by these factors: a second optimum that explains the held-out data as well shows that the
data do not determine the parameters."""
RESTART_PROBE_NFEV = 3
"""Iterations a restart gets before it is judged (:func:`_restart`)."""
RESTART_ABANDON = 4.0
"""A restart whose fit-segment cost after its probe is above this many times the best fit's is left
there: the optimiser's cost only falls, but from four times the best it would have to fall further in
its remaining iterations than a converging fit does (the restarts on data/ stop at about 25 times)."""
AMBIGUOUS_MISFIT = 1.15
"""A restart whose held-out misfit is within this factor of the best counts as explaining the data
"as well"; ``AMBIGUOUS_SPREAD`` is the relative parameter difference that makes it a different answer."""
AMBIGUOUS_SPREAD = 0.25
SHORT_HORIZON = 1.0
"""[s] the ``parameters`` output-error fit first fits this much of each record (then all of it)."""
FAST_SAMPLE_TIME = 1e-4
"""[s] records sampled at least this fast carry the high-frequency information (resonance); slower
ones the low-frequency information (friction)."""


def _r(x, nd=4):
    """Round to ``nd`` significant digits for the JSON; None for missing or non-finite values (a
    simulation that diverged has no fit), so the output stays valid JSON."""
    return None if x is None or not np.isfinite(x) else float(f"{x:.{nd}g}")


@dataclass
class Diagnosis:
    """The result of :func:`diagnose`.

    ``cause``, ``parameters``, ``fit_before``, ``fit_after`` (per record path, %), ``candidates``
    (every candidate tried, best first, with its fitted parameters and validation misfit),
    ``evidence``: the CONTRACT's JSON (:meth:`to_json`). The rest is detail for the notebook and the
    report: per-channel fits, scores, the amplitude errors at each sine frequency before/after [dB],
    residual tests of the chosen model, the fitted plants and the time it took [s].
    """

    cause: str
    parameters: dict
    fit_before: dict
    fit_after: dict
    candidates: list
    evidence: str
    channel_fits: dict = field(default_factory=dict)     # path -> {"before": {...}, "after": {...}}
    nominal_score: dict = field(default_factory=dict)
    scores: dict = field(default_factory=dict)            # cause -> selection.Score
    amplitude_errors: dict = field(default_factory=dict)  # path -> {"omega", "before_db", "after_db"}
    residual_tests: dict = field(default_factory=dict)    # path -> {"auto": ..., "cross": ...}
    ties: list = field(default_factory=list)
    plants: dict = field(default_factory=dict)            # cause -> fitted Plant
    simulations: dict = field(default_factory=dict)       # "nominal"/cause -> [(N, 2) per record]
    elapsed: float = 0.0
    n_sim: dict = field(default_factory=dict)             # cause -> simulations its fit took
    not_used: list = field(default_factory=list)          # paths of records left out (closed loop)
    restarts: list = field(default_factory=list)          # the chosen cause refitted from other starts
    intervals: dict = field(default_factory=dict)         # name -> [low, high] (95 %)
    open_ends: dict = field(default_factory=dict)         # name -> (low open, high open)
    next_experiment: dict | None = None
    tolerance: float = sel.DEFAULT_TOLERANCE
    model_error: dict = field(default_factory=dict)       # path -> nominal RMS error / response RMS
    mechanics_with: dict | None = None                    # the input cause the mechanics were refitted on
    mechanics_own: dict | None = None                     # nominal / fitted misfit on the mechanics' records
    ambiguous: dict | None = None                         # a restart as good with other parameters

    @property
    def plant(self) -> Plant:
        """The model the diagnosis ends with (nominal for ``none`` / ``unexplained``)."""
        return self.plants.get(self.cause, self.plants.get("nominal", Plant.nominal()))

    def to_json(self) -> dict:
        """Exactly the CONTRACT's object: cause, parameters, fit_before, fit_after, candidates,
        evidence, intervals, next_experiment (``null`` when the records pin the cause)."""
        return {"cause": self.cause, "parameters": dict(self.parameters),
                "fit_before": dict(self.fit_before), "fit_after": dict(self.fit_after),
                "candidates": [dict(c) for c in self.candidates], "evidence": self.evidence,
                "intervals": {k: list(v) for k, v in self.intervals.items()},
                "next_experiment": None if self.next_experiment is None else dict(self.next_experiment)}

    def text(self) -> str:
        """A human-readable report."""
        lines = [f"diagnosis: {self.cause}"]
        if self.parameters:
            lines.append("parameters: " + ", ".join(f"{k} = {v:.4g}" for k, v in self.parameters.items()))
        if self.intervals:
            lines.append("95 % intervals: " + ", ".join(f"{k} in [{a:.4g}, {b:.4g}]"
                                                       for k, (a, b) in self.intervals.items()))
        lines.append(f"evidence: {self.evidence}")
        if self.next_experiment:
            e = self.next_experiment
            lines.append(f"next experiment: {e['experiment']}, {e['amplitude']} V"
                         + (f", {e['frequency']} rad/s" if e.get("frequency") else "")
                         + f", sample time {e['sample_time']} s, {e['duration']} s: {e['why']}")
        lines.append("")
        lines.append(f"{'file':28s} {'fit before %':>12s} {'fit after %':>12s}")
        for p in self.fit_before:
            b, a = self.fit_before[p], self.fit_after[p]
            note = "  (closed loop: open-loop simulation of its u; not used)" if p in self.not_used else ""
            lines.append(f"{p:28s} {_fmtp(b):>12s} {_fmtp(a):>12s}{note}")
        if self.amplitude_errors:
            lines.append("")
            lines.append("amplitude error measured - simulated at the sine frequencies [dB]:")
            for p, e in self.amplitude_errors.items():
                lines.append(f"  {p:26s} {e['omega']:7.0f} rad/s  before {e['before_db']:+6.1f}  "
                             f"after {e['after_db']:+6.1f}")
        lines.append("")
        lines.append(f"candidates (held-out misfit in floor variances: noise and {100 * self.tolerance:.3g} % "
                     "model error; nominal "
                     f"{self.nominal_score.get('misfit', float('nan')):.3g}):")
        for c in self.candidates:
            s = self.scores.get(c["cause"], {})
            par = ", ".join(f"{k} = {v:.4g}" for k, v in c["parameters"].items())
            lines.append(f"  {c['cause']:13s} misfit {c['score']:10.4g}  z {s.get('z', float('nan')):9.3g}"
                         f"  AIC {s.get('aic', float('nan')):11.5g}  {par}")
        if self.residual_tests:
            lines.append("")
            lines.append("residual tests of the final model (delta channel, 99 % bounds):")
            for p, rt in self.residual_tests.items():
                a, x = rt["auto"], rt["cross"]
                lines.append(f"  {p:26s} whiteness {'pass' if a.passed else 'FAIL'} "
                             f"({100 * a.outside:.0f} % of lags outside +-{a.bound:.3f});  input "
                             f"{'pass' if x.passed else 'FAIL'} ({100 * x.outside:.0f} % outside "
                             f"+-{x.bound:.3f})")
        lines.append(f"({self.elapsed:.1f} s)")
        return "\n".join(lines)


def _fmtp(v):
    return "n/a" if v is None else f"{v:.1f}"


def _key(rec, seen):
    k = rec.path
    if k in seen:
        k = f"{k}#{sum(1 for s in seen if s.split('#')[0] == rec.path)}"
    seen.add(k)
    return k


def _ratio_points(recs, ysims, nfits):
    """Frequency-domain ratio points (omega, measured/simulated, weight) from the fit segments."""
    pts = []
    for r, ys, nf in zip(recs, ysims, nfits):
        y = measured(r)
        if r.experiment == "sine":
            a = int(0.3 * nf)  # skip the start-up transient
            pts.append(lockin_ratio(r.t[a:nf], y[a:nf], ys[a:nf], r.meta["frequency"]))
        elif r.experiment == "chirp":
            w, R, coh, var = welch_ratio(y[:nf], ys[:nf], r.sample_time, nperseg=512)
            ok = (coh > 0.6) & (w > 0)
            pts.extend((wi, Ri, 1.0 / vi) for wi, Ri, vi in zip(w[ok], R[ok], var[ok]))
    return pts


def diagnose(records: list, plant: Plant | None = None, max_nfev: int = 8,
             params: PlantParameters | None = None, tolerance: float | None = None) -> Diagnosis:
    """Diagnose what the rig's model gets wrong in ``records`` (list of :class:`~pendcon_course.
    dataio.Record`); see the module docstring.

    ``params``: the rig's parameters (default :data:`pendcon_course.parameters.NOMINAL`, the active
    rig); ``plant``: the whole model instead (default :meth:`Plant.nominal` of ``params``).
    ``tolerance``: the relative model error [-] the rig's model is allowed (default: the rig
    profile's ``model_error``, which ``calibrate`` writes). ``max_nfev``: iterations allowed to each
    output-error fit.
    """
    t0 = time.perf_counter()
    if not records:
        raise ValueError("diagnose needs at least one record")
    plant = plant or Plant.nominal(params=params if params is not None else NOMINAL)
    tol = float(getattr(plant.params, "model_error", sel.DEFAULT_TOLERANCE)) if tolerance is None \
        else float(tolerance)
    if not (np.isfinite(tol) and 0.0 <= tol < 1.0):
        raise DataError(f"tolerance must be a relative model error in [0, 1), got {tolerance!r}")
    seen = set()
    keys = [_key(r, seen) for r in records]
    y_all = [measured(r) for r in records]
    nom_all = [simulate_record(plant, r) for r in records]
    idx = [i for i, r in enumerate(records) if r.experiment in OPEN_LOOP]
    for i in idx:
        if len(records[i]) < MIN_SAMPLES:
            raise DataError(f"{records[i].path}: {len(records[i])} sample{'s' if len(records[i]) != 1 else ''} "
                            f"is too short for the diagnosis (an open-loop record needs at least "
                            f"{MIN_SAMPLES}); leave the file out")
    recs = [records[i] for i in idx]
    not_used = [keys[i] for i in range(len(records)) if i not in idx]
    ym = [y_all[i] for i in idx]
    ynom = [nom_all[i] for i in idx]
    noise = [np.array([sel.noise_sigma(y[:, 0]), sel.noise_sigma(y[:, 1])]) for y in ym]
    sig = [np.array([sel.floor_sigma(y[:, j], n[j], tol) for j in range(2)]) for y, n in zip(ym, noise)]
    nfit = [sel.split(len(r)) for r in recs]
    diag = Diagnosis("unexplained", {}, {}, {}, [], "", plants={"nominal": plant},
                     simulations={"nominal": nom_all}, not_used=not_used, tolerance=tol)
    if not recs:
        for k, r, ys in zip(keys, records, nom_all):
            f = record_fit(r, ys)["mean"]
            diag.fit_before[k] = diag.fit_after[k] = _r(f)
        diag.evidence = ("No open-loop record (step, sine, chirp, free) was given: the diagnosis needs "
                         "one, so nothing can be said about the plant.")
        diag.elapsed = time.perf_counter() - t0
        return diag
    for j, i in enumerate(idx):       # the model error the rig's model leaves, relative to the response
        rel = [sel.relative_model_error(ym[j][:, c], ynom[j][:, c], noise[j][c]) for c in range(2)]
        rel = [v for v in rel if v is not None]
        if rel:
            diag.model_error[keys[i]] = max(rel)
    nominal = sel.score(ym, ynom, ynom, sig, nfit, 0)
    points = _ratio_points(recs, ynom, nfit)
    fits, scored, sims = {}, {}, {}
    # records where the nominal model predicts a visible response (RMS above the noise) inform the
    # low-frequency candidates; the resonance needs the fast-sampled ones, friction the slow ones
    visible = [j for j in range(len(recs)) if np.all(np.std(ynom[j][:nfit[j]], axis=0) > noise[j])
               or np.any(np.std(ynom[j][:nfit[j]], axis=0) > 3 * noise[j])]
    uses = {}

    def fit_and_score(cand, nfev, start=None, judge=None):
        """Fit ``cand`` on its records, simulate every record with it, score it: (fit, sims, score).
        ``judge(fit)`` False: the fit is not worth scoring (a restart in a worse basin): (fit, None,
        a score with an infinite misfit)."""
        use = uses[cand.cause]
        if cand.cause == MECHANICS:
            cand = mechanics_candidate(plant)
        fr = fit_candidate(cand, plant, [recs[j] for j in use], [sig[j] for j in use],
                           [nfit[j] for j in use], points, max_nfev=nfev, start=start)
        diag.n_sim[cand.cause] = diag.n_sim.get(cand.cause, 0) + fr.n_sim
        if judge is not None and not judge(fr):
            return fr, None, sel.Score(misfit=float("inf"), aic=float("inf"), z=0.0,
                                       n_params=len(cand.names), per_record=[])
        ys = [simulate_record(fr.plant, r) for r in recs]
        return fr, ys, sel.score(ym, ys, ynom, sig, nfit, len(cand.names))

    for cand in CANDIDATES:
        use = [j for j, r in enumerate(recs) if _uses(cand.records, r)
               and (cand.records == "fast" or j in visible)]
        uses[cand.cause] = use or list(range(len(recs)))
        nfev = max_nfev if len(cand.names) > 1 else max(3, max_nfev // 2)
        fits[cand.cause], sims[cand.cause], scored[cand.cause] = fit_and_score(cand, nfev)
    mech_use = [j for j, r in enumerate(recs) if _uses("slow", r) and j in visible
                and getattr(r, "start", "rest") == "rest" and not np.any(getattr(r, "u2", 0.0))]
    if mech_use:
        mcand = mechanics_candidate(plant)
        uses[MECHANICS] = mech_use
        start = _mechanics_start(recs, nfit, mech_use, plant, mcand)
        if max(nominal["per_record"][j] for j in mech_use) <= sel.NONE_MISFIT:
            # the records that see the mechanics are explained already: score the linear fit as it
            # is (no output-error refinement; it could only remove what is within the floor)
            pl = mcand.apply(plant, start)
            fr = FitResult(MECHANICS, dict(start), pl, float("nan"), 0, dict(start), mcand.to_x(start))
            ys = [simulate_record(pl, r) for r in recs]
            sc = sel.score(ym, ys, ynom, sig, nfit, len(mcand.names))
        else:
            # a long open-loop replay of wrong mechanics drifts out of phase (local optima): fit the
            # first second of each record first, then the whole fit segments from there
            short = [min(nfit[j], max(MIN_SAMPLES, int(round(SHORT_HORIZON / recs[j].sample_time))))
                     for j in mech_use]
            pre = fit_candidate(mcand, plant, [recs[j] for j in mech_use], [sig[j] for j in mech_use],
                                short, points, max_nfev=max_nfev, start=start)
            diag.n_sim[MECHANICS] = diag.n_sim.get(MECHANICS, 0) + pre.n_sim
            fr, ys, sc = fit_and_score(mcand, max_nfev, pre.parameters)
        fits[MECHANICS], sims[MECHANICS], scored[MECHANICS] = fr, ys, sc
    cause, ranking, ties = sel.decide(nominal, scored, MECHANICS)
    if cause == "unexplained" and MECHANICS in fits:
        # mechanics off *and* an effect: refit the mechanics on top of the best input cause; if the
        # two together explain the data, the mechanics come first (calibrate, then diagnose again)
        # (not the gain: a gain and all base parameters scaled by its inverse are the same records)
        other = next((c for c in ranking if c not in (MECHANICS, "gain") and get_cause(c).kind == "input"),
                     None)
        if other is not None:
            oc = get_cause(other)
            mc = mechanics_candidate(plant).combined(oc)
            start = {**_mechanics_start(recs, nfit, uses[MECHANICS], plant, mechanics_candidate(plant)),
                     **fits[other].parameters}
            use = sorted(set(uses[MECHANICS]) | set(uses[other]))
            fr = fit_candidate(mc, plant, [recs[j] for j in use], [sig[j] for j in use],
                               [nfit[j] for j in use], points, max_nfev=max(3, max_nfev // 2), start=start)
            diag.n_sim[MECHANICS] = diag.n_sim.get(MECHANICS, 0) + fr.n_sim
            ys = [simulate_record(fr.plant, r) for r in recs]
            sc = sel.score(ym, ys, ynom, sig, nfit, len(mc.names))
            if sc["misfit"] < min(scored[MECHANICS]["misfit"], scored[other]["misfit"]):
                diag.mechanics_with = {"cause": other,
                                       "parameters": {k: fr.parameters[k] for k in oc.names},
                                       "misfit": float(sc["misfit"])}
                fr.parameters = {k: v for k, v in fr.parameters.items() if k not in oc.names}
                fr.x = np.asarray(fr.x)[:len(fr.parameters)]   # the mechanics' coordinates only
                fits[MECHANICS], sims[MECHANICS], scored[MECHANICS] = fr, ys, sc
                diag.plants["mechanics_base"] = oc.apply(plant, diag.mechanics_with["parameters"])
                uses[MECHANICS] = use
                cause, ranking, ties = sel.decide(nominal, scored, MECHANICS)
    if MECHANICS in fits:
        # the mechanics judged on the records they are fitted to (slow, at rest): mechanics that are
        # off show there whatever else the fast records hold; if their fit removes most of the misfit
        # there, calibrating comes first (an input cause cannot be judged on wrong mechanics)
        own = [j for j in mech_use]
        n0 = float(np.mean([nominal["per_record"][j] for j in own]))
        m1 = float(np.mean([scored[MECHANICS]["per_record"][j] for j in own]))
        diag.mechanics_own = {"nominal": n0, "fitted": m1,
                              "records": [os.path.basename(recs[j].path or "") for j in own]}
        sig_m = scored[MECHANICS]["z"] > sel.Z_SIGNIFICANT and scored[MECHANICS]["aic"] < nominal["aic"]
        if (cause == "unexplained" and sig_m and n0 > sel.NONE_MISFIT
                and m1 < (1.0 - sel.MECHANICS_GAIN) * n0):
            cause, ties = MECHANICS, []
    if cause in fits and cause != MECHANICS:
        cand = get_cause(cause)
        best, others = (fits[cause], sims[cause], scored[cause]), []
        for f in _restart_starts(cand, best[0].parameters):   # each from the best fit so far
            start = dict(best[0].parameters)
            start.update(f)
            new = _restart(cand, start, best[0], max_nfev, fit_and_score)
            if new[2]["misfit"] < best[2]["misfit"]:          # a better optimum: take it
                best, new = new, best
            others.append(new)
        fits[cause], sims[cause], scored[cause] = best
        diag.restarts = [{"parameters": dict(t[0].parameters), "misfit": float(t[2]["misfit"])} for t in others]
        cause, ranking, ties = sel.decide(nominal, scored, MECHANICS)
    diag.cause, diag.ties, diag.scores, diag.nominal_score = cause, ties, scored, nominal
    diag.plants.update({c: f.plant for c, f in fits.items()})
    if cause in fits:
        diag.parameters = {k: _r(v, 5) for k, v in fits[cause].parameters.items()}
        _intervals(diag, cause, fits[cause], plant, recs, uses, nfit)
    if cause in fits and cause != MECHANICS:
        diag.ambiguous = _ambiguous(diag.restarts, fits[cause].parameters, scored[cause]["misfit"])
    diag.next_experiment = _next_experiment(diag, cause, ties, fits)
    diag.candidates = [{"cause": c, "parameters": {k: _r(v, 5) for k, v in fits[c].parameters.items()},
                        "score": _r(scored[c]["misfit"], 5)} for c in ranking]
    # fit before / after on every record (closed-loop ones simulated with the final plant too)
    final = fits[cause].plant if cause in fits else plant
    for i, (k, r) in enumerate(zip(keys, records)):
        ys_after = nom_all[i] if final is plant else (
            sims[cause][idx.index(i)] if i in idx else simulate_record(final, r))
        diag.simulations.setdefault("final", []).append(ys_after)
        fb, fa = record_fit(r, nom_all[i]), record_fit(r, ys_after)
        diag.fit_before[k], diag.fit_after[k] = _r(fb["mean"]), _r(fa["mean"])
        diag.channel_fits[k] = {"before": fb, "after": fa}
        if r.experiment == "sine":
            a = int(0.2 * len(r))
            w = r.meta["frequency"]
            diag.amplitude_errors[k] = {
                "omega": w, "before_db": amplitude_error_db(r.t[a:], y_all[i][a:], nom_all[i][a:], w),
                "after_db": amplitude_error_db(r.t[a:], y_all[i][a:], ys_after[a:], w)}
        if r.experiment in OPEN_LOOP:
            e = y_all[i][:, 1] - ys_after[:, 1]
            diag.residual_tests[k] = {"auto": autocorrelation_test(e), "cross": cross_correlation_test(e, r.u)}
    diag.simulations.update(sims)
    diag.evidence = _evidence(diag, nominal, scored, ranking, ties, fits, keys, records)
    diag.elapsed = time.perf_counter() - t0
    return diag


def _restart(cand, start, best, max_nfev, fit_and_score):
    """One restart of the chosen cause from ``start``: a probe of :data:`RESTART_PROBE_NFEV`
    iterations first; a probe whose cost on the fit segments is still above :data:`RESTART_ABANDON`
    times the best fit's is in a worse basin and is left there unscored (misfit inf: it cannot
    explain the held-out data as well, which the ambiguity check needs to within 15 %); the others
    continue from where the probe stopped with the remaining iterations. (fit, simulations, score)
    as ``fit_and_score``."""
    rest = max_nfev - RESTART_PROBE_NFEV
    if rest <= 0:
        return fit_and_score(cand, max_nfev, start)
    probe = fit_and_score(cand, RESTART_PROBE_NFEV, start, judge=lambda fr: False)   # not scored
    if probe[0].cost > RESTART_ABANDON * best.cost:     # abandoned in a worse basin (misfit inf)
        return probe
    return fit_and_score(cand, rest, probe[0].parameters)


def _restart_starts(cand, p):
    """The restarts of the chosen cause: its first parameter scaled by :data:`RESTART_FACTORS`, and,
    when another parameter sits at its search bound (a resonance fitted at its damping bound), the
    cause's neutral values of the others."""
    n0 = cand.names[0]
    out = [{n0: float(np.clip(p[n0] * f, cand.lower[0], cand.upper[0]))} for f in RESTART_FACTORS]
    at_bound = any(np.isclose(p[q.name], q.lower, rtol=1e-3) or np.isclose(p[q.name], q.upper, rtol=1e-3)
                   for q in cand.params[1:])
    if len(cand.names) > 1 and cand.neutral and at_bound:
        out.append({k: v for k, v in cand.neutral.items() if k != n0})
    return out


def _mechanics_start(recs, nfit, use, plant, mcand):
    """Start of the ``parameters`` output-error fit: the linear inverse-dynamics fit where it gives
    a physical rig inside the search bounds, else the rig's own values."""
    mfit = fit_mechanics([recs[j] for j in use], [nfit[j] for j in use], plant)
    nom = base_parameters(plant.params, plant.config)
    start = {k: nom[k] for k in mcand.names}
    if mfit.n_rows:
        for k, lo, hi in zip(mcand.names, mcand.lower, mcand.upper):
            if lo < mfit.values[k] < hi:
                start[k] = mfit.values[k]
        try:
            mcand.apply(plant, start)
        except ValueError:
            start = {k: nom[k] for k in mcand.names}
    return start


def _intervals(diag, cause, fit, plant, recs, uses, nfit):
    """95 % intervals of the chosen cause's parameters into ``diag`` (profile likelihood; the
    mechanics' from their least-squares fit)."""
    if cause == MECHANICS and "mechanics_base" in diag.plants:
        plant = diag.plants["mechanics_base"]
    cand = mechanics_candidate(plant) if cause == MECHANICS else get_cause(cause)
    use = uses[cause]
    iv = profile_intervals(cand, plant, [recs[j] for j in use], [nfit[j] for j in use], fit.x,
                           tolerance=diag.tolerance, profile=cause != MECHANICS)
    if cause == MECHANICS:      # the CONTRACT's parameters: the base parameters that changed
        nom = base_parameters(plant.params, plant.config)
        changed = {k: v for k, v in iv.items() if not (v.low <= nom[k] <= v.high)}
        diag.parameters = {k: _r(fit.parameters[k], 5) for k in changed}
        iv = changed
    for k, v in iv.items():
        diag.intervals[k] = (_r(v.low, 5), _r(v.high, 5))
        diag.open_ends[k] = v.open
    diag.n_sim[cause] = diag.n_sim.get(cause, 0) + next(iter(iv.values())).n_sim


UNPINNED_FACTOR = 2.0
"""An interval whose half-width exceeds this many times the cause's tolerance (relative to the
estimate; 50 % for a parameter without one) does not pin the parameter."""


def _unpinned(diag, cause) -> list:
    """Names of the chosen cause's parameters the records do not pin."""
    c = get_cause(cause)
    tol = c.tolerance
    out = []
    for k, (lo, hi) in diag.intervals.items():
        v = diag.parameters.get(k)
        if lo is None or hi is None or v is None:
            out.append(k)
            continue
        width = 0.5 * (hi - lo) / max(abs(v), 1e-300)
        if any(diag.open_ends.get(k, ())) or width > UNPINNED_FACTOR * tol.get(k, 0.25):
            out.append(k)
    return out


def _next_experiment(diag, cause, ties, fits):
    """The CONTRACT's next_experiment: for a tie, the chosen cause's experiment (it separates the
    two); for unpinned parameters, the cause's own; else None."""
    if cause not in fits:
        return None
    c = get_cause(cause)
    if c.experiment is None:
        return None
    if cause == MECHANICS:
        return None            # the answer is calibrate, with its own protocol
    unpinned = _unpinned(diag, cause)
    if not ties and not unpinned and diag.ambiguous is None:
        return None
    iv = {k: tuple(v) for k, v in diag.intervals.items()}
    exp = c.experiment(fits[cause].parameters, iv)
    if ties:
        exp["why"] = (f"{cause.replace('_', ' ')} and {', '.join(t.replace('_', ' ') for t in ties)} "
                      f"explain these records equally well: " + exp["why"])
    elif unpinned:
        exp["why"] = f"the records do not pin {', '.join(unpinned)}: " + exp["why"]
    else:
        exp["why"] = "another start explains the records as well with other parameters: " + exp["why"]
    return exp


def _uses(which, rec):
    if which == "fast":
        return rec.sample_time <= FAST_SAMPLE_TIME * (1 + 1e-9)
    if which == "slow":
        return rec.sample_time > FAST_SAMPLE_TIME * (1 + 1e-9)
    return True


MECHANICS_HINT = 0.5
"""An ``unexplained`` diagnosis says that the mechanics look off as well when their fit leaves less
than this fraction of the misfit of the records it is fitted to (75 % removed names ``parameters``)."""
LIGHT_DAMPING = 0.2
"""A fitted resonance with damping below this [-] is called lightly damped in the evidence."""


def _par_text(cause, p):
    return get_cause(cause).describe(p)


def _floor_text(diag):
    return f"floor variances (noise and {100 * diag.tolerance:.3g} % model error)"


def _model_error_text(diag):
    if not diag.model_error:
        return ""
    k, v = max(diag.model_error.items(), key=lambda kv: kv[1])
    return f"the rig's model leaves up to {100 * v:.2g} % of the response ({os.path.basename(k)})"


def _evidence(diag, nominal, scored, ranking, ties, fits, keys, records):
    m0 = nominal["misfit"]
    cause = diag.cause
    fl = _floor_text(diag)
    if cause == "none":
        b = ranking[0]
        return (f"The rig's model explains the held-out data within the noise and the tolerated model "
                f"error (misfit {m0:.2g} {fl}); no candidate improves it materially (best: {b}, "
                f"{scored[b]['misfit']:.2g}).")
    if cause == "unexplained":
        b = ranking[0]
        me = _model_error_text(diag)
        txt = (f"The rig's model leaves a held-out misfit of {m0:.3g} {fl} and no candidate "
               f"in the catalogue removes it (best: {b} with {scored[b]['misfit']:.3g}); the cause is "
               f"outside the catalogue" + (f" ({me}; calibrate the rig: the profile calibrate writes "
               f"carries the model error its model leaves, and the diagnosis tolerates that)."
                                           if me else "."))
        own = diag.mechanics_own
        if (own and MECHANICS in scored and own["fitted"] < MECHANICS_HINT * own["nominal"]
                and own["nominal"] > sel.NONE_MISFIT):
            txt += (f" The mechanics look off as well: a fit of the base parameters lowers the misfit of the "
                    f"records it is fitted to ({', '.join(own['records'])}) from {own['nominal']:.3g} to "
                    f"{own['fitted']:.3g}, but not enough to name them alone; run calibrate first, then "
                    f"diagnose again.")
        return txt
    s = scored[cause]
    if cause == MECHANICS:
        nom = base_parameters(diag.plants["nominal"].params, diag.plants["nominal"].config)
        ch = ", ".join(f"{k} {v:.4g} (model {nom[k]:.4g})" for k, v in diag.parameters.items())
        txt = (f"The mechanics themselves are off: a fit of the base parameters changes "
               f"{ch or 'none of them beyond its interval'}, and lowers the held-out misfit from {m0:.3g} "
               f"to {s['misfit']:.3g} {fl}. Run calibrate on these records and diagnose again with the "
               f"calibrated rig profile.")
        if diag.mechanics_with:
            w = diag.mechanics_with
            txt += (f" The mechanics were refitted on top of {w['cause'].replace('_', ' ')} "
                    f"({_par_text(w['cause'], w['parameters'])}), which the data show as well: expect it "
                    f"in the diagnosis after the calibration.")
        nxt = [c for c in ranking if c != cause]
        if nxt:
            txt += f" The best other candidate, {nxt[0].replace('_', ' ')}, reaches {scored[nxt[0]]['misfit']:.3g}."
        left = _left_over(diag, s)
        if left:
            txt += left
        return txt
    head = ""
    if cause == "resonance" and diag.amplitude_errors:
        k, e = max(diag.amplitude_errors.items(), key=lambda kv: kv[1]["before_db"])
        head = (f"At {e['omega']:.0f} rad/s ({os.path.basename(k)}) the measured amplitude is {e['before_db']:.0f} dB above "
                f"the nominal simulation, which predicts almost nothing there. ")
    words = CAUSES[cause].words
    if cause == "resonance" and fits[cause].parameters["damping"] >= LIGHT_DAMPING:
        words = words.replace("a lightly damped", "a well-damped")     # d = 0.5 is not "lightly"
    txt = (head + f"The data show {words} ({_par_text(cause, fits[cause].parameters)}): it lowers "
           f"the held-out misfit from {m0:.3g} to {s['misfit']:.3g} {fl} (z = {s['z']:.0f}).")
    if ties:
        t = ties[0]
        txt += (f" {t.replace('_', ' ').capitalize()} ({_par_text(t, fits[t].parameters)}, misfit "
                f"{scored[t]['misfit']:.3g}) explains the data equally well: through the encoders the two "
                f"look alike, and a faster or higher-frequency experiment is needed to tell them apart.")
    else:
        nxt = [c for c in ranking if c != cause]
        if nxt:
            txt += f" The next best candidate, {nxt[0].replace('_', ' ')}, reaches only {scored[nxt[0]]['misfit']:.3g}."
    alt = diag.ambiguous
    unpinned = _unpinned(diag, cause)
    if alt is not None or unpinned:
        txt += " But these data do not pin the parameters down"
        if unpinned:
            txt += " (" + ", ".join(f"{k} in [{diag.intervals[k][0]:.4g}, {diag.intervals[k][1]:.4g}]"
                                    for k in unpinned) + ", 95 %)"
        if alt is not None:
            txt += (f": a fit from another start ({_par_text(cause, alt['parameters'])}) explains the "
                    f"held-out data as well (misfit {alt['misfit']:.3g})")
        txt += "; see next_experiment for the experiment that would."
    return txt


def _left_over(diag, s) -> str:
    """For ``parameters``: the records the mechanics fit leaves unexplained (something else may be
    hidden too), as a sentence, or ''."""
    per = s.get("per_record") or []
    if not per or max(per) <= sel.EXPLAINED_MISFIT:
        return ""
    keys = [k for k in diag.fit_before if k not in diag.not_used]
    worst = int(np.argmax(per))
    name = os.path.basename(keys[worst]) if worst < len(keys) else f"record {worst + 1}"
    return (f" The mechanics alone leave {name} at {per[worst]:.3g} {_floor_text(diag)}: something "
            f"else may be hidden as well; it can only be judged on the calibrated mechanics.")


def _ambiguous(restarts, best: dict, best_misfit: float):
    """The first restart that explains the held-out data as well as ``best`` with parameters more than
    AMBIGUOUS_SPREAD apart, or None."""
    for r in restarts:
        if r["misfit"] > AMBIGUOUS_MISFIT * best_misfit:
            continue
        spread = max(abs(r["parameters"][k] - v) / max(abs(v), 1e-300) for k, v in best.items())
        if spread > AMBIGUOUS_SPREAD:
            return r
    return None
