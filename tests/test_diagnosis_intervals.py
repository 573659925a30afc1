"""The 95 % intervals of the diagnosis: their width against the closed form where there is one, and
their coverage over many randomly drawn rigs and effects (the stated rate is a property of many draws,
never of one). Draws are seeded by (cause, seed); the coverage study is marked slow."""
import numpy as np
import pytest

from pendcon_course.causes import get
from pendcon_course.identification import selection as sel
from pendcon_course.identification.candidates import fit_candidate
from pendcon_course.identification.comparison import measured, simulate_record
from pendcon_course.identification.intervals import profile_intervals
from pendcon_course.parameters import NOMINAL
from pendcon_course.plant import Plant
from pendcon_course.refrig import SECTION_II_PLAN, Effect, ReferenceRig, section_ii_experiments
from tests.identification_helpers import drawn


def fit_and_intervals(recs, cause, params, start=None, tolerance=0.0):
    """Fit ``cause`` on ``recs`` (the diagnosis's split and floors) and its profile intervals."""
    c = get(cause)
    plant = Plant.nominal(params=params)
    ym = [measured(r) for r in recs]
    noise = [np.array([sel.noise_sigma(y[:, j]) for j in range(2)]) for y in ym]
    sig = [np.array([sel.floor_sigma(y[:, j], n[j], tolerance) for j in range(2)]) for y, n in zip(ym, noise)]
    nfit = [sel.split(len(r)) for r in recs]
    from pendcon_course.identification.diagnosis import _ratio_points
    pts = _ratio_points(recs, [simulate_record(plant, r) for r in recs], nfit)
    fr = fit_candidate(c, plant, recs, sig, nfit, pts, max_nfev=10, start=start)
    return fr, profile_intervals(c, plant, recs, nfit, fr.x, tolerance=tolerance)


def test_gain_interval_has_the_closed_form_width():
    # a rig without Coulomb friction at small angles is linear in u, so y(factor) = factor y(1): the
    # least-squares standard error of the factor is s / |y(1)| per channel (pooled), s the residual RMS
    params = NOMINAL.with_(r_phi_c=0.0, r_psi_c=0.0)
    rig = ReferenceRig(seed=5, effect=Effect("gain", {"factor": 1.2}), deviations={}, params=params)
    recs = section_ii_experiments(rig, tuple(p for p in SECTION_II_PLAN if p[0] == "sine_50"))
    rec = recs["sine_50"]
    fr, iv = fit_and_intervals([rec], "gain", params, start={"factor": 1.0})
    n = sel.split(len(rec))
    y1 = simulate_record(Plant.nominal(params=params), rec, n)
    e = measured(rec)[:n] - simulate_record(fr.plant, rec, n)
    info = sum(float(y1[:, j] @ y1[:, j]) / float(np.mean(e[:, j] ** 2)) for j in range(2))
    half = 1.96 / np.sqrt(info)
    lo, hi = iv["factor"].low, iv["factor"].high
    assert lo < 1.2 < hi or abs(fr.parameters["factor"] - 1.2) < 4 * half
    assert 0.5 * (hi - lo) == pytest.approx(half, rel=0.35), (lo, hi, half)
    assert not any(iv["factor"].open)


FAST = tuple(p for p in SECTION_II_PLAN if p[0] in ("step_fast", "sine_300", "sine_2470", "chirp"))
SLOW = tuple(p for p in SECTION_II_PLAN if p[0] in ("step_long", "sine_50"))


def coverage(cause, seeds, plan):
    """Fraction of (draw, parameter) whose 95 % interval from :func:`diagnose` holds the truth (the
    rig's exact profile given: statistical coverage), and the draws' details. Draws the diagnosis
    names otherwise (``none`` for an effect the records cannot see) have no interval and are listed
    with ``None``."""
    from pendcon_course.identification import diagnose
    hits, rows = [], []
    for seed in seeds:
        rig_params, effect = drawn(cause, seed)
        rig = ReferenceRig(seed=2000 + seed, effect=effect, deviations={}, params=rig_params)
        recs = list(section_ii_experiments(rig, plan).values())
        d = diagnose(recs, params=rig_params)
        if d.cause != cause:
            rows.append((seed, d.cause, None))
            continue
        for k, true in effect.parameters.items():
            lo, hi = d.intervals[k]
            hits.append(lo <= true <= hi)
            rows.append((seed, k, true, d.parameters[k], lo, hi, hits[-1]))
    return float(np.mean(hits)), rows


@pytest.mark.slow
def test_resonance_intervals_cover_the_truth():
    # resonances drawn log-uniformly over 300-20000 rad/s on drawn rigs: far above the probed band
    # the point estimate is poor, and the interval must be wide enough to hold the truth anyway
    rate, rows = coverage("resonance", range(1, 9), FAST)
    assert rate >= 0.8, rows
    named = {r[0] for r in rows if len(r) == 7}          # draws diagnosed as a resonance
    assert len(named) >= 6, rows                            # the others: `none` (invisible), at most 2


@pytest.mark.slow
def test_delay_and_gain_intervals_cover_the_truth():
    r1, rows1 = coverage("delay", range(1, 11), SLOW)
    r2, rows2 = coverage("gain", range(1, 11), SLOW)
    assert min(r1, r2) >= 0.8, (rows1, rows2)


@pytest.mark.slow
def test_parameters_intervals_cover_the_drawn_rigs_base_parameters():
    # drawn rigs (no effect, exact) diagnosed against the course's profile from the two slow records:
    # the changed base parameters' intervals hold the drawn rig's values
    from pendcon_course.identification import diagnose
    from pendcon_course.identification.mechanics_fit import base_parameters
    hits, rows = [], []
    for seed in range(5, 10):
        rig_params = drawn("parameters", seed)[0]
        rig = ReferenceRig(seed=seed, effect=Effect("none"), deviations={}, params=rig_params)
        recs = section_ii_experiments(rig, SLOW)
        d = diagnose(list(recs.values()), params=NOMINAL)
        assert d.cause == "parameters", d.evidence
        truth = base_parameters(rig_params)
        for k, (lo, hi) in d.intervals.items():
            hits.append(lo <= truth[k] <= hi)
            rows.append((seed, k, truth[k], lo, hi))
    assert np.mean(hits) >= 0.85, rows
