"""The analytic linearisation against central finite differences of the nonlinear model, and the
pole/zero structure of the paper's G_delta, G_phi against closed forms."""
import numpy as np
import pytest

from pendcon_course import mechanics as mech
from pendcon_course.linearize import linear_model, pole_zero_structure, up_up
from pendcon_course.parameters import NOMINAL


def _fd_jacobian(config, eq, viscous, eps=1e-6):
    p = NOMINAL if viscous else NOMINAL.with_(r_phi_v=0.0, r_psi_v=0.0)
    p = p.with_(r_phi_c=0.0, r_psi_c=0.0)
    x0 = mech.equilibrium_state(eq, config)
    n = x0.size
    A = np.zeros((n, n))
    for j in range(n):
        dx = np.zeros(n)
        dx[j] = eps
        A[:, j] = (mech.rhs(x0 + dx, 0.0, p, config) - mech.rhs(x0 - dx, 0.0, p, config)) / (2 * eps)
    B = (mech.rhs(x0, eps, p, config) - mech.rhs(x0, -eps, p, config)) / (2 * eps) * p.k
    return A, B


@pytest.mark.parametrize("config", mech.CONFIGURATIONS)
@pytest.mark.parametrize("eq", list(mech.EQUILIBRIA))
@pytest.mark.parametrize("viscous", [False, True])
def test_linearisation_matches_finite_differences(config, eq, viscous):
    g = linear_model(eq, NOMINAL, config, viscous=viscous)
    A, B = _fd_jacobian(config, eq, viscous)
    np.testing.assert_allclose(g.A, A, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(g.B.ravel(), B, rtol=1e-6, atol=1e-8)


def test_signal_names_and_outputs():
    g = up_up()
    assert g.input_labels == ["u"] and g.output_labels == ["delta", "phi"]
    assert g.state_labels == ["phi", "phi_dot", "psi", "psi_dot"]
    # delta = psi - phi, phi = phi
    np.testing.assert_array_equal(g.C, [[-1, 0, 1, 0], [1, 0, 0, 0]])


def test_pole_zero_structure_closed_form():
    """Frictionless up-up: det(M s^2 + K) = 0 gives s^2 in closed form; zeros from the cofactors."""
    p = NOMINAL
    J1, J2, b, a1, a2 = p.J1(), p.J2, p.b, p.a1, p.a2
    # M s^2 + K with K = diag(-a2, -a1) at up-up (q = psi, phi); det is a quadratic in s^2
    c2, c1, c0 = J1 * J2 - b * b, -(a1 * J2 + a2 * J1), a1 * a2
    roots = np.sort(np.roots([c2, c1, c0]).real)
    w1, w2 = np.sqrt(roots)
    pz = pole_zero_structure()
    assert pz.omega_1 == pytest.approx(w1, rel=1e-9)
    assert pz.omega_2 == pytest.approx(w2, rel=1e-9)
    # G_phi = k (J2 s^2 - a2) / det  -> omega_z2 = sqrt(a2 / J2)
    assert pz.omega_z2 == pytest.approx(np.sqrt(a2 / J2), rel=1e-9)
    # G_delta = G_psi - G_phi, G_psi = -k b s^2 / det  -> zeros at sqrt(a2 / (J2 + b))
    assert pz.omega_z1 == pytest.approx(np.sqrt(a2 / (J2 + b)), rel=1e-9)


def test_paper_qualitative_pole_zero_facts():
    """Sect. II: two real unstable poles, non-minimum phase, omega_z1 close to omega_1."""
    pz = pole_zero_structure()
    poles = up_up().poles()
    assert np.sum(poles.real > 1e-9) == 2 and np.allclose(poles.imag, 0)
    assert 0.7 < pz.omega_z1 / pz.omega_1 < 1.0
    assert pz.omega_1 < pz.omega_z2 < pz.omega_2


def test_spring_adds_an_oscillatory_pair():
    poles = up_up(config="spring").poles()
    osc = poles[np.abs(poles.imag) > 1e-6]
    assert osc.size == 2 and np.allclose(osc.real, 0, atol=1e-9)


@pytest.mark.parametrize("config", mech.CONFIGURATIONS)
@pytest.mark.parametrize("input_", ["voltage", "torque"])
def test_linearisation_with_rotors_matches_finite_differences_of_the_sympy_model(config, input_):
    """Random rigs with geared rotors (and torque-input rigs: B is per N m) at every equilibrium,
    against central differences of the sympy-derived right-hand side (not the compiled one)."""
    from pendcon_course.symbolic import numeric_rhs
    from tests.model_draws import random_rig
    rng = np.random.default_rng(17)
    for _ in range(2):
        p = random_rig(rng, input=input_)
        for eq in mech.EQUILIBRIA:
            g = linear_model(eq, p, config, viscous=True)
            pc = p.with_(r_phi_c=0.0, r_psi_c=0.0)
            x0 = mech.equilibrium_state(eq, config)
            n, eps = x0.size, 1e-6
            A = np.column_stack([(numeric_rhs(x0 + eps * e, 0.0, pc, config)
                                  - numeric_rhs(x0 - eps * e, 0.0, pc, config)) / (2 * eps)
                                 for e in np.eye(n)])
            B = (numeric_rhs(x0, eps, pc, config) - numeric_rhs(x0, -eps, pc, config)) / (2 * eps) * p.k
            np.testing.assert_allclose(g.A, A, rtol=1e-6, atol=1e-6)
            np.testing.assert_allclose(g.B.ravel(), B, rtol=1e-6, atol=1e-8)
    assert p.k == (1.0 if input_ == "torque" else p.c_a * p.k_i)


def test_rotors_slow_the_unstable_poles_as_the_closed_form_says():
    """At up-up, frictionless: det(M s^2 + K) = 0 with the rotor terms in M (closed form as above)."""
    p = NOMINAL.with_(J_rotor1=2e-6, gear1=30.0, J_rotor2=1e-6, gear2=-20.0)
    r11, r12, r22 = p.rotor_inertias
    m11, m22, m12 = p.J1() + r11, p.J2 + r22, p.b + r12
    c2, c1, c0 = m11 * m22 - m12 ** 2, -(p.a1 * m22 + p.a2 * m11), p.a1 * p.a2
    w = np.sqrt(np.sort(np.roots([c2, c1, c0]).real))
    pz = pole_zero_structure(p)
    assert (pz.omega_1, pz.omega_2) == pytest.approx(tuple(w), rel=1e-9)
    assert pz.omega_1 < pole_zero_structure().omega_1
