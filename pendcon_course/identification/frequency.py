"""Frequency-domain comparison, like with like: measured against the *simulated response to the same
sampled input* (never against the continuous G(j omega), whose zero-order-hold images would show up as
false peaks).

* sines: a least-squares lock-in at the known frequency (:func:`lockin`), robust to an offset and a slow
  drift;
* broadband records (chirp, PRBS): Welch cross-spectra with the coherence (:func:`welch_ratio`).

The ratio measured / simulated at a frequency is what the model misses there: 1 (0 dB, 0 deg) for a
perfect model; for an extension E(s) at the plant input of linear mechanics it *is* E(j omega).
"""
from __future__ import annotations

import numpy as np
from scipy import signal

__all__ = ["lockin", "lockin_ratio", "welch_ratio", "amplitude_error_db", "RatioPoint"]


def lockin(t, y, omega: float, drift_order: int = 3) -> tuple[complex, float]:
    """Least-squares lock-in: fit ``y ~ Re(A exp(j omega t)) + polynomial(t)``.

    The polynomial (Legendre, degree ``drift_order``) absorbs the slow swing of the pendulum that a
    sine's start-up excites: over a window of tens of milliseconds it is a smooth curve far larger
    than the kHz response, and a mere offset and trend would let it leak into A.

    Parameters
    ----------
    t : sample times [s]; y : samples; omega : the known frequency [rad/s].

    Returns
    -------
    A : complex amplitude (|A| in y's unit, angle(A) the phase [rad] relative to cos(omega t)).
    std : standard deviation of the real and of the imaginary part of A estimated from the fit's
        residual (white-noise approximation), in y's unit.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    span = max(t[-1] - t[0], 1e-300)
    tn = 2.0 * (t - t[0]) / span - 1.0
    poly = np.polynomial.legendre.legvander(tn, drift_order)
    X = np.column_stack([np.cos(omega * t), -np.sin(omega * t), poly])
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    r = y - X @ coef
    dof = max(t.size - X.shape[1], 1)
    s2 = float(r @ r) / dof
    std = float(np.sqrt(2.0 * s2 / t.size))
    return complex(coef[0], coef[1]), std


class RatioPoint(tuple):
    """(omega [rad/s], ratio measured/simulated (complex), weight = 1/variance of the ratio)."""

    __slots__ = ()

    def __new__(cls, omega, ratio, weight):
        return super().__new__(cls, (float(omega), complex(ratio), float(weight)))

    omega = property(lambda s: s[0])
    ratio = property(lambda s: s[1])
    weight = property(lambda s: s[2])


def lockin_ratio(t, y_meas, y_sim, omega: float) -> RatioPoint:
    """Measured / simulated complex amplitude at ``omega``, both channels pooled (weighted LS).

    ``y_meas``, ``y_sim``: (N, n_channels). The pooled ratio minimises
    sum_ch |A_meas - R A_sim|^2 / s_ch^2 with s_ch the lock-in standard deviation of each channel.
    """
    num, den = 0j, 0.0
    for j in range(y_meas.shape[1]):
        am, sm = lockin(t, y_meas[:, j], omega)
        asim, _ = lockin(t, y_sim[:, j], omega)
        w = 1.0 / max(sm, 1e-30) ** 2
        num += w * np.conj(asim) * am
        den += w * abs(asim) ** 2
    if den == 0.0:
        return RatioPoint(omega, 1.0, 0.0)
    return RatioPoint(omega, num / den, den)


def welch_ratio(y_meas, y_sim, sample_time: float, nperseg: int = 1024):
    """Welch estimate of measured / simulated per frequency, for a broadband record.

    Returns ``omega`` [rad/s], ``ratio`` = S_{sim,meas} / S_{sim,sim} (complex, channels pooled) and
    the coherence between the simulated and the measured response (1: the measurement is a linear,
    noise-free image of the simulation at that frequency). Its variance is approximately
    |ratio|^2 (1 - coh) / (2 n_avg coh) (Bendat and Piersol), returned as ``var``.
    """
    fs = 1.0 / sample_time
    nperseg = int(min(nperseg, y_meas.shape[0]))
    sxy, sxx, syy = 0.0, 0.0, 0.0
    for j in range(y_meas.shape[1]):
        x, y = y_sim[:, j] - y_sim[:, j].mean(), y_meas[:, j] - y_meas[:, j].mean()
        f, pxy = signal.csd(x, y, fs=fs, nperseg=nperseg)
        _, pxx = signal.welch(x, fs=fs, nperseg=nperseg)
        _, pyy = signal.welch(y, fs=fs, nperseg=nperseg)
        sxy, sxx, syy = sxy + pxy, sxx + pxx, syy + pyy
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = sxy / sxx
        coh = np.abs(sxy) ** 2 / (sxx * syy)
    n_avg = max(1, 2 * y_meas.shape[0] // nperseg - 1)
    coh = np.clip(np.nan_to_num(coh), 0.0, 1.0)
    var = np.abs(ratio) ** 2 * (1.0 - coh + 1e-12) / (2.0 * n_avg * np.maximum(coh, 1e-12))
    return 2 * np.pi * f, np.nan_to_num(ratio), coh, var


def amplitude_error_db(t, y_meas, y_sim, omega: float) -> float:
    """Measured minus simulated amplitude at ``omega`` [dB], channels pooled (root of summed
    squared amplitudes)."""
    am = np.sqrt(sum(abs(lockin(t, y_meas[:, j], omega)[0]) ** 2 for j in range(y_meas.shape[1])))
    asim = np.sqrt(sum(abs(lockin(t, y_sim[:, j], omega)[0]) ** 2 for j in range(y_sim.shape[1])))
    return float(20.0 * np.log10(max(am, 1e-300) / max(asim, 1e-300)))
