"""Randomly drawn rigs for the model tests: not the course's rig.

Masses, lengths and link inertias +-30 % around the course's values, friction x0.3-3 on both joints,
geared rotors at D1 and D2 with signed gear ratios (their reflected inertias J_rotor gear^2 up to half
the link inertia), a few counts of encoder offset. Seeded by the caller.
"""
import numpy as np

from pendcon_course.parameters import NOMINAL, PlantParameters


def random_rig(rng: np.random.Generator, base: PlantParameters = NOMINAL, rotors: bool = True,
               input: str = "voltage") -> PlantParameters:
    """One random rig (SI)."""
    def s30(v):
        return v * rng.uniform(0.7, 1.3)

    def f3(v):
        return v * np.exp(rng.uniform(np.log(0.3), np.log(3.0)))

    p = base.with_(m1=s30(base.m1), l1=s30(base.l1), J1S=s30(base.J1S), L=s30(base.L), m2=s30(base.m2),
                   l2=s30(base.l2), J2S=s30(base.J2S), r_phi_c=f3(base.r_phi_c),
                   r_phi_v=f3(base.r_phi_v), r_psi_c=f3(base.r_psi_c), r_psi_v=f3(base.r_psi_v),
                   offset_phi=rng.integers(-5, 6) * base.encoder_resolution,
                   offset_delta=rng.integers(-5, 6) * base.encoder_resolution, input=input)
    if rotors:
        g1 = rng.choice([-1, 1]) * rng.uniform(1.0, 60.0)
        g2 = rng.choice([-1, 1]) * rng.uniform(1.0, 60.0)
        p = p.with_(gear1=g1, gear2=g2, J_rotor1=rng.uniform(0.02, 0.5) * p.J1() / g1 ** 2,
                    J_rotor2=rng.uniform(0.02, 0.5) * p.J2 / g2 ** 2)
    return p
