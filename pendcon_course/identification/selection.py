"""Model selection: which candidate, if any, explains the data, judged on data the fit did not see.

**The error floor.** No model of a real rig reaches the encoder noise: the rig's own (calibrated) model
leaves a model error, a fraction of the response. Every residual is therefore judged against a floor
per record and channel, ``floor^2 = sigma^2 + (tolerance * A)^2``: ``sigma`` the encoder noise
(:func:`noise_sigma`), ``A`` the RMS of the measured response above the noise, ``tolerance`` the
relative model error the rig's model is allowed (the rig profile's ``model_error``, which
``calibrate`` writes; or the user's). The diagnosis also *measures* the model error the rig's model
leaves (the nominal residual relative to ``A``) and reports it, so a user can see what to set.

Every record is split in time: the first :data:`FIT_FRACTION` of its samples are the *fit segment*
(the only data the fits and the frequency-domain initial values see), the rest the *validation
segment*. For the nominal model and for each fitted candidate:

* ``misfit`` (validation): the mean over records of the residual's mean square divided by the floor
  variance of that record and channel (1.0 = the model explains the held-out data within the floor);
* ``aic`` (fit segments): chi^2 + 2 p (Akaike's criterion, chi^2 in floor variances), p the number of
  fitted parameters;
* ``z`` (validation): a test of the improvement against the floor. With d = y_candidate - y_nominal the
  change the candidate makes and e what is left, the drop of chi^2 from nominal to candidate is
  Delta = 2 <d, e> / floor^2 - S with S = |d / floor|^2 if the nominal model were true (mean -S,
  standard deviation 2 sqrt(S)), and +S if the candidate were. ``z = (Delta + S) / (2 sqrt(S))``
  counts how many standard deviations Delta lies above what chance alone would give; a candidate is
  significant when ``z > Z_SIGNIFICANT``.

The nominal model is kept (``none``) when its validation misfit is below :data:`NONE_MISFIT` floor
variances and no single record's is above :data:`EXPLAINED_MISFIT` (an effect one record shows
strongly is not averaged away by records that cannot see it). Otherwise a candidate is *accepted* when it is significant, better than nominal by the AIC,
reduces the validation misfit by at least :data:`MIN_RELATIVE_GAIN` (relevance) and leaves at most
:data:`EXPLAINED_MISFIT` floor variances (it explains the data, not only part of them). Accepted
candidates within :data:`TIE_RATIO` of the best misfit (or all below :data:`FLOOR_TIE`) explain the
data equally well: the one with the
fewest parameters is the diagnosis (a gain error and all mechanics scaled by its inverse are the same
data), the others are its ties. Without an accepted candidate, ``parameters`` (the mechanics
themselves) is still the diagnosis when it is significant and removes at least :data:`MECHANICS_GAIN`
of the misfit: mechanics that are off must be calibrated before any other cause can be judged.
Otherwise ``unexplained``.
"""
from __future__ import annotations

import numpy as np

from ..parameters import COURSE

__all__ = ["FIT_FRACTION", "Z_SIGNIFICANT", "MIN_RELATIVE_GAIN", "NONE_MISFIT", "TIE_RATIO",
           "EXPLAINED_MISFIT", "MECHANICS_GAIN", "FLOOR_TIE", "DEFAULT_TOLERANCE", "noise_sigma", "response_rms",
           "floor_sigma", "relative_model_error", "split", "Score", "score", "decide"]

FIT_FRACTION = 0.7
Z_SIGNIFICANT = 5.0
MIN_RELATIVE_GAIN = 0.25
NONE_MISFIT = 4.0
EXPLAINED_MISFIT = 12.0
TIE_RATIO = 1.10
MECHANICS_GAIN = 0.75
FLOOR_TIE = 2.0
"""Candidates that both leave at most this many floor variances (residual RMS within about 1.4 floors)
explain the data alike: they tie whatever their ratio (the simplest is named: joint-1 friction or a
gain, not all the mechanics that contain them)."""
DEFAULT_TOLERANCE = COURSE.model_error
"""Relative model error [-] the course's rig model is allowed: its profile's ``model_error`` (2 %: the
course's model leaves 1.5-2.1 % on the long step, its documented parameter deviations of 1-10 %). The
diagnosis takes the rig profile's ``model_error`` (which ``calibrate`` writes: the error the
calibrated model leaves on held-out records) unless the user gives a tolerance."""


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


def response_rms(y, sigma: float) -> float:
    """RMS of a channel's response above the noise [y's unit]: sqrt(max(var(y) - sigma^2, 0))."""
    y = np.asarray(y, dtype=float)
    return float(np.sqrt(max(float(np.var(y)) - sigma ** 2, 0.0)))


def floor_sigma(y, sigma: float, tolerance: float) -> float:
    """The error floor of a channel: sqrt(sigma^2 + (tolerance * response RMS)^2) [y's unit]."""
    return float(np.hypot(sigma, tolerance * response_rms(y, sigma)))


def relative_model_error(y, yhat, sigma: float) -> float | None:
    """The model error a simulation ``yhat`` leaves on one channel ``y``, relative to the response:
    sqrt(max(mean((y - yhat)^2) - sigma^2, 0)) / response RMS [-] (the encoder noise ``sigma``
    taken off both); None when the response is not above the noise (RMS <= 3 sigma: nothing to be
    relative to). The same measure for the diagnosis's nominal model and ``calibrate``'s held-out
    records, so a calibrated profile's ``model_error`` is the tolerance the diagnosis needs."""
    y = np.asarray(y, dtype=float)
    a = response_rms(y, sigma)
    if not a > 3.0 * sigma:
        return None
    e2 = float(np.mean((y - np.asarray(yhat, dtype=float)) ** 2))
    return float(np.sqrt(max(e2 - sigma ** 2, 0.0)) / a)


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


def decide(nominal: Score, scored: dict, mechanics: str = "parameters") -> tuple[str, list, list]:
    """(cause, ranking of causes best first by validation misfit, causes tied with the chosen one)."""
    ranking = sorted(scored, key=lambda c: scored[c]["misfit"])
    if nominal["misfit"] <= NONE_MISFIT and max(nominal.get("per_record") or [0.0]) <= EXPLAINED_MISFIT:
        return "none", ranking, []

    def significant(c):
        return scored[c]["z"] > Z_SIGNIFICANT and scored[c]["aic"] < nominal["aic"]

    accepted = [c for c in ranking if significant(c)
                and scored[c]["misfit"] < (1.0 - MIN_RELATIVE_GAIN) * nominal["misfit"]
                and scored[c]["misfit"] <= EXPLAINED_MISFIT]
    if not accepted:
        m = scored.get(mechanics)
        if m is not None and significant(mechanics) and m["misfit"] < (1.0 - MECHANICS_GAIN) * nominal["misfit"]:
            return mechanics, ranking, []
        return "unexplained", ranking, []
    best = accepted[0]
    near = [c for c in accepted
            if scored[c]["misfit"] <= max(TIE_RATIO * scored[best]["misfit"], FLOOR_TIE)]
    chosen = min(near, key=lambda c: (scored[c]["n_params"], scored[c]["misfit"]))
    ties = [c for c in near if c != chosen]
    return chosen, ranking, ties
