"""Sect. II claims: the identified high-frequency dynamics (IdHFDyn) and what they do to the responses.

The open-loop experiments are simulated on the rig (hanging at rest, down-down) with the course's
protocols of ``data/`` (an 8 V step logged at 20 us, a 5 V sine at 2470 rad/s logged at 50 us): once
on the nominal model and once with the IdHFDyn H(s) identified from the course's data
(:func:`pendcon_course.extension.identified_resonance`). The difference of the two is what the
IdHFDyn add; the encoder resolution of the rig decides whether it can be seen.
"""
from __future__ import annotations

import numpy as np

from ..identification.frequency import lockin
from ..plant import Plant
from ..simulate import simulate
from .registry import claim

STEP = {"amplitude": 8.0, "sample_time": 2e-5, "duration": 0.02}
"""The step of ``data/step_fast.csv``: 8 V, logged at 20 us; the first 20 ms are looked at."""
SINE = {"amplitude": 5.0, "frequency": 2470.0, "sample_time": 5e-5, "duration": 0.2}
"""The sine of ``data/sine_2470.csv``: 5 V at 2470 rad/s, logged at 50 us, 0.2 s (lock-in over the
second half)."""
ABOUT_50_DB = (44.0, 56.0)
"""'approximately 50 dB': within a factor 2 (6 dB) of 50 dB."""


def _open_loop(ctx, kind: str):
    def run():
        p = ctx.params
        if kind == "step":
            n = int(round(STEP["duration"] / STEP["sample_time"]))
            u, ts = np.full(n, STEP["amplitude"]), STEP["sample_time"]
        else:
            ts = SINE["sample_time"]
            t = np.arange(int(round(SINE["duration"] / ts))) * ts
            u = SINE["amplitude"] * np.sin(SINE["frequency"] * t)
        nom = simulate(Plant.nominal("double", p), u=u, sample_time=ts)
        ext = simulate(Plant.extended("double", p, ctx.resonance), u=u, sample_time=ts)
        return nom, ext
    return ctx.memo(("open_loop", kind), run)


@claim("II.1", "The ringing after a step is visible through the encoders: for some milliseconds the "
               "measured step response oscillates.",
       "8 V step from rest hanging (the protocol of data/step_fast.csv), 20 ms: the largest difference "
       "between the simulation with the IdHFDyn and without, over phi and delta, is at least one encoder "
       "count (the rig's encoder_resolution).")
def ringing_visible(ctx):
    nom, ext = _open_loop(ctx, "step")
    diff = max(float(np.max(np.abs(ext.phi - nom.phi))), float(np.max(np.abs(ext.delta - nom.delta))))
    res = ctx.params.encoder_resolution
    return diff >= res, {"ringing_amplitude": diff, "encoder_resolution": res, "counts": diff / res,
                         "resonance_omega": ctx.resonance.omega}


def _sine_amplitudes(ctx):
    nom, ext = _open_loop(ctx, "sine")
    m = nom.t >= SINE["duration"] / 2
    w = SINE["frequency"]
    a_nom = abs(lockin(nom.t[m], nom.phi[m], w)[0])
    a_ext = abs(lockin(ext.t[m], ext.phi[m], w)[0])
    return a_nom, a_ext


@claim("II.2", "At 2470 rad/s the measured amplitude is approximately 50 dB larger than the model "
               "predicts.",
       "5 V sine at 2470 rad/s from rest hanging (data/sine_2470.csv's protocol): lock-in amplitude of phi "
       "over the second half of 0.2 s with the IdHFDyn against without, in dB; 'approximately' = "
       "44..56 dB (a factor 2 around 50 dB).")
def fifty_db(ctx):
    a_nom, a_ext = _sine_amplitudes(ctx)
    db = 20.0 * np.log10(a_ext / a_nom)
    return bool(ABOUT_50_DB[0] <= db <= ABOUT_50_DB[1]), {
        "db": float(db), "amplitude_extended": a_ext, "amplitude_nominal": a_nom,
        "band_db": list(ABOUT_50_DB), "resonance": {"omega": ctx.resonance.omega,
                                                   "damping": ctx.resonance.damping, "k": ctx.resonance.k}}


@claim("II.3", "Without the IdHFDyn the response to the 2470 rad/s sine would be close to zero; the "
               "extended model explains the measured one.",
       "Same sine: the nominal model's phi amplitude is below one encoder count, the extended model's "
       "is at least 2 counts (4 counts peak to peak).")
def sine_explained(ctx):
    a_nom, a_ext = _sine_amplitudes(ctx)
    res = ctx.params.encoder_resolution
    return bool(a_nom < res and a_ext >= 2 * res), {
        "counts_nominal": a_nom / res, "counts_extended": a_ext / res, "encoder_resolution": res}
