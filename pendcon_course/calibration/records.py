"""A record as calibration sees it: measured angles, the input through the known actuator, and its segments.

The actuator between ``u`` and the torque is taken from START and not fitted: the limit +-u_max and
the PWM lag 1/(T_pwm s + 1) of a voltage rig (paper Sect. II); nothing on a torque rig (``u`` is the
torque at D1 [N m], limited only if the profile gives u_max). Since it is linear after the limit and
``u`` is held over each sample (CONTRACT), the voltage u_eff at every instant follows in closed form
from the record's ``u``: within sample k, ``u_eff(tau) = u_sat[k] + (u_eff[k] - u_sat[k]) exp(-tau /
T_pwm)``. The record's first u_eff is taken at its steady value u_sat[0] (the PWM lag forgets its
start within a millisecond).

Segments: every record is cut into consecutive segments of :data:`SEGMENT_S` seconds; every
:data:`HOLD_OUT_EVERY`-th segment is held out (not fitted) and judges the fit.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["CalRecord", "SEGMENT_S", "HOLD_OUT_EVERY", "from_record", "segments"]

SEGMENT_S = 0.2
"""Length [s] of a multiple-shooting segment: long enough to see inertia and friction act, short
enough that a double pendulum's chaotic divergence stays small (a few tenths of a second)."""

HOLD_OUT_EVERY = 4
"""Every 4th segment of each record is held out: interleaved, so held-out data cover every motion."""


@dataclass
class CalRecord:
    """One record: ``phi_m``, ``delta_m`` measured [rad]; ``u`` [V] (or [N m] on a torque rig), ``u2``
    [N m]; ``u_sat`` after the limit and ``u_eff0`` the actuator output at each sample instant."""

    name: str
    sample_time: float
    u: np.ndarray
    u2: np.ndarray
    phi_m: np.ndarray
    delta_m: np.ndarray
    u_sat: np.ndarray
    u_eff0: np.ndarray
    T_pwm: float

    def __len__(self):
        return int(self.u.size)


def actuator_samples(u, sample_time: float, T_pwm: float, u_max):
    """(u_sat, u_eff at each sample instant) for ZOH input ``u`` through the limit and the PWM lag."""
    u = np.asarray(u, dtype=float)
    u_sat = u if u_max is None or not np.isfinite(u_max) else np.clip(u, -u_max, u_max)
    if T_pwm <= 0:
        return u_sat, u_sat.copy()
    a = np.exp(-sample_time / T_pwm)
    from scipy.signal import lfilter
    # u_eff[k+1] = a u_eff[k] + (1 - a) u_sat[k], u_eff[0] = u_sat[0]
    ue = np.empty_like(u_sat)
    ue[0] = u_sat[0]
    if u_sat.size > 1:
        zi = np.array([a * u_sat[0]])
        ue[1:] = lfilter([1.0 - a], [1.0, -a], u_sat[:-1], zi=zi)[0]
    return u_sat, ue


def from_record(rec, start: dict, name: str | None = None) -> CalRecord:
    """A :class:`CalRecord` from a CONTRACT record (``dataio.Record``) and START's named parameters."""
    torque = start.get("input", "voltage") == "torque"
    cols = rec.columns
    n = cols["t"].size
    u2 = np.asarray(cols["u2"], dtype=float) if "u2" in cols else np.zeros(n)
    u_max = start.get("u_max")
    T = 0.0 if torque else float(start["T_pwm"])
    u_sat, ue = actuator_samples(cols["u"], rec.sample_time, T, u_max)
    return CalRecord(name or rec.name, float(rec.sample_time), np.asarray(cols["u"], dtype=float), u2,
                     np.asarray(cols["phi"], dtype=float), np.asarray(cols["delta"], dtype=float),
                     u_sat, ue, T)


def u_eff_at(rec: CalRecord, k: np.ndarray, tau: float) -> np.ndarray:
    """u_eff at ``tau`` [s] into samples ``k``."""
    if rec.T_pwm <= 0:
        return rec.u_sat[k]
    return rec.u_sat[k] + (rec.u_eff0[k] - rec.u_sat[k]) * np.exp(-tau / rec.T_pwm)


def segments(rec: CalRecord, segment_s: float = SEGMENT_S, margin: int = 0):
    """(starts, length, held_out) of the record's segments: sample index of each start, the common
    length in samples and a boolean mask of the held-out ones. ``margin`` samples are skipped at both
    ends (where a zero-phase filter has no data on one side)."""
    n_seg = max(int(round(segment_s / rec.sample_time)), 4)
    starts = np.arange(margin, len(rec) - margin - n_seg + 1, n_seg)
    held = (np.arange(starts.size) % HOLD_OUT_EVERY) == HOLD_OUT_EVERY - 1
    return starts, n_seg, held
