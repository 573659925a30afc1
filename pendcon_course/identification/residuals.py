"""Residual tests: is what the model leaves over white noise, and independent of the input?

* :func:`autocorrelation_test`: the normalised autocorrelation of the residual at lags 1..M; for white
  noise each estimate is approximately N(0, 1/N), so the bound is z / sqrt(N).
* :func:`cross_correlation_test`: residual against input at lags -M..M. Under the null hypothesis
  (residual independent of the input) the variance of the estimate is (Bartlett)
  sum_k rho_ee(k) rho_uu(k) / N, which is 1/N only when one of the two is white; an input like a step
  or a slow sine is strongly autocorrelated, and the naive bound 1/sqrt(N) would then reject a correct
  model. The bound used here is z sqrt(sum_k rho_ee(k) rho_uu(k) / N).

``z`` is the two-sided normal quantile for ``alpha`` (2.58 for 99 %); the verdict ``passed`` uses the
Bonferroni bound over all lags, so that the whole test, not each lag, has level ``alpha``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

__all__ = ["correlation", "autocorrelation_test", "cross_correlation_test", "CorrelationTest"]


def correlation(a, b, maxlag: int) -> np.ndarray:
    """Normalised cross-correlation r_ab(k) = sum_t a(t+k) b(t) / (N s_a s_b), k = -maxlag..maxlag
    (means removed; biased estimator, as in system identification texts)."""
    a = np.asarray(a, float) - np.mean(a)
    b = np.asarray(b, float) - np.mean(b)
    n = a.size
    nfft = 1 << int(np.ceil(np.log2(2 * n)))
    full = np.fft.irfft(np.fft.rfft(a, nfft) * np.conj(np.fft.rfft(b, nfft)), nfft)
    lags = np.arange(-maxlag, maxlag + 1)
    r = full[lags % nfft]
    norm = np.sqrt(float(a @ a) * float(b @ b))
    return r / norm if norm > 0 else np.zeros_like(r)


@dataclass
class CorrelationTest:
    """Result of a correlation test: lags, estimates, the (per-lag) bound, the fraction outside it."""

    lags: np.ndarray
    values: np.ndarray
    bound: float
    outside: float       # fraction of lags with |value| > bound
    alpha: float

    @property
    def joint_bound(self) -> float:
        """The bound for the largest |value| over all lags at level ``alpha`` (Bonferroni)."""
        return self.bound * _z(self.alpha / self.lags.size) / _z(self.alpha)

    @property
    def passed(self) -> bool:
        """No lag beyond :attr:`joint_bound`: the test over all lags together holds level ``alpha``
        (a per-lag count would let one strong lag, a missed delay say, through)."""
        return bool(np.max(np.abs(self.values)) <= self.joint_bound)


def _z(alpha):
    return float(stats.norm.ppf(1.0 - alpha / 2.0))


def autocorrelation_test(e, maxlag: int = 25, alpha: float = 0.01) -> CorrelationTest:
    """Whiteness of the residual ``e`` at lags 1..maxlag (bound z / sqrt(N))."""
    r = correlation(e, e, maxlag)[maxlag + 1:]
    bound = _z(alpha) / np.sqrt(np.size(e))
    return CorrelationTest(np.arange(1, maxlag + 1), r, bound, float(np.mean(np.abs(r) > bound)), alpha)


def cross_correlation_test(e, u, maxlag: int = 25, alpha: float = 0.01,
                           bartlett_lags: int | None = None) -> CorrelationTest:
    """Independence of residual ``e`` and input ``u`` at lags -maxlag..maxlag (Bartlett bound).

    ``bartlett_lags``: how many lags enter the variance sum (default N // 4).
    """
    n = np.size(e)
    m = bartlett_lags or max(maxlag, n // 4)
    ree = correlation(e, e, m)
    ruu = correlation(u, u, m)
    var = max(float(np.sum(ree * ruu)), 1e-6) / n
    bound = _z(alpha) * np.sqrt(var)
    r = correlation(e, u, maxlag)
    return CorrelationTest(np.arange(-maxlag, maxlag + 1), r, bound, float(np.mean(np.abs(r) > bound)),
                           alpha)
