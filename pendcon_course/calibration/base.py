"""The base parameters of the pendubot's mechanics: what records can determine, and how they map to a profile.

The equations of motion (absolute angles phi, psi from hanging; delta = psi - phi; the paper's
convention, see :mod:`pendcon_course.mechanics`) with a rotor behind a gear at D1, a motor at D2
carried by link 1 and a known torque u2 at D2::

    M11 phi'' + M12 psi'' - b sin(delta) psi'^2 + a1 sin(phi) = tau1 - f1 + f2 - u2
    M12 phi'' + M22 psi'' + b sin(delta) phi'^2 + a2 sin(psi) = u2 - f2

    M11 = J1S + m1 l1^2 + m2 L^2 + J_rotor1 gear1^2 + J_rotor2 (1 - gear2)^2
    M22 = J2S + m2 l2^2 + J_rotor2 gear2^2
    M12 = b cos(delta) + M12c,   M12c = J_rotor2 gear2 (1 - gear2),   b = m2 l2 L
    a1 = (m1 l1 + m2 L) g,   a2 = m2 l2 g
    f1 = r_phi_c sign(phi') + r_phi_v phi',   f2 = r_psi_c sign(delta') + r_psi_v delta'
    tau1 = k u_eff (k = c_a k_i [N m/V], u_eff the voltage after the limit and the PWM lag),
           or tau1 = u on a rig with input = "torque"

They are *linear* in the base parameters :data:`BASE` (plus the encoder offsets, which enter through
the measured angles: measured = true + offset). The individual masses, lengths and inertias are not:
records determine only these combinations. A fitted profile keeps START's value of every named
parameter the data cannot determine and adjusts one chosen *representative* per base parameter
(:func:`named_from_base`: l2 or m2 for a2, L for b, l1 or m1 for a1, J_rotor2 for M12c, J2S for M22,
J1S for M11, c_a for k) so that the profile reproduces the fitted base parameters exactly.

The equations are homogeneous in (M, b, a, r, k): multiplying all of them by a constant changes
nothing. A known torque fixes the scale: ``u`` on a torque rig, or a recorded ``u2`` at D2 on a
voltage rig (then k is determined too). A voltage rig without ``u2`` keeps START's torque constant
k = c_a k_i and every other base parameter is determined relative to it.
"""
from __future__ import annotations

import numpy as np

from ..parameters import G

__all__ = ["BASE", "UNITS", "DESCRIPTION", "CHOICES", "NAMED_DEFAULTS", "named_start", "base_from_named",
           "named_from_base", "CalibrationError"]

BASE = ("M11", "M22", "b", "M12c", "a1", "a2", "r_phi_c", "r_phi_v", "r_psi_c", "r_psi_v", "k",
        "offset_phi", "offset_delta")
"""The base parameters, in the order of the regressor's columns (offsets last)."""

UNITS = {"M11": "kg m^2", "M22": "kg m^2", "b": "kg m^2", "M12c": "kg m^2", "a1": "N m", "a2": "N m",
         "r_phi_c": "N m", "r_phi_v": "N m s/rad", "r_psi_c": "N m", "r_psi_v": "N m s/rad",
         "k": "N m/V", "offset_phi": "rad", "offset_delta": "rad"}
"""SI unit of each base parameter."""

DESCRIPTION = {
    "M11": "inertia of link 1 about D1 with everything it carries, rotors seen through their gears",
    "M22": "inertia of link 2 about D2 with the D2 rotor seen through its gear",
    "b": "coupling m2 l2 L of the two links (the cos(delta) part of M12)",
    "M12c": "constant part of M12, J_rotor2 gear2 (1 - gear2) of the D2 motor",
    "a1": "gravity torque amplitude (m1 l1 + m2 L) g of link 1",
    "a2": "gravity torque amplitude m2 l2 g of link 2",
    "r_phi_c": "Coulomb friction at D1", "r_phi_v": "viscous friction at D1",
    "r_psi_c": "Coulomb friction at D2", "r_psi_v": "viscous friction at D2",
    "k": "torque constant c_a k_i at D1", "offset_phi": "zero offset of the D1 encoder",
    "offset_delta": "zero offset of the D2 encoder"}


NAMED_DEFAULTS = {"J_rotor1": 0.0, "gear1": 1.0, "J_rotor2": 0.0, "gear2": 1.0, "offset_phi": 0.0,
                  "offset_delta": 0.0, "input": "voltage"}
"""Values of the rotor, gear, offset and input fields for a parameter set that predates them."""


class CalibrationError(ValueError):
    """The records cannot be calibrated (one line saying why); a DataError at the command line."""


def named_start(params) -> dict:
    """START's named parameters as a dict (SI), with the rotor/gear/offset/input defaults filled in.

    ``params`` is a :class:`~pendcon_course.parameters.PlantParameters` or a mapping of names.
    """
    d = dict(params) if isinstance(params, dict) else params.as_dict()
    for key, val in NAMED_DEFAULTS.items():
        d.setdefault(key, val)
    return d


def m12c_structural_zero(named: dict) -> bool:
    """True when START's gear2 makes M12c = J_rotor2 gear2 (1 - gear2) zero whatever J_rotor2 is."""
    g2 = float(named["gear2"])
    return g2 * (1.0 - g2) == 0.0


def base_from_named(named: dict) -> dict:
    """The base parameters :data:`BASE` of a named parameter set (SI)."""
    n = named
    jr1, g1, jr2, g2 = (float(n[k]) for k in ("J_rotor1", "gear1", "J_rotor2", "gear2"))
    m11 = n["J1S"] + n["m1"] * n["l1"] ** 2 + n["m2"] * n["L"] ** 2 + jr1 * g1 ** 2 + jr2 * (1 - g2) ** 2
    m22 = n["J2S"] + n["m2"] * n["l2"] ** 2 + jr2 * g2 ** 2
    torque = n.get("input", "voltage") == "torque"
    return {"M11": m11, "M22": m22, "b": n["m2"] * n["l2"] * n["L"], "M12c": jr2 * g2 * (1 - g2) + 0.0,
            "a1": (n["m1"] * n["l1"] + n["m2"] * n["L"]) * G, "a2": n["m2"] * n["l2"] * G,
            "r_phi_c": n["r_phi_c"], "r_phi_v": n["r_phi_v"], "r_psi_c": n["r_psi_c"],
            "r_psi_v": n["r_psi_v"], "k": 1.0 if torque else n["c_a"] * n["k_i"],
            "offset_phi": n["offset_phi"], "offset_delta": n["offset_delta"]}


CHOICES = tuple((c2, c1) for c2 in ("l2", "m2", "J2S") for c1 in ("l1", "m1", "J1S"))
"""Which named parameters of each link carry its base parameters, tried in this order; the first
choice that leaves every length and inertia non-negative is taken. Link 2 (a2, M22): ``"l2"`` adjusts
l2 (a2 = m2 l2 g) and J2S (M22), keeping START's m2; ``"m2"`` adjusts m2 and J2S, keeping l2;
``"J2S"`` keeps START's J2S and adjusts both m2 and l2 (l2 = (M22 - J2S - J_rotor2 gear2^2) g / a2).
Link 1 (a1, M11) the same with m1, l1, J1S. START's masses are usually better known than the centres
of gravity, so lengths are adjusted first."""


def named_from_base(start: dict, base: dict, check: bool = True):
    """START with one representative per base parameter adjusted so that it reproduces ``base``.

    Returns ``(named, representatives)``: the adjusted parameter set and ``{base name: named
    parameter adjusted for it}``. L = b g / a2 follows from the base parameters alone. Raises
    :class:`CalibrationError` (with ``check``) when no choice of :data:`CHOICES` keeps every length
    and inertia non-negative (START's rotor inertias or gears are then too far from the rig's).
    """
    last = None
    for choice in CHOICES:
        n, reps = _adjust(start, base, choice)
        bad = [key for key in ("m1", "l1", "m2", "l2", "L", "J_rotor2", "J2S", "J1S")
               if not (np.isfinite(n[key]) and n[key] >= 0)]
        if not bad or not check:
            return n, reps
        last = (bad[0], n[bad[0]])
    raise CalibrationError(
        f"the fitted base parameters need {last[0]} = {last[1]:.4g} whichever of masses or lengths is "
        f"adjusted: START's rotor inertias, gears or masses are too far from this rig's")


def _link(s, q, m, l, J, rep):
    """(m, l, J_S) of one link reproducing its two base terms s = m l [kg m] and q = J_S + m l^2
    [kg m^2]; ``rep`` says which named parameter carries s: "l" (keep m), "m" (keep l) or "J" (keep
    J_S, so l = (q - J_S)/s); J_S then takes up the rest of q."""
    if rep == "l":
        l = s / m
    elif rep == "m":
        m = s / l
    else:
        l = (q - J) / s
        m = s / l
    return m, l, q - m * l ** 2


def _adjust(start, base, choice):
    n = dict(start)
    rep2, rep1 = choice
    jr1, g1, g2 = float(n["J_rotor1"]), float(n["gear1"]), float(n["gear2"])
    reps = {}
    if not m12c_structural_zero(n):
        n["J_rotor2"] = base["M12c"] / (g2 * (1.0 - g2))
        reps["M12c"] = "J_rotor2"
    jr2 = float(n["J_rotor2"])
    s2 = base["a2"] / G                                  # m2 l2
    q2 = base["M22"] - jr2 * g2 ** 2                     # J2S + m2 l2^2
    n["m2"], n["l2"], n["J2S"] = _link(s2, q2, n["m2"], n["l2"], n["J2S"], rep2[0])
    n["L"] = base["b"] * G / base["a2"]
    s1 = base["a1"] / G - n["m2"] * n["L"]              # m1 l1
    q1 = base["M11"] - n["m2"] * n["L"] ** 2 - jr1 * g1 ** 2 - jr2 * (1 - g2) ** 2   # J1S + m1 l1^2
    n["m1"], n["l1"], n["J1S"] = _link(s1, q1, n["m1"], n["l1"], n["J1S"], rep1[0])
    reps.update({"a2": "m2" if rep2 == "m2" else "l2", "b": "L", "a1": "m1" if rep1 == "m1" else "l1",
                 "M22": "m2" if rep2 == "J2S" else "J2S", "M11": "m1" if rep1 == "J1S" else "J1S"})
    if n.get("input", "voltage") != "torque":
        n["c_a"] = base["k"] / float(n["k_i"])
        reps["k"] = "c_a"
    for key in ("r_phi_c", "r_phi_v", "r_psi_c", "r_psi_v", "offset_phi", "offset_delta"):
        n[key] = base[key]
        reps[key] = key
    return n, reps
