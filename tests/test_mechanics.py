"""The Euler-Lagrange model checked two independent ways.

1. The symbolic derivation of :mod:`pendcon_course.symbolic` (sympy, from the kinetic and potential
   energy alone, friction and motor torque as generalised forces by virtual work) against the numeric
   right-hand side :func:`pendcon_course.mechanics.rhs` (the paper's M, C, g) at random states; the
   compiled kernel against the numeric one.
2. Energy: with friction and input off, K + P is conserved along a tightly integrated trajectory.
"""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pendcon_course import mechanics as mech
from pendcon_course import _kernel
from pendcon_course.parameters import NOMINAL
from pendcon_course.plant import Plant
from pendcon_course.simulate import _pack_params
from pendcon_course.symbolic import derive, numeric_rhs


@pytest.mark.parametrize("config", mech.CONFIGURATIONS)
def test_numeric_rhs_matches_symbolic_lagrange(config):
    rng = np.random.default_rng(7)
    n = 2 * mech.n_dof(config)
    for _ in range(25):
        x = rng.uniform(-np.pi, np.pi, n)
        x[1::2] = rng.uniform(-5, 5, n // 2)          # rates [rad/s] (or m/s for z)
        if n == 6:
            x[4], x[5] = rng.uniform(-0.02, 0.02), rng.uniform(-0.5, 0.5)
        tau = rng.uniform(-0.5, 0.5)
        ref = numeric_rhs(x, tau, NOMINAL, config)
        got = mech.rhs(x, tau, NOMINAL, config)
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("config", mech.CONFIGURATIONS)
def test_compiled_kernel_rhs_matches_numpy(config):
    rng = np.random.default_rng(3)
    prm = _pack_params(Plant(config=config))
    n = 2 * mech.n_dof(config)
    out = np.zeros(n)
    for _ in range(25):
        x = rng.uniform(-3, 3, n)
        tau = rng.uniform(-0.5, 0.5)
        _kernel.mech_deriv(x, tau, prm, config == "spring", True, out)
        np.testing.assert_allclose(out, mech.rhs(x, tau, NOMINAL, config), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("config", mech.CONFIGURATIONS)
def test_energy_is_conserved_without_friction_and_input(config):
    x0 = mech.equilibrium_state("up-up", config)
    x0[0] += 0.4
    x0[2] -= 0.3
    x0[1] = 1.0
    if config == "spring":
        x0[4] = 0.01
    sol = solve_ivp(lambda t, x: mech.rhs(x, 0.0, NOMINAL, config, friction_on=False), (0, 3.0), x0,
                    method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    e = [mech.energy(sol.sol(t), NOMINAL, config) for t in np.linspace(0, 3, 61)]
    # the motion is violent (the links swing through), so the energy check is meaningful
    assert np.ptp(sol.y[0]) > 1.0
    scale = NOMINAL.a1 + NOMINAL.a2
    assert np.ptp(e) < 1e-8 * scale


def test_friction_dissipates_energy():
    x0 = mech.equilibrium_state("down-down")
    x0[0], x0[2] = 0.5, 0.8
    sol = solve_ivp(lambda t, x: mech.rhs(x, 0.0), (0, 2.0), x0, rtol=1e-9, atol=1e-11,
                    dense_output=True)
    e = np.array([mech.energy(sol.sol(t)) for t in np.linspace(0, 2, 41)])
    assert np.all(np.diff(e) <= 1e-9) and e[-1] < e[0] - 1e-3


def test_equilibria_are_at_rest():
    for name in mech.EQUILIBRIA:
        for config in mech.CONFIGURATIONS:
            x = mech.equilibrium_state(name, config)
            np.testing.assert_allclose(mech.rhs(x, 0.0, NOMINAL, config), 0.0, atol=1e-12)


def test_bad_configuration_and_equilibrium_names():
    with pytest.raises(ValueError, match="unknown configuration 'tripple'"):
        mech.n_dof("tripple")
    with pytest.raises(ValueError, match="unknown equilibrium 'upup'"):
        mech.equilibrium_state("upup")


def test_mass_matrix_read_off_the_derivation_is_the_papers():
    import sympy as sp
    d = derive("spring")
    M = d.mass_matrix()
    x = np.array([2.0, 0.3, 2.5, -0.1, 0.01, 0.2])
    psi, phi, z = d.q
    subs = {psi: x[2], phi: x[0], z: x[4]}
    from pendcon_course.symbolic import SYMBOLS as S
    p = NOMINAL
    subs.update({S["J1"]: p.J1("spring"), S["J2"]: p.J2, S["b"]: p.b, S["m0"]: p.m0, S["L0"]: p.L0})
    got = np.array(M.subs(subs).evalf(), dtype=float)
    want = mech.mass_matrix(np.array([x[2], x[0], x[4]]), p, "spring")
    np.testing.assert_allclose(got, want, rtol=1e-12)
    assert sp.simplify(M - M.T) == sp.zeros(3, 3)
