"""95 % intervals, what the records cannot determine, and the evidence sentence.

Intervals are ``estimate +- t_{0.975, S - p} * standard error`` from the refinement's cluster-robust
covariance (:func:`.shooting.covariance`; S segments, p fitted parameters). The named parameters
adjusted to carry the base parameters get intervals by the delta method (the numerical Jacobian of
:func:`.base.named_from_base`), *given START's values of the parameters kept*: they are as sure as the
base parameters only if START's masses are right.

Two kinds of "not determined":

* structural (``not_identifiable``): the named parameters that enter only through the base
  parameters and keep START's value: m1 or l1 and m2 or l2 (one of each pair is adjusted), J_rotor1
  and gear1 (only J_rotor1 gear1^2 in M11), gear2 and k_i, J_rotor2 when START's gear2 makes M12c
  vanish, c_a when nothing fixes the scale (a voltage rig without u2);
* practical (``poorly_determined``): base parameters whose 95 % interval is wider than
  :data:`WIDE` of their size (or contains zero for a friction coefficient): these records do not pin
  them; the evidence says which experiment would.
"""
from __future__ import annotations

import numpy as np
from scipy.stats import t as student_t

from .base import base_from_named

__all__ = ["interval_halfwidth", "named_intervals", "not_identifiable", "poorly_determined", "WIDE",
           "NEXT_EXPERIMENT"]

WIDE = 0.5
"""A base parameter whose 95 % half-width exceeds half its value is "poorly determined"."""

NEXT_EXPERIMENT = {
    "M12c": "swing both links through large relative angles (delta over +-pi/2) with the elbow motor "
            "geared as in START",
    "r_phi_c": "slow sweeps of phi (a low-frequency sine) so phi_dot changes sign often at low speed",
    "r_phi_v": "fast swings of link 1 (large phi_dot)",
    "r_psi_c": "free swings of link 2 with link 1 held, many reversals of delta_dot",
    "r_psi_v": "large elbow swings (large delta_dot)",
    "M11": "a richer torque at D1 (a multisine over 1-20 rad/s)",
    "M22": "an elbow torque u2 or large swings of link 2",
    "b": "large relative angles and speeds of the two links",
    "a1": "swings of link 1 far from hanging", "a2": "swings of link 2 far from hanging",
    "k": "record the elbow torque u2 (a known torque fixes the scale)",
}
"""Which experiment pins which base parameter (also in docs/your-rig.md)."""


def interval_halfwidth(cov: np.ndarray, dof: int, level: float = 0.95) -> np.ndarray:
    """Half-widths of the two-sided ``level`` intervals from a covariance matrix."""
    q = float(student_t.ppf(0.5 + level / 2.0, max(dof, 1)))
    return q * np.sqrt(np.clip(np.diag(cov), 0.0, None))


def named_intervals(start: dict, base: dict, names: list, cov: np.ndarray, halfwidth_factor: float,
                    representatives: dict) -> dict:
    """95 % intervals of the adjusted named parameters by the delta method; ``names`` are the base
    parameters ``cov`` is over, ``halfwidth_factor`` the t quantile."""
    named, _ = _with_same_choice(start, base, representatives)
    outs = [v for v in representatives.values()]
    J = np.zeros((len(outs), len(names)))
    for j, name in enumerate(names):
        h = 1e-6 * max(abs(base[name]), 1e-9)
        b2 = dict(base)
        b2[name] += h
        n2, _ = _with_same_choice(start, b2, representatives)
        J[:, j] = [(n2[o] - named[o]) / h for o in outs]
    var = np.einsum("ij,jk,ik->i", J, cov, J)
    hw = halfwidth_factor * np.sqrt(np.clip(var, 0.0, None))
    return {o: [float(named[o] - w), float(named[o] + w)] for o, w in zip(outs, hw)}


def _with_same_choice(start, base, reps):
    from .base import _adjust
    c2 = "J2S" if reps["M22"] == "m2" else reps["a2"]
    c1 = "J1S" if reps["M11"] == "m1" else reps["a1"]
    return _adjust(start, base, (c2, c1))


def not_identifiable(start: dict, representatives: dict, scale_fixed_by_k: bool) -> list:
    """The named mechanical parameters kept from START (structurally not determined)."""
    keep = [n for n in ("m1", "l1", "J1S", "m2", "l2", "J2S") if n not in representatives.values()]
    keep += ["J_rotor1", "gear1", "gear2"]
    if "J_rotor2" not in representatives.values():
        keep.append("J_rotor2")
    if start.get("input", "voltage") != "torque":
        keep.append("k_i")
        if scale_fixed_by_k:
            keep.append("c_a")
    return keep


def poorly_determined(base: dict, names: list, halfwidth: np.ndarray) -> list:
    """Base parameters the records do not pin (see :data:`WIDE`)."""
    out = []
    for name, w in zip(names, halfwidth):
        v = abs(base[name])
        if name.startswith("offset") or name.startswith("input_timing"):
            continue
        if name.startswith("r_") and w >= v:
            out.append(name)
        elif not name.startswith("r_") and w > WIDE * v:
            out.append(name)
    return out


def base_of(named: dict) -> dict:
    """Alias of :func:`.base.base_from_named` (for the evidence's before/after table)."""
    return base_from_named(named)
