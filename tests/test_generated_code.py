"""The committed generated code matches a fresh symbolic derivation."""
import numpy as np
import pytest
import sympy as sp

from floatdamp.mechanics import codegen
from floatdamp.mechanics.derive import derive
from floatdamp.dynamics.model import generated


@pytest.mark.parametrize("config", codegen.CONFIGS)
def test_generated_functions_equal_fresh_derivation(config):
    d = derive(config)
    mod = generated(config)
    rng = np.random.default_rng(1)
    f_M = sp.lambdify([d.q, d.params], d.M, "numpy")
    f_f = sp.lambdify([d.q, d.qd, d.params], d.f, "numpy")
    f_lin = sp.lambdify([d.params], [d.M0, d.C0, d.K0], "numpy")
    f_E = sp.lambdify([d.q, d.qd, d.params], [d.T, d.U], "numpy")
    for _ in range(5):
        p = rng.uniform(0.5, 2.0, len(d.params)) * np.array(
            [1.4e7, 1.1e10, 1.5e6, 2e5, 14.4, 21.9, 13.0, 6.5, 3e4, 2e4, 2e5, 1e5, -0.5])
        q = rng.normal(0, 0.3, d.n)
        qd = rng.normal(0, 0.3, d.n)
        np.testing.assert_allclose(mod.mass_matrix(q, p), np.array(f_M(q, p), float),
                                   rtol=1e-12, atol=1e-6)
        np.testing.assert_allclose(mod.forces(q, qd, p), np.array(f_f(q, qd, p), float).ravel(),
                                   rtol=1e-11, atol=1e-6)
        for got, ref in zip(mod.linear_matrices(p), f_lin(p)):
            np.testing.assert_allclose(got, np.array(ref, float), rtol=1e-12, atol=1e-6)
        np.testing.assert_allclose(mod.energies(q, qd, p), f_E(q, qd, p), rtol=1e-12)


def test_linearisation_is_the_jacobian_of_the_nonlinear_model():
    """Finite differences of the generated nonlinear forces give the generated K0, C0."""
    mod = generated("tid")
    p = [1.407e7, 1.136e10, 1.5e6, 2.3e5, 14.435, 21.89, 13.0, 6.5, 3e4, 2e4, 2e5, 1e5, -0.6]
    M0, C0, K0 = mod.linear_matrices(p)
    n = mod.N_DOF
    h = 1e-6
    z = np.zeros(n)
    for j in range(n):
        e = np.zeros(n)
        e[j] = h
        dfdq = (mod.forces(e, z, p) - mod.forces(-e, z, p)) / (2 * h)
        dfdv = (mod.forces(z, e, p) - mod.forces(z, -e, p)) / (2 * h)
        np.testing.assert_allclose(-dfdq, K0[:, j], rtol=1e-6, atol=1e-3)
        np.testing.assert_allclose(-dfdv, C0[:, j], rtol=1e-6, atol=1e-3)
    np.testing.assert_allclose(mod.mass_matrix(z, p), M0, rtol=1e-14)
