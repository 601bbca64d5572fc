"""Generalised pattern search finds known optima."""
import numpy as np
import pytest

from floatdamp.harness.design.patternsearch import pattern_search


def test_quadratic_bowl_exact_optimum():
    f = lambda x: (x[0] - 0.3) ** 2 + 10 * (x[1] + 1.7) ** 2 + 3.0  # noqa: E731
    res = pattern_search(f, [2.0, 2.0], [-5, -5], [5, 5], mesh_tol=1e-8)
    assert res.converged
    np.testing.assert_allclose(res.x, [0.3, -1.7], atol=1e-6)
    assert res.fun == pytest.approx(3.0, abs=1e-10)


@pytest.mark.parametrize("pattern_move", [True, False])
def test_rosenbrock_valley(pattern_move):
    f = lambda x: 100 * (x[1] - x[0] ** 2) ** 2 + (1 - x[0]) ** 2  # noqa: E731
    res = pattern_search(f, [-1.2, 1.0], [-3, -3], [3, 3], mesh_tol=1e-9, max_evals=200000,
                         pattern_move=pattern_move)
    np.testing.assert_allclose(res.x, [1.0, 1.0], atol=1e-3)
    assert res.fun < 1e-6


def test_bound_active_optimum_stays_feasible():
    f = lambda x: (x[0] - 10.0) ** 2 + x[1] ** 2  # noqa: E731  optimum outside the box
    res = pattern_search(f, [0.0, 1.0], [-1, -1], [2, 1], mesh_tol=1e-8)
    np.testing.assert_allclose(res.x, [2.0, 0.0], atol=1e-6)


def test_start_outside_bounds_is_an_error():
    with pytest.raises(ValueError, match="outside the bounds"):
        pattern_search(lambda x: 0.0, [5.0], [0.0], [1.0])


def test_single_dof_tmd_optimum_matches_brute_force():
    """TMD on the heave-only platform: GPS optimum equals a fine grid's optimum."""
    from floatdamp.harness.evaluation.backends import ExactBackend
    from floatdamp.harness.design.optimize import optimize_cell

    be = ExactBackend()
    opt = optimize_cell("tmd", "heave", 0.03, 0.3628, be)
    f = be.objective("tmd", "heave", 0.03, 0.3628)
    ks = opt.parameters["k"] * np.linspace(0.97, 1.03, 13)
    cs = opt.parameters["c"] * np.linspace(0.9, 1.1, 13)
    grid = min(f({"k": k, "c": c}) for k in ks for c in cs)
    assert opt.rms <= grid * (1 + 1e-9)
    assert opt.rms < 0.9 * opt.baseline_rms
