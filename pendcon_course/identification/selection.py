"""Model selection: which candidate, if any, explains the data, judged on data the fit did not see.

Every record is split in time: the first :data:`FIT_FRACTION` of its samples are the *fit segment*
(the only data the output-error fits and the frequency-domain initial values see), the rest the
*validation segment*. For the nominal model and for each fitted candidate:

* ``misfit`` (validation): the mean over records of the residual's mean square divided by the noise
  variance of that record and channel (1.0 = the model explains the held-out data down to the noise);
* ``aic`` (fit segments): chi^2 + 2 p (Akaike's criterion with the noise variance known), p the number
  of fitted parameters;
* ``z`` (validation): a test of the improvement against the noise. With d = y_candidate - y_nominal the
  change the candidate makes and e the noise, the drop of chi^2 from nominal to candidate is
  Delta = 2 <d, e> / sigma^2 - S with S = |d / sigma|^2 if the nominal model were true (mean -S,
  standard deviation 2 sqrt(S)), and +S if the candidate were. ``z = (Delta + S) / (2 sqrt(S))``
  counts how many standard deviations Delta lies above what noise alone would give; a candidate is
  significant when ``z > Z_SIGNIFICANT``.

The nominal model is kept (``none``) when its validation misfit is below :data:`NONE_MISFIT` noise
variances: the residual's RMS is then below about twice the noise, which is what the small parameter
deviations of any real rig leave, and no extension is needed however significant a tiny correction
might be. Otherwise a candidate is *accepted* when it is significant, better than nominal by the AIC, and reduces the
validation misfit by at least :data:`MIN_RELATIVE_GAIN` (a relevance threshold: with ten thousand samples
a statistically significant but practically irrelevant improvement is easy to find, e.g. a gain that
absorbs one per cent of unmodelled inertia). The best accepted candidate by validation misfit is the
diagnosis; without one, ``unexplained``. To *explain* the data a candidate must also leave at most
:data:`EXPLAINED_MISFIT` noise variances (residual RMS about 3.5 noise standard deviations): one that
only halves a gross misfit (a gain absorbing part of a 40 % mass error, say) is a partial fit of the
wrong cause, and the report says ``unexplained`` and names it as the best it found. Two accepted candidates whose validation misfits differ by less than
:data:`TIE_RATIO` are reported as explaining the data equally well.
"""
from __future__ import annotations

import numpy as np

__all__ = ["FIT_FRACTION", "Z_SIGNIFICANT", "MIN_RELATIVE_GAIN", "NONE_MISFIT", "TIE_RATIO",
           "EXPLAINED_MISFIT", "noise_sigma", "split", "Score", "score", "decide"]

FIT_FRACTION = 0.7
Z_SIGNIFICANT = 5.0
MIN_RELATIVE_GAIN = 0.25
NONE_MISFIT = 4.0
EXPLAINED_MISFIT = 12.0
TIE_RATIO = 1.10


def noise_sigma(y) -> float:
    """Noise standard deviation of a sampled signal from its third difference [y's unit].

    For white noise var(Delta^3 y) = 20 var(y); a smooth signal contributes (omega T)^3 of its amplitude
    only. Floored at q / sqrt(12), q the smallest non-zero step in the data (the quantisation step the
    data reveal), so a quantised signal that never flickers is not given zero noise.
    """
    y = np.asarray(y, dtype=float)
    d3 = np.diff(y, 3)
    s = float(np.sqrt(np.mean((d3 - d3.mean()) ** 2) / 20.0)) if d3.size > 3 else 0.0
    dy = np.abs(np.diff(y))
    nz = dy[dy > 1e-15]
    q = float(nz.min()) if nz.size else 0.0
    return max(s, q / np.sqrt(12.0), 1e-12)


def split(n: int) -> int:
    """Number of samples in the fit segment of a record of ``n`` samples."""
    return max(2, min(n - 2, int(round(FIT_FRACTION * n))))


class Score(dict):
    """``misfit`` (validation, noise variances), ``aic`` (fit segments), ``z`` (significance),
    ``n_params``, ``per_record`` misfits; a dict so it goes into JSON as it is."""


def score(y_meas: list, y_sim: list, y_nom: list, sigmas: list, n_fit: list, n_params: int) -> Score:
    """Score one model's simulations ``y_sim`` (per record, (N, 2)) against the measurements."""
    per, chi2_fit, delta, s_tot = [], 0.0, 0.0, 0.0
    for y, ys, yn, sg, nf in zip(y_meas, y_sim, y_nom, sigmas, n_fit):
        sg = np.asarray(sg)[None, :]
        rv = (y[nf:] - ys[nf:]) / sg
        per.append(float(np.mean(rv ** 2)))
        chi2_fit += float(np.sum(((y[:nf] - ys[:nf]) / sg) ** 2))
        rn = (y[nf:] - yn[nf:]) / sg
        delta += float(np.sum(rn ** 2) - np.sum(rv ** 2))
        s_tot += float(np.sum(((ys[nf:] - yn[nf:]) / sg) ** 2))
    z = (delta + s_tot) / (2.0 * np.sqrt(s_tot)) if s_tot > 0 else 0.0
    return Score(misfit=float(np.mean(per)), aic=chi2_fit + 2.0 * n_params, z=float(z),
                 n_params=n_params, per_record=per)


def decide(nominal: Score, scored: dict) -> tuple[str, list, list]:
    """(cause, ranking of causes best first by validation misfit, causes tied with the best)."""
    ranking = sorted(scored, key=lambda c: scored[c]["misfit"])
    accepted = [c for c in ranking
                if scored[c]["z"] > Z_SIGNIFICANT and scored[c]["aic"] < nominal["aic"]
                and scored[c]["misfit"] < (1.0 - MIN_RELATIVE_GAIN) * nominal["misfit"]
                and scored[c]["misfit"] <= EXPLAINED_MISFIT]
    if nominal["misfit"] <= NONE_MISFIT:
        return "none", ranking, []
    if not accepted:
        return "unexplained", ranking, []
    best = accepted[0]
    ties = [c for c in accepted[1:] if scored[c]["misfit"] <= TIE_RATIO * scored[best]["misfit"]]
    return best, ranking, ties
