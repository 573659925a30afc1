"""The Euler-Lagrange model checked independently of its one implementation
(:mod:`pendcon_course.equations`, shared by the kernel and :func:`pendcon_course.mechanics.rhs`).

1. The symbolic derivation of :mod:`pendcon_course.symbolic` (sympy, from the kinetic and potential
   energy alone, rotors included; motor torque, D2 torque u2 and friction as generalised forces by
   virtual work) against the numeric right-hand side at random states, for the course's rig and for
   randomly drawn rigs (masses and lengths +-30 %, geared rotors with signed gear ratios).
2. Energy: with friction and inputs off, T + P is conserved along a tightly integrated trajectory; with
   them on, dE/dt equals the power of the generalised forces, with E written down here from the
   brief's formula (not from the model's mass matrix).
3. Physical identities of the rotor terms (a rotor locked to a link is that link's inertia).
"""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pendcon_course import mechanics as mech
from pendcon_course.parameters import G, NOMINAL
from pendcon_course.symbolic import derive, numeric_rhs
from tests.model_draws import random_rig


def _random_state(rng, n):
    x = rng.uniform(-np.pi, np.pi, n)
    x[1::2] = rng.uniform(-5, 5, n // 2)          # rates [rad/s] (or m/s for z)
    if n == 6:
        x[4], x[5] = rng.uniform(-0.02, 0.02), rng.uniform(-0.5, 0.5)
    return x


@pytest.mark.parametrize("config", mech.CONFIGURATIONS)
def test_numeric_rhs_matches_symbolic_lagrange(config):
    rng = np.random.default_rng(7)
    n = 2 * mech.n_dof(config)
    for _ in range(25):
        x = _random_state(rng, n)
        tau = rng.uniform(-0.5, 0.5)
        ref = numeric_rhs(x, tau, NOMINAL, config)
        got = mech.rhs(x, tau, NOMINAL, config)
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("config", mech.CONFIGURATIONS)
def test_rotors_u2_and_friction_match_symbolic_lagrange_on_random_rigs(config):
    rng = np.random.default_rng(11)
    n = 2 * mech.n_dof(config)
    for k in range(40):
        p = random_rig(rng, input="torque" if k % 2 else "voltage")
        x = _random_state(rng, n)
        tau, u2 = rng.uniform(-0.5, 0.5), rng.uniform(-0.2, 0.2)
        fr = bool(k % 3)
        ref = numeric_rhs(x, tau, p, config, u2=u2, friction_on=fr)
        got = mech.rhs(x, tau, p, config, friction_on=fr, u2=u2)
        scale = np.max(np.abs(ref))
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-11 * scale)


def _energy_by_hand(x, p, config):
    """T + P from the formula: links, spring mass, rotors; written here independently of the model."""
    phi, phid, psi, psid = x[:4]
    dd = psid - phid
    T = (0.5 * p.J1(config) * phid ** 2 + 0.5 * p.J2 * psid ** 2
         + p.m2 * p.l2 * p.L * np.cos(psi - phi) * phid * psid
         + 0.5 * p.J_rotor1 * (p.gear1 * phid) ** 2 + 0.5 * p.J_rotor2 * (phid + p.gear2 * dd) ** 2)
    P = -(p.m1 * p.l1 + p.m2 * p.L) * G * np.cos(phi) - p.m2 * p.l2 * G * np.cos(psi)
    if config == "spring":
        z, zd = x[4], x[5]
        T += 0.5 * p.m0 * zd ** 2 - p.m0 * p.L0 * np.cos(phi) * phid * zd
        P += 0.5 * p.c * z ** 2
    return T + P


@pytest.mark.parametrize("config", mech.CONFIGURATIONS)
def test_energy_rate_is_the_power_of_the_generalised_forces(config):
    """dE/dt = grad E . f(x) = tau phi' + u2 delta' - f1 phi' - f2 delta' on random rigs and states."""
    from pendcon_course.equations import V_EPS
    rng = np.random.default_rng(5)
    n = 2 * mech.n_dof(config)
    for _ in range(20):
        p = random_rig(rng)
        x = _random_state(rng, n)
        tau, u2 = rng.uniform(-0.5, 0.5), rng.uniform(-0.2, 0.2)
        f = mech.rhs(x, tau, p, config, u2=u2)
        eps = 1e-6
        grad = np.array([(_energy_by_hand(x + eps * e, p, config) - _energy_by_hand(x - eps * e, p, config))
                         / (2 * eps) for e in np.eye(n)])
        dd = x[3] - x[1]
        f1 = p.r_phi_c * np.tanh(x[1] / V_EPS) + p.r_phi_v * x[1]
        f2 = p.r_psi_c * np.tanh(dd / V_EPS) + p.r_psi_v * dd
        power = tau * x[1] + u2 * dd - f1 * x[1] - f2 * dd
        # central differences of E: error ~ eps^2 E''' ~ 1e-12 relative; the terms of grad . f are O(10 W)
        scale = np.sum(np.abs(grad * f))
        assert grad @ f == pytest.approx(power, abs=1e-7 * scale)
        assert mech.energy(x, p, config) == pytest.approx(_energy_by_hand(x, p, config), rel=1e-12, abs=1e-12)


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


def test_energy_with_rotors_is_conserved_on_random_rigs():
    rng = np.random.default_rng(9)
    for _ in range(3):
        p = random_rig(rng)
        x0 = np.array([np.pi + 0.4, 1.0, np.pi - 0.3, -2.0])
        sol = solve_ivp(lambda t, x: mech.rhs(x, 0.0, p, friction_on=False), (0, 2.0), x0,
                        method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
        e = [_energy_by_hand(sol.sol(t), p, "double") for t in np.linspace(0, 2, 41)]
        assert np.ptp(sol.y[0]) > 0.5
        assert np.ptp(e) < 1e-8 * (p.a1 + p.a2)


def test_friction_dissipates_energy():
    x0 = mech.equilibrium_state("down-down")
    x0[0], x0[2] = 0.5, 0.8
    sol = solve_ivp(lambda t, x: mech.rhs(x, 0.0), (0, 2.0), x0, rtol=1e-9, atol=1e-11,
                    dense_output=True)
    e = np.array([mech.energy(sol.sol(t)) for t in np.linspace(0, 2, 41)])
    assert np.all(np.diff(e) <= 1e-9) and e[-1] < e[0] - 1e-3


def test_rotor_locked_to_a_link_is_that_links_inertia():
    """gear2 = 1: the D2 rotor turns with link 2 (adds to J2S); gear2 = 0: with link 1 (adds to J1S);
    the D1 rotor's J_rotor1 gear1^2 adds to J1S whatever the sign of gear1."""
    rng = np.random.default_rng(2)
    jr = 4e-4
    for _ in range(10):
        x = _random_state(rng, 4)
        tau, u2 = rng.uniform(-0.5, 0.5), rng.uniform(-0.2, 0.2)
        for rotor, plain in [(dict(J_rotor2=jr, gear2=1.0), dict(J2S=NOMINAL.J2S + jr)),
                             (dict(J_rotor2=jr, gear2=0.0), dict(J1S=NOMINAL.J1S + jr)),
                             (dict(J_rotor1=jr / 49, gear1=-7.0), dict(J1S=NOMINAL.J1S + jr))]:
            np.testing.assert_allclose(mech.rhs(x, tau, NOMINAL.with_(**rotor), u2=u2),
                                       mech.rhs(x, tau, NOMINAL.with_(**plain), u2=u2), rtol=1e-12,
                                       atol=1e-12)


def test_u2_acts_between_the_links():
    """u2 alone, at rest in down-down (no gravity torque, no Coriolis, no friction): M q'' = (u2, -u2)
    over (psi, phi); it opens delta and, by reaction, turns link 1 the other way."""
    x = mech.equilibrium_state("down-down")
    u2 = 0.05
    f = mech.rhs(x, 0.0, NOMINAL, u2=u2)
    m = mech.mass_matrix(np.array([x[2], x[0], 0.0]))[:2, :2]   # over (psi, phi)
    np.testing.assert_allclose(m @ [f[3], f[1]], [u2, -u2], rtol=1e-12)
    assert f[3] - f[1] > 0 > f[1]


def test_equilibria_are_at_rest():
    for name in mech.EQUILIBRIA:
        for config in mech.CONFIGURATIONS:
            x = mech.equilibrium_state(name, config)
            np.testing.assert_allclose(mech.rhs(x, 0.0, NOMINAL, config), 0.0, atol=1e-12)
            np.testing.assert_allclose(mech.rhs(x, 0.0, random_rig(np.random.default_rng(1)), config),
                                       0.0, atol=1e-12)


def test_new_parameters_are_neutral_on_the_course_rig():
    p = NOMINAL
    assert (p.J_rotor1, p.J_rotor2, p.offset_phi, p.offset_delta, p.input) == (0.0, 0.0, 0.0, 0.0,
                                                                               "voltage")
    assert p.rotor_inertias == (0.0, 0.0, 0.0) and p.k == pytest.approx(p.c_a * p.k_i)
    assert p.with_(input="torque").k == 1.0
    with pytest.raises(ValueError, match="unknown input 'current'"):
        p.with_(input="current")


def test_bad_configuration_and_equilibrium_names():
    with pytest.raises(ValueError, match="unknown configuration 'tripple'"):
        mech.n_dof("tripple")
    with pytest.raises(ValueError, match="unknown equilibrium 'upup'"):
        mech.equilibrium_state("upup")
    with pytest.raises(ValueError, match="state must be 4 numbers"):
        mech.rhs(np.zeros(6), 0.0)


def test_mass_matrix_read_off_the_derivation_is_the_papers():
    import sympy as sp
    d = derive("spring")
    M = d.mass_matrix()
    x = np.array([2.0, 0.3, 2.5, -0.1, 0.01, 0.2])
    psi, phi, z = d.q
    from pendcon_course.symbolic import SYMBOLS as S
    for p in (NOMINAL, random_rig(np.random.default_rng(4))):
        subs = {psi: x[2], phi: x[0], z: x[4]}
        subs.update({S["J1"]: p.J1("spring"), S["J2"]: p.J2, S["b"]: p.b, S["m0"]: p.m0, S["L0"]: p.L0,
                     S["J_rotor1"]: p.J_rotor1, S["gear1"]: p.gear1, S["J_rotor2"]: p.J_rotor2,
                     S["gear2"]: p.gear2})
        got = np.array(M.subs(subs).evalf(), dtype=float)
        want = mech.mass_matrix(np.array([x[2], x[0], x[4]]), p, "spring")
        np.testing.assert_allclose(got, want, rtol=1e-12)
    assert sp.simplify(M - M.T) == sp.zeros(3, 3)
