"""Host-in-the-loop control: when a Python loop may close the loop, and what it measured.

The controller normally runs on the device. A host loop (the controller in Python, the device
applying each command at its next sample) adds the link's latency to the loop, so it is allowed only
when that latency is safe:

**Criterion.** With the loop broken at the plant input, ``L(s) = -K(s) G(s)`` (u = K y, y = G u), every
gain crossover ``omega_c`` (|L| = 1) has a phase margin ``PM_c``; a delay ``tau`` turns the Nyquist
curve by ``omega_c tau``, so the delay margin is ``DM = min_c PM_c / omega_c``. The host loop is
refused unless the nominal closed loop is stable and the estimated loop delay
``tau = RTT_p99 + T_s + T_s / 2`` (measured round trip, the wait for the next sample, the ZOH) loses
at most half the phase margin at every crossover: ``tau <= DM / 2``. While it runs, the delay of every
applied command is measured (from the sample index it answers); a delay above ``DM`` e-stops.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import control as ct
import numpy as np

from ..plant import Plant

__all__ = ["delay_margin", "LoopCheck", "HostLoopReport", "check_latency"]


def delay_margin(K, plant: Plant | None = None, equilibrium: str = "up-up",
                 omega=None) -> tuple[float, list]:
    """Delay margin [s] of the loop u = K y around ``plant`` and its crossovers.

    ``plant`` defaults to the extended model (nominal plus the IdHFDyn of eq. (2.3)): the rig's
    best model.

    Returns ``(dm, [(omega_c [rad/s], phase margin [rad]), ...])``; ``dm = inf`` without crossover.
    Raises ValueError when the closed loop is unstable without any delay.
    """
    plant = plant or Plant.extended()
    G = plant.linear(equilibrium, viscous=True)   # with viscous friction: hanging is stable
    K = ct.ss(K)
    if not K.isctime():
        raise ValueError("delay_margin: give the continuous-time controller")
    cl = ct.feedback(ct.ss(G.A, G.B, G.C, G.D), ct.ss(K.A, K.B, K.C, K.D), sign=+1)
    if np.max(np.real(cl.poles())) >= 0:
        raise ValueError("the closed loop is unstable even without delay; no host loop")
    w = np.logspace(-2, 5, 6000) if omega is None else np.asarray(omega, float)
    s = 1j * w
    Gf = np.asarray(G(s)).reshape(2, 1, -1)
    Kf = np.asarray(K(s)).reshape(1, 2, -1)
    L = -np.einsum("ijn,jkn->n", Kf, Gf)
    mag = np.log(np.abs(L))
    cross = np.nonzero(np.sign(mag[:-1]) != np.sign(mag[1:]))[0]
    out = []
    for j in cross:
        f = mag[j] / (mag[j] - mag[j + 1])
        wc = np.exp(np.log(w[j]) + f * (np.log(w[j + 1]) - np.log(w[j])))
        Lc = -(np.asarray(K(1j * wc)).reshape(1, 2) @ np.asarray(G(1j * wc)).reshape(2, 1))[0, 0]
        pm = float(np.mod(np.angle(Lc) + np.pi, 2 * np.pi))
        out.append((float(wc), pm))
    dm = min((pm / wc for wc, pm in out), default=float("inf"))
    return float(dm), out


@dataclass
class LoopCheck:
    """The decision before closing a host loop (times in s)."""

    accepted: bool
    reason: str
    rtt_median: float
    rtt_p99: float
    rtt_max: float
    tau: float
    delay_margin: float
    crossovers: list = field(default_factory=list)


def check_latency(rtts, sample_time: float, dm: float, crossovers=()) -> LoopCheck:
    """Apply the criterion to measured round-trip times ``rtts`` [s]."""
    r = np.asarray(rtts, float)
    if r.size == 0:
        return LoopCheck(False, "no round trip measured (the device did not answer PING)",
                         np.nan, np.nan, np.nan, np.inf, dm, list(crossovers))
    med, p99, mx = float(np.median(r)), float(np.percentile(r, 99)), float(r.max())
    tau = p99 + 1.5 * sample_time
    ok = tau <= dm / 2
    if ok:
        reason = f"loop delay {tau * 1e3:.2f} ms <= half the delay margin {dm * 1e3 / 2:.2f} ms"
    else:
        worst = max(crossovers, key=lambda c: c[0] * tau / c[1]) if crossovers else None
        at = (f"; at omega_c = {worst[0]:.1f} rad/s it loses {np.degrees(worst[0] * tau):.1f} deg of "
              f"{np.degrees(worst[1]):.1f} deg phase margin" if worst else "")
        reason = (f"refused: loop delay {tau * 1e3:.2f} ms (round trip p99 {p99 * 1e3:.2f} ms + 1.5 "
                  f"samples) exceeds half the delay margin {dm * 1e3 / 2:.2f} ms{at}")
    return LoopCheck(ok, reason, med, p99, mx, tau, dm, list(crossovers))


@dataclass
class HostLoopReport:
    """What a host loop measured: loop delay per applied command [s], deadline misses (samples
    where the previous sample's command had not arrived), and the pre-run check."""

    check: LoopCheck
    n_samples: int = 0
    delay_median: float = float("nan")
    delay_p99: float = float("nan")
    delay_max: float = float("nan")
    deadline_misses: int = 0
    recording: object = None

    @staticmethod
    def delays(ks, refs, sample_time):
        """Loop delay [s] of each sample whose applied command answers an earlier sample."""
        ks, refs = np.asarray(ks), np.asarray(refs)
        ok = refs >= 0
        return (ks[ok] - refs[ok]) * sample_time

    def finish(self, rec, ks, refs, sample_time, misses: int) -> "HostLoopReport":
        """Fill in what the run measured (delays from the applied commands, misses, the recording)."""
        d = self.delays(ks, refs, sample_time)
        self.n_samples = rec.n_samples
        if d.size:
            self.delay_median, self.delay_p99 = float(np.median(d)), float(np.percentile(d, 99))
            self.delay_max = float(d.max())
        self.deadline_misses = misses
        self.recording = rec
        return self
