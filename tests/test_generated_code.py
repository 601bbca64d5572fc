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


def test_generated_linear_outputs_are_the_first_order_expansion_of_the_exact_ones():
    """hub_surge, hub_velocity and tower_base_moment of the linear model: their value at rest
    and their slopes in every motion argument equal the exact forms' (central differences), and
    they are linear (a doubled motion doubles the change)."""
    from floatdamp.mechanics import outputs
    from floatdamp.mechanics._generated.outputs import platform_outputs, platform_outputs_linear
    from floatdamp.platform import OC4, output_arguments

    data = np.array(output_arguments(OC4, (0, 0, 0), (0, 0, 0), (0, 0, 0), 0.0), float)
    n = len(outputs.MOTION)
    rest = np.array(platform_outputs(*data))
    np.testing.assert_allclose(platform_outputs_linear(*data), rest, rtol=1e-15)
    scale = np.array([1.0, 1.0, 0.1, 1.0, 1.0, 0.1, 1.0, 1.0, 0.1, 1e6])
    for i in range(n):
        h = 1e-5 * scale[i]
        up, down = data.copy(), data.copy()
        up[i] += h
        down[i] -= h
        slope = (np.array(platform_outputs(*up)) - np.array(platform_outputs(*down))) / (2 * h)
        one = data.copy()
        one[i] += scale[i]
        two = data.copy()
        two[i] += 2 * scale[i]
        d1 = np.array(platform_outputs_linear(*one)) - rest
        d2 = np.array(platform_outputs_linear(*two)) - rest
        np.testing.assert_allclose(d1 / scale[i], slope, rtol=1e-7, atol=1e-9 * np.abs(rest).max())
        np.testing.assert_allclose(d2, 2 * d1, rtol=1e-12, atol=1e-6)


def test_catenary_forms_have_a_symmetric_jacobian_and_meet_at_touchdown():
    """The elastic catenary (floatdamp.mechanics.catenary): dz/dH = dx/dV for both line
    shapes (symbolically: the line has a strain energy); the generated slopes equal central
    differences of the generated reach; and the two shapes give the same reach and slopes
    where the line just touches the seabed (V = w L)."""
    from floatdamp.mechanics import catenary
    from floatdamp.mechanics._generated.catenary import catenary_grounded, catenary_suspended

    args, shapes = catenary.reach()
    H, V = args[:2]
    for x, z in shapes.values():
        assert sp.simplify(sp.diff(z, H) - sp.diff(x, V)) == 0
    L, w, EA = 835.5, 1065.0, 7.536e8  # OC4's lines (apparent weight N/m)
    for form, v in ((catenary_suspended, 1.3 * w * L), (catenary_grounded, 0.6 * w * L)):
        for h in (2e5, 1.1e6, 4e6):
            r = form(h, v, L, w, EA)
            dh, dv = 1e-4 * h, 1e-4 * v
            xp, zp = form(h + dh, v, L, w, EA)[:2]
            xm, zm = form(h - dh, v, L, w, EA)[:2]
            assert (xp - xm) / (2 * dh) == pytest.approx(r[2], rel=1e-7)
            assert (zp - zm) / (2 * dh) == pytest.approx(r[3], rel=1e-6)  # dz/dH = dx/dV
            xp, zp = form(h, v + dv, L, w, EA)[:2]
            xm, zm = form(h, v - dv, L, w, EA)[:2]
            assert (xp - xm) / (2 * dv) == pytest.approx(r[3], rel=1e-6)
            assert (zp - zm) / (2 * dv) == pytest.approx(r[4], rel=1e-7)
    for h in (2e5, 1.1e6):
        np.testing.assert_allclose(catenary_suspended(h, w * L, L, w, EA),
                                   catenary_grounded(h, w * L, L, w, EA), rtol=1e-12)


def test_moved_matrices_and_loads_are_the_rigid_transformation_of_numpy():
    """floatdamp.mechanics.reference_point: T^T X T and T^T f with T the transformation from
    (1, -3) to (0, -9.9), as numpy gives them; a load's moment about the new point gains the
    lever arm of its forces; moving there and back is the identity."""
    from floatdamp.hydrodynamics.hydro import transform_matrix
    from floatdamp.mechanics._generated.reference_point import moved_load, moved_matrix

    T = transform_matrix((1.0, 0.0, -3.0), (0.0, 0.0, -9.9))
    assert np.array_equal(T, [[1, 0, -3 + 9.9], [0, 1, -1.0], [0, 0, 1]])
    rng = np.random.default_rng(3)
    X, f = rng.standard_normal((3, 3)), rng.standard_normal(3)
    dx, dz = 1.0, -3.0 + 9.9
    np.testing.assert_allclose(np.reshape(moved_matrix(*X.ravel(), dx, dz), (3, 3)),
                               T.T @ X @ T, rtol=1e-14, atol=1e-14)
    g = np.array(moved_load(*f, dx, dz))
    np.testing.assert_allclose(g, T.T @ f, rtol=1e-14, atol=1e-14)
    assert g[2] == pytest.approx(f[2] + dz * f[0] - dx * f[1], rel=1e-14)
    np.testing.assert_allclose(moved_load(*g, -dx, -dz), f, rtol=1e-14, atol=1e-14)
