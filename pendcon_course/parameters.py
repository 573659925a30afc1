"""Every physical parameter of the course's pendulum, in one typed place.

The paper (the course's summary of it: ``docs/paper.md``) gives the structure of the model and a few numbers (the PWM time
constant, the identified high-frequency dynamics, the all-pass time constant, the 6 V disturbance) but
no masses or lengths. The mechanical values below are a plausible lab-scale set (links of a few tenths
of a metre, masses of a few hundred grams, an encoder of 8192 counts per revolution, an amplifier that
saturates at 10 V) *calibrated* so that the paper's qualitative facts hold on this model; see
``docs/calibration.md`` and ``tests/test_calibration.py``, which checks each fact:

* two real unstable poles +-omega_1, +-omega_2 at up-up, with omega_z1 close to omega_1;
* pole placement with lambda = 1, gamma = 0.05 is stable on the nominal model and unstable once the
  identified high-frequency dynamics (IdHFDyn) are added; lambda = 0.5 is stable with them;
* the 6 V input disturbance is large compared with the 10 V limit.

Each field carries ``metadata={"unit": ..., "source": ...}``; :func:`describe` prints them.
All values are SI.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace, asdict

__all__ = ["PlantParameters", "NOMINAL", "COURSE", "FORMER_COURSE", "STRONG_MOTOR", "STRONG_MOTOR_C_A", "SHORT_LINK_CANDIDATE",
           "describe", "G", "INPUTS"]

INPUTS = ("voltage", "torque")
"""What the input ``u`` of a rig is: the PWM amplifier's input voltage [V] (the course's rig) or the
torque about D1 [N m] itself (a torque-commanded rig: no amplifier, no PWM lag, torque gain 1)."""

G = 9.81
"""Gravitational acceleration [m/s^2] (standard value rounded as in most lab courses)."""


def _p(default, unit: str, source: str):
    return field(default=default, metadata={"unit": unit, "source": source})


@dataclass(frozen=True)
class PlantParameters:
    """Physical parameters of the double pendulum, the bar with the spring and the actuator.

    Names follow Fig. 2.1 of the paper. Geometry: D1 is the motor axis, D2 the free joint at
    distance ``L`` from D1; S1, S2 are the centres of gravity at ``l1`` (from D1) and ``l2`` (from D2).
    What real rigs add (geared rotors at D1 and D2, encoder zero offsets, a torque-commanded input)
    defaults to values that change nothing on the course's rig; ``docs/model.md`` has the equations.
    """

    # --- pendulum 1 (T-shaped lower link, driven at D1) ---
    m1: float = _p(0.53371, "kg", "Sect. III search (search_sect3 --seed 1, draw 3; docs/designs.md); T-link with the D2 bearing and encoder (the former course rig: 0.60)")
    l1: float = _p(0.083689, "m", "Sect. III search (search_sect3 --seed 1, draw 3; docs/designs.md); D1 to S1 (former: 0.10)")
    J1S: float = _p(0.0076779, "kg m^2", "Sect. III search (search_sect3 --seed 1, draw 3; docs/designs.md); T-link inertia about S1 (former: 0.0060)")
    L: float = _p(0.25212, "m", "Sect. III search (search_sect3 --seed 1, draw 3; docs/designs.md); D1 to D2 (former: 0.25)")
    # --- pendulum 2 (upper link, free joint D2) ---
    m2: float = _p(0.12262, "kg", "Sect. III search (search_sect3 --seed 1, draw 3; docs/designs.md); upper rod (former: 0.15)")
    l2: float = _p(0.19205, "m", "Sect. III search (search_sect3 --seed 1, draw 3; docs/designs.md); D2 to S2 (former: 0.18)")
    J2S: float = _p(0.0018731, "kg m^2", "Sect. III search (search_sect3 --seed 1, draw 3; docs/designs.md); upper rod about S2 (former: 0.00162, a thin 0.36 m rod)")
    # --- friction (paper Sect. II: viscous plus Coulomb at both joints) ---
    r_phi_c: float = _p(0.010611, "N m", "Sect. III search (search_sect3 --seed 1, draw 3; docs/designs.md); Coulomb friction of the motor and D1 bearing (former: 0.010)")
    r_phi_v: float = _p(0.0020, "N m s/rad", "chosen: viscous friction and back-emf damping at D1")
    r_psi_c: float = _p(0.0010, "N m", "chosen: Coulomb friction of the D2 ball bearing")
    r_psi_v: float = _p(0.00010, "N m s/rad", "chosen: viscous friction at D2")
    # --- actuator (paper Sect. II: M_a = c_a k_i u = k u) ---
    c_a: float = _p(0.12448, "N m/A", "Sect. III search (search_sect3 --seed 1, draw 3; docs/designs.md); motor torque constant (former: 0.10)")
    k_i: float = _p(0.50, "A/V", "chosen: transconductance of the PWM current amplifier")
    u_max: float | None = _p(10.0, "V", "chosen: amplifier input limit, so the 6 V disturbance leaves 4 V "
                                        "(None or inf: no limit; N m on a torque-input rig)")
    T_pwm: float = _p(0.00035, "s", "paper Sect. II: the PWM amplifier is close to a PT1 with 0.35 ms")
    input: str = _p("voltage", "-", "the course's rig: u is the PWM amplifier input [V]; 'torque': "
                                    "u is the torque at D1 [N m] (no amplifier, no PWM lag, gain 1)")
    # --- motor rotors behind gears (a real rig's geared motors; the course's rig has none) ---
    J_rotor1: float = _p(0.0, "kg m^2", "course rig: none (direct drive); rotor of a motor at D1 on "
                                        "the base, turning at gear1 * phi_dot")
    gear1: float = _p(1.0, "-", "course rig: 1; signed gear ratio (rotor speed / phi_dot) at D1")
    J_rotor2: float = _p(0.0, "kg m^2", "course rig: none; rotor of a motor at D2 carried by link 1 "
                                        "(powered or not; its mass belongs to link 1), turning at "
                                        "phi_dot + gear2 * delta_dot")
    gear2: float = _p(1.0, "-", "course rig: 1; signed gear ratio of the D2 motor (rotor speed "
                                "relative to link 1 / delta_dot)")
    # --- sensors ---
    encoder_resolution: float = _p(
        7.669903939428206e-4, "rad", "2 pi / 8192: 2048-line quadrature encoders on both joints")
    offset_phi: float = _p(0.0, "rad", "course rig: 0; encoder zero offset of phi: "
                                       "measured = true + offset")
    offset_delta: float = _p(0.0, "rad", "course rig: 0; encoder zero offset of delta: "
                                         "measured = true + offset")
    # --- how well the rig's model is known (the diagnosis judges against it) ---
    model_error: float = _p(0.02, "-", "course rig: the course's model leaves 1.5 % (phi) and 2.1 % "
                                       "(delta) of the response on data/step_long.csv beyond the encoder "
                                       "noise (the reference rig's documented deviations), rounded to 2 %; "
                                       "calibrate writes what its fit leaves (held-out segments, and its "
                                       "parameters' spread on a 3 s step); the diagnosis's tolerance")
    # --- horizontal bar and spring (paper Sect. II and V) ---
    L0: float = _p(0.15, "m", "chosen: half length of the horizontal bar (2 L0 = 0.30 m)")
    m0: float = _p(0.110, "kg", "chosen by the Sect. V search (oscillatory/spring_search.py, docs/designs.md): "
                                "each of the two masses on the bar; heavy enough that the spring released "
                                "from z_max moves phi by more than 0.2 x pole placement's friction cycle "
                                "(the paper: pole placement misses criterion 3)")
    J_bar: float = _p(0.00030, "kg m^2", "chosen: the bar itself (40 g, 0.30 m) about D1; added to J1S")
    c: float = _p(33.0, "N/m", "chosen by the Sect. V search: spring constant; sqrt(c/m0) = 17.3 rad/s "
                               "(2.8 Hz), inside the H2 loop's band (its spring mode grows, Fig. 5.2) and "
                               "above pole placement's (<= 6 rad/s)")
    z_max: float = _p(0.050, "m", "chosen by the Sect. V search: end stops of the spring deflection "
                                  "(+-5 cm: the 'maximum amplitude' of criterion 3)")
    # --- the paper's identified high-frequency dynamics, eq. (2.3) ---
    omega_I: float = _p(2600.0, "rad/s", "paper eq. (2.3): IdHFDyn resonance")
    k_I: float = _p(190.0, "-", "paper eq. (2.3): IdHFDyn high-frequency gain is 1 + k_I")
    d_I: float = _p(0.04, "-", "paper eq. (2.3): IdHFDyn damping")
    # --- the deliberate uncertainty and the disturbance (Sect. III-IV) ---
    T_A: float = _p(0.004, "s", "paper Sect. IV: time constant of the all-pass before the amplifier")
    d_step: float = _p(6.0, "V", "paper Sect. III: constant additive input disturbance")

    def __post_init__(self):
        if self.input not in INPUTS:
            raise ValueError(f"unknown input {self.input!r}: use one of {', '.join(INPUTS)}")

    # ----- derived quantities (paper Sect. II) -----
    @property
    def k(self) -> float:
        """Torque per unit input: k = c_a k_i [N m/V]; 1 on a torque-input rig (u is the torque)."""
        return 1.0 if self.input == "torque" else self.c_a * self.k_i

    @property
    def u_limit(self) -> float:
        """The input limit as a number: ``u_max``, or inf when there is none [V or N m]."""
        return math.inf if self.u_max is None else float(self.u_max)

    @property
    def rotor_inertias(self) -> tuple[float, float, float]:
        """(M11, M12, M22) the rotors add to M(q) over (phi, psi) [kg m^2].

        The D1 rotor turns at ``gear1 phi_dot``, the D2 rotor at ``phi_dot + gear2 delta_dot =
        (1 - gear2) phi_dot + gear2 psi_dot``; their kinetic energies
        1/2 J_rotor1 (gear1 phi_dot)^2 + 1/2 J_rotor2 ((1 - gear2) phi_dot + gear2 psi_dot)^2 give
        M11 += J_rotor1 gear1^2 + J_rotor2 (1 - gear2)^2, M12 += J_rotor2 gear2 (1 - gear2),
        M22 += J_rotor2 gear2^2.
        """
        g1, g2 = self.gear1, self.gear2
        return (self.J_rotor1 * g1 * g1 + self.J_rotor2 * (1.0 - g2) ** 2,
                self.J_rotor2 * g2 * (1.0 - g2), self.J_rotor2 * g2 * g2)

    def J1(self, config: str = "double") -> float:
        """J1 = J1S + m1 l1^2 + m2 L^2 (+ 2 m0 L0^2 and the bar with the bar fitted) [kg m^2].

        The links alone: the rotor terms are :attr:`rotor_inertias`."""
        j = self.J1S + self.m1 * self.l1 ** 2 + self.m2 * self.L ** 2
        if config in ("bar", "spring"):
            j += 2.0 * self.m0 * self.L0 ** 2 + self.J_bar
        return j

    @property
    def J2(self) -> float:
        """J2 = J2S + m2 l2^2 [kg m^2] (inertia of pendulum 2 about D2)."""
        return self.J2S + self.m2 * self.l2 ** 2

    @property
    def a1(self) -> float:
        """(m1 l1 + m2 L) g [N m]: gravity torque amplitude on phi."""
        return (self.m1 * self.l1 + self.m2 * self.L) * G

    @property
    def a2(self) -> float:
        """m2 l2 g [N m]: gravity torque amplitude on psi."""
        return self.m2 * self.l2 * G

    @property
    def b(self) -> float:
        """m2 l2 L [kg m^2]: the coupling term of M(q)."""
        return self.m2 * self.l2 * self.L

    def with_(self, **changes) -> "PlantParameters":
        """A copy with some parameters changed (unknown names raise a clear TypeError)."""
        return replace(self, **changes)

    def as_dict(self) -> dict:
        """All parameters as a plain dict (SI)."""
        return asdict(self)


COURSE = PlantParameters()
"""The course's own parameter set: the reference rig that synthesized ``data/`` (profile ``course``)."""


def describe(p: PlantParameters | None = None) -> str:
    """A table of every parameter: name, value, unit, source (default: the active rig's, :data:`NOMINAL`)."""
    p = NOMINAL if p is None else p
    def value(v):
        return f"{v:<12.6g}" if isinstance(v, (int, float)) else f"{str(v):<12s}"

    rows = [f"{f.name:20s} {value(getattr(p, f.name))} {f.metadata['unit']:10s} {f.metadata['source']}"
            for f in fields(p)]
    return "\n".join(rows)


# The bundled rig profiles (pendcon_course/rigs/*.toml) are the one source of the variants; the active
# profile (--rig FILE / $PENDCON_RIG, else the course's) is NOMINAL. Imported here, after COURSE exists,
# because a profile is "the course's parameters with some changed".
from .rigs.profile import _active_parameters, _bundled_parameters  # noqa: E402

FORMER_COURSE = _bundled_parameters("former_course")
"""The course's rig until 2026-12-16 (profile ``former_course``): m1 0.60 kg, l1 0.10 m, J1S 0.0060 kg m^2,
L 0.25 m, m2 0.15 kg, l2 0.18 m, J2S 0.00162 kg m^2, r_phi_c 0.010 N m, c_a 0.10 N m/A, the rest as
:data:`COURSE`. The Sect. III search started from it and found :data:`COURSE`; 20 of the paper's 23
claims hold on it (its LQ falls under 6 V only with r = 1e-1, where the H2 of the same r is not back
within 10 s: III.6 fails), 21 on COURSE (docs/designs.md)."""

STRONG_MOTOR = _bundled_parameters("strong_motor")
"""The strong-motor variant (profile ``strong_motor``): :data:`COURSE` with c_a = :data:`STRONG_MOTOR_C_A`.

Chosen, not measured: the paper gives no motor constant. It is the smallest value on a 0.05 N m/A
grid (scan of 2026-12-16, docs/designs.md) at which the paper's sentence "the LQ controller stabilizes
the pendulum but cannot reject 6 V, it falls; H2 rejects it, slowly" holds for every large-r LQ tried
with the *former* LQ differentiators (r = 1e-2, 1e-1 m^2/V^2 x q_e 0.2, 0.5, 1, gamma = 0.1; at 0.20 five
of the six survive): 6 V then is k d = 0.75 N m, about the gravity torque amplitude a1 = 0.74 N m of
link 1. On this variant the Fig. 3.1 phenomenon is lost (none of the 28 linearly unstable settings of
the scan stays up with u at its limits; 3 do at c_a = 0.15, 5 on the course's 0.12448)."""

STRONG_MOTOR_C_A = STRONG_MOTOR.c_a
"""Torque constant [N m/A] of the strong-motor variant (2.0 x the course's 0.12448)."""

SHORT_LINK_CANDIDATE = _bundled_parameters("short_link")
"""A mechanical calibration on which all five Sect. III facts hold at once (profile ``short_link``; found by
a random search of 1,400 parameter sets, docs/designs.md; checked by ``tests/test_designs_sect3.py``): a
shorter lower link (L = 0.125 m) and a slower upper mode (omega_2 = 7.3 rad/s), the former course rig's motor. Its H2
does not come back within 0.05 rad in 10 s after 6 V. Units as in :class:`PlantParameters`."""

NOMINAL = _active_parameters()
"""The ACTIVE rig's parameter set: the profile named by ``--rig FILE`` or ``$PENDCON_RIG`` when the package
was imported, else :data:`COURSE`. Every default in the package is this set."""
