"""The native FMUs' numerical kernels (fmu_src/native/kernels.c), as the package binds them
(floatdamp.engine.kernels), each checked against its independent reference: numpy, scipy or
the Python of tests/python_reference."""
import math
from ctypes import byref, c_double

import numpy as np
import pytest
import scipy.linalg
from scipy.interpolate import PchipInterpolator

from floatdamp.engine import kernels
from floatdamp.hydrodynamics import mooring, waves
from python_reference import kernels as reference
from python_reference.integrate import advance

DERIVATIVE_FN = kernels.DERIVATIVE
CatenaryLine = kernels.CatenaryLine


@pytest.fixture(scope="module")
def k():
    return kernels.library()


def arr(x):
    """A private float64 C-contiguous copy of x, twice (the array, and what a kernel takes:
    the same array)."""
    a = np.ascontiguousarray(x, dtype=float).copy()
    return a, a


def test_expm_equals_scipy_across_norms(k):
    """Pade 13 with scaling and squaring: scipy's expm to 1e-14 |A| for norms from 0.1 to 1e3
    (0 to 9 squarings) and sizes 1 to 12; a non-finite matrix is refused."""
    rng = np.random.default_rng(7)
    for n in (1, 2, 5, 12):
        for scale in (1e-3, 1.0, 30.0, 1e3):
            S = rng.standard_normal((n, n)) * scale / n
            # skew-symmetric (exp(A) orthogonal, |exp(A)| = 1 at any norm) with damping
            A = S - S.T - 0.1 * np.eye(n) + 0.01 * rng.standard_normal((n, n))
            a, pa = arr(A)
            E, pe = arr(np.zeros((n, n)))
            assert k.fd_expm(n, pa, pe) == 0
            ref = scipy.linalg.expm(A)
            # squaring amplifies rounding with the norm: scipy's own accuracy
            norm = max(1.0, np.abs(A).sum(axis=0).max())
            assert np.abs(E - ref).max() <= 1e-14 * norm * np.abs(ref).max()
    a, pa = arr([[0.0, np.inf], [0.0, 0.0]])
    E, pe = arr(np.zeros((2, 2)))
    assert k.fd_expm(2, pa, pe) == -1


def test_gauss_solve_equals_numpy_and_refuses_singular(k):
    rng = np.random.default_rng(1)
    for n, m in ((1, 1), (3, 2), (9, 9)):
        A = rng.standard_normal((n, n))
        B = rng.standard_normal((n, m))
        a, pa = arr(A)
        b, pb = arr(B)
        assert k.fd_gauss_solve(n, pa, m, pb) == 0
        assert np.allclose(b, np.linalg.solve(A, B), rtol=1e-12, atol=1e-12)
    a, pa = arr([[1.0, 2.0], [2.0, 4.0]])
    b, pb = arr([1.0, 1.0])
    assert k.fd_gauss_solve(2, pa, 1, pb) == -1


def test_symmetrise_is_the_symmetric_part(k):
    rng = np.random.default_rng(3)
    X = rng.standard_normal((3, 3))
    x, px = arr(X)
    k.fd_symmetrise3(px)
    assert np.allclose(x, 0.5 * (X + X.T), rtol=0, atol=1e-15)


@pytest.mark.parametrize("n", [2, 3, 7, 40])
def test_piecewise_cubic_of_pchip_coefficients_equals_scipy_inside_and_beyond_the_ends(k, n):
    """The FMUs evaluate scipy's PchipInterpolator coefficients (written into model.h at
    build): the same values as scipy's own evaluation, at the knots, between and beyond."""
    rng = np.random.default_rng(n)
    x = np.cumsum(rng.uniform(0.05, 1.0, n))
    xs = arr(x)  # (array, pointer): the array outlives the pointer
    for y in (rng.standard_normal(n), np.cumsum(rng.uniform(0, 1, n)), np.zeros(n)):
        ref = PchipInterpolator(x, y, extrapolate=True)
        cs = arr(np.ascontiguousarray(ref.c.T))  # [interval][power]
        for w in np.concatenate([x, np.linspace(x[0] - 0.3, x[-1] + 0.3, 97)]):
            assert k.fd_piecewise_cubic(xs[1], n, cs[1], w) == pytest.approx(
                float(ref(w)), rel=1e-14, abs=1e-14)


def test_pairwise_sum_is_numpys_to_the_bit(k):
    """numpy's pairwise summation, blocks of 8 and 128 included (np.sum of float64)."""
    rng = np.random.default_rng(5)
    for n in (*range(0, 20), 127, 128, 129, 255, 256, 1000, 4097):
        a = rng.standard_normal(n) * 10.0 ** rng.integers(-8, 8, n)
        x, px = arr(a)
        assert k.fd_pairwise_sum(px, n) == np.sum(a)


def test_splitmix64_is_the_reference_generator(k):
    for seed in (0, 1, 20261890, 2**64 - 1):
        out, po = arr(np.zeros(50))
        k.fd_splitmix64_uniform(seed, 50, po)
        assert np.array_equal(out, reference.splitmix64_uniform(seed, 50))
        assert out.min() >= 0.0 and out.max() < 1.0
        assert np.array_equal(waves.splitmix64_uniform(seed, 50), out)


def test_the_jonswap_period_table_holds_the_exact_range_between_its_gammas(k):
    """The native FMUs' JONSWAP peak-period limits (a table over gamma computed at build,
    its PCHIP evaluated by fd_piecewise_cubic): at gammas between the table's the limits
    equal Sea.jonswap_period_range's (its brentq on the variance fraction) to well within
    the FMU's acceptance tolerance, so the FMU accepts every sea the Python Sea accepts
    and refuses a period 1e-4 beyond either limit."""
    from scipy.interpolate import PchipInterpolator

    from floatdamp.harness.fmus.native import (JONSWAP_TABLE_TOL, jonswap_period_table)
    from floatdamp.hydrodynamics.hydro import shipped_table

    rng = shipped_table().frequency_range
    gamma, t_min, t_max = jonswap_period_table(*rng)
    assert gamma[0] == waves.GAMMA_RANGE[0] and gamma[-1] == waves.GAMMA_RANGE[1]
    gx, px = arr(gamma)
    for g in (1.0, 1.37, 3.3, 4.05, 6.93, 7.0):
        exact = waves.Sea.jonswap_period_range(g, rng)
        for t, e in zip((t_min, t_max), exact):
            c, pc = arr(np.ascontiguousarray(PchipInterpolator(gamma, t).c.T))
            value = k.fd_piecewise_cubic(px, len(gamma), pc, g)
            assert abs(value / e - 1) < 0.3 * JONSWAP_TABLE_TOL, (g, value, e)
        lo, hi = exact
        inside = lambda tp: waves.band_variance_fraction(tp, g, rng)  # noqa: E731
        limit = 1.0 - waves.MAX_VARIANCE_OUTSIDE
        assert inside(lo * (1 + 1e-4)) >= limit > inside(lo * (1 - 1e-4))
        assert inside(hi * (1 - 1e-4)) >= limit > inside(hi * (1 + 1e-4))


def test_jonswap_and_wavenumbers_equal_the_reference(k):
    w = np.linspace(0.05, 3.0, 60)
    for hs, tp, gamma in ((2.5, 9.0, 3.3), (6.0, 14.0, 1.0), (1.0, 5.0, 7.0)):
        ref = reference.jonswap(w, hs, tp, gamma)
        got = np.zeros(w.size)
        k.fd_jonswap(w, w.size, hs, tp, gamma, got)
        assert np.allclose(got, ref, rtol=1e-14, atol=0)
        assert np.array_equal(waves.jonswap(w.reshape(6, 10), hs, tp, gamma), got.reshape(6, 10))
    assert waves.jonswap(np.array([0.0, -1.0]), 2.5, 9.0, 3.3).tolist() == [0.0, 0.0]
    for depth in (200.0, 20.0, math.inf):
        kk, pk = arr(np.zeros(w.size))
        k.fd_wavenumbers(w, w.size, 9.80665, depth, pk)
        assert np.allclose(kk, reference.wavenumber(w, depth, 9.80665), rtol=1e-14, atol=0)
        if math.isfinite(depth):  # the dispersion relation holds
            assert np.allclose(9.80665 * kk * np.tanh(kk * depth), w**2, rtol=1e-13)


@pytest.mark.parametrize("sea", [(2, 2.5, 9.0, 3.3, 7), (2, 6.0, 12.0, 1.0, 2**64 - 1),
                                 (2, 0.5, 5.0, 7.0, 0), (1, 2.0, 8.0, 3.3, 1)])
def test_the_seas_components_are_the_references(sea):
    """waves.Sea draws its components by the kernels: the reference's to 1e-14 (the
    frequencies and phases bit for bit), the variance of the realised sea near Hs^2 / 16."""
    model, hs, tp, gamma, seed = sea
    lo, hi = 0.05, 3.0
    got = waves.Sea(model, hs, tp, gamma, seed, omega_range=(lo, hi))
    if model == 2:
        w, a, phi, dw = reference.jonswap_components(hs, tp, gamma, seed, lo, hi,
                                                     waves.N_COMPONENTS)
        assert np.array_equal(got.omega, w) and np.array_equal(got.phase, phi)
        assert got.d_omega == dw
        assert np.allclose(got.amplitude, a, rtol=1e-14, atol=0)
        assert got.variance == pytest.approx(hs ** 2 / 16, rel=0.05)
    else:
        assert got.omega.tolist() == [2 * math.pi / tp] and got.amplitude.tolist() == [hs / 2]
    assert np.allclose(got.k, reference.wavenumber(got.omega, 200.0, 9.80665), rtol=1e-14)


@pytest.mark.parametrize("sea", [
    (0, 0.0, 10.0, 0.5), (0, 0.0, 10.0, 7.5), (0, 0.0, 10.0, math.nan), (2, 1.0, 10.0, 9.0),
    (1, 1.0, 1.0, 3.3), (1, 1.0, 200.0, 3.3), (1, 20.0, 5.0, 3.3), (1, 2.0, 5.0, 3.3),
    (2, 10.0, 6.0, 3.3), (2, 3.75, 6.0, 3.3), (2, 3.76, 6.0, 3.3)])
def test_sea_refusals_are_the_references(sea):
    """The kernel's refusals (which the native FMUs and waves.Sea both give): the reference's
    parameter and allowed values, and None where it accepts."""
    model, hs, tp, gamma = sea
    rules = waves.sea_rules(200.0, 9.80665)
    got = kernels.sea_refusal(rules, model, hs, tp, gamma, 0.05, 3.0)
    assert got == reference.sea_refusal(model, hs, tp, gamma, 0.05, 3.0, 200.0, 9.80665)
    if got is not None:
        with pytest.raises(waves.FloatdampInputError) as err:
            waves.Sea(model, hs, tp, gamma, omega_range=(0.05, 3.0))
        assert (err.value.field, err.value.allowed) == got


def test_catenary_equals_the_reference_lines(k):
    """Residual, Peyrot-Goulois start and Newton solve of the OC4 line: the reference's
    Python, at fairleads from slack (seabed contact) to taut."""
    lines = mooring.OC4_MOORING
    L, EA = lines.unstretched_length, lines.EA
    from floatdamp.platform import OC4

    w = lines.wet_weight(OC4.rho, OC4.g)
    line = CatenaryLine(L, w, EA, mooring.CATENARY_TOL, mooring.CATENARY_MAX_ITER)
    for xf, zf in ((780.0, 186.0), (790.0, 190.0), (800.0, 186.0), (700.0, 186.0)):
        r, pr = arr(np.zeros(5))
        k.fd_catenary_residual(byref(line), 1e6, 7e5, xf, zf, pr)
        assert np.allclose(r, reference.catenary_residual(1e6, 7e5, xf, zf, L, w, EA),
                           rtol=1e-14, atol=1e-9)
        H, V = c_double(), c_double()
        k.fd_catenary_guess(byref(line), xf, zf, byref(H), byref(V))
        ref_start = reference.catenary_initial_guess(xf, zf, L, w)
        assert (H.value, V.value) == pytest.approx(ref_start, rel=1e-14)
        ok = k.fd_catenary_solve(byref(line), xf, zf, byref(H), byref(V))
        ref = reference.catenary_solve(xf, zf, L, w, EA, *ref_start, mooring.CATENARY_TOL,
                                       mooring.CATENARY_MAX_ITER)
        assert ok == 0 and ref is not None
        assert (H.value, V.value) == pytest.approx(ref, rel=1e-12)
        assert mooring.catenary_solve(xf, zf, L, w, EA, *ref_start) == (H.value, V.value)
        res = reference.catenary_residual(H.value, V.value, xf, zf, L, w, EA)
        assert abs(res[0]) + abs(res[1]) <= mooring.CATENARY_TOL * L
    H, V = c_double(-1.0), c_double(1.0)
    assert k.fd_catenary_solve(byref(line), 780.0, 186.0, byref(H), byref(V)) == -1
    assert mooring.catenary_solve(780.0, 186.0, L, w, EA, -1.0, 1.0) is None


def test_pose_points_moment_sum_and_spread_are_the_references():
    """The fairleads on a pitched, heaved and surged pose, their load about the CG and the
    three OC4 lines' forces: the reference's plain Python (rates, levers, the warm start
    written back and a failed start falling back to Peyrot and Goulois'); a fairlead below
    its anchor's reach refused with its line's number."""
    from floatdamp.platform import OC4

    lines = mooring.OC4_MOORING
    offsets = mooring._body_offsets(lines, OC4)
    anchors = lines.anchors()
    w = lines.wet_weight(OC4.rho, OC4.g)
    line = CatenaryLine(lines.unstretched_length, w, lines.EA, mooring.CATENARY_TOL,
                        mooring.CATENARY_MAX_ITER)
    rng = np.random.default_rng(4)
    for q, qd in (((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), ((8.0, -0.7, 0.09), (0.4, 0.1, -0.03)),
                  ((-3.0, 1.2, -0.12), tuple(rng.standard_normal(3)))):
        x, xd, lev = kernels.pose_points(offsets, OC4.zG, q, qd)
        r, v, lv = reference.pose_points(q, qd, offsets.tolist(), OC4.zG)
        assert np.allclose(x.ravel(), r, rtol=1e-15, atol=1e-12)
        assert np.allclose(xd.ravel(), v, rtol=1e-15, atol=1e-15)
        assert np.allclose(lev, lv, rtol=1e-15, atol=1e-13)
        for start in (np.array(mooring.rest_tensions(OC4, lines)), np.zeros((3, 2)),
                      np.full((3, 2), -1.0)):
            ref = reference.catenary_spread(anchors.tolist(), x.tolist(), start.tolist(),
                                            line.L, w, line.EA, line.tol, line.max_iter)
            f, tension, bad = kernels.catenary_spread(line, anchors, x, start)
            assert bad == 0
            assert np.allclose(f, ref[0], rtol=1e-12, atol=1e-6)
            assert np.allclose(tension, ref[1], rtol=1e-12)
            assert np.allclose(start, ref[2], rtol=1e-12)  # the solutions written back
            load = kernels.moment_sum(lev, f)
            assert np.allclose(load, reference.moment_sum(lv, f.ravel().tolist()),
                               rtol=1e-13, atol=1e-6)
            assert load[1] < 0  # the lines pull the platform down
    x, _, _ = kernels.pose_points(offsets, OC4.zG, (0.0, -250.0, 0.0), (0.0, 0.0, 0.0))
    assert kernels.catenary_spread(line, anchors, x, np.zeros((3, 2)))[2] == 1


def test_dopri5_equals_the_python_integrator(k):
    """Adaptive Dormand-Prince 5(4) on a damped oscillator pair: python_reference.integrate.advance
    to 1e-13, both within 1e-8 of the exact exp(A dt) y0; the next trial step agrees; a
    failing right-hand side is reported."""
    A = np.array([[0, 1, 0, 0], [-4.0, -0.1, 1.0, 0], [0, 0, 0, 1], [0.5, 0, -9.0, -0.3]])

    @DERIVATIVE_FN
    def rhs(_ctx, y, dy):
        yy = np.ctypeslib.as_array(y, (4,))
        np.ctypeslib.as_array(dy, (4,))[:] = A @ yy
        return 0

    y0 = np.array([1.0, 0.0, -0.5, 0.2])
    for dt in (0.01, 0.7, 5.0):
        y, py = arr(y0)
        h = c_double(0.01)
        work, pw = arr(np.zeros(9 * 4))
        assert k.fd_dopri5(4, rhs, None, py, dt, byref(h), 100000, pw) == 0
        ref, h_ref = advance(lambda v: A @ v, y0, dt, 0.01)
        assert np.allclose(y, ref, rtol=1e-13, atol=1e-15)
        assert h.value == pytest.approx(h_ref, rel=1e-6)  # err^-0.2 of a rounded err
        assert np.allclose(y, scipy.linalg.expm(A * dt) @ y0, rtol=1e-8, atol=1e-10)

    @DERIVATIVE_FN
    def broken(_ctx, y, dy):
        return -1

    y, py = arr(y0)
    work, pw = arr(np.zeros(36))
    h = c_double(0.01)
    assert k.fd_dopri5(4, broken, None, py, 1.0, byref(h), 100000, pw) == 1
    assert h.value == 0.01
    # the sub-step budget: a stiff system in 3 steps is refused, not run on
    stiff = np.diag([-1e9, -1.0, -1.0, -1.0])

    @DERIVATIVE_FN
    def stiff_rhs(_ctx, y, dy):
        np.ctypeslib.as_array(dy, (4,))[:] = stiff @ np.ctypeslib.as_array(y, (4,))
        return 0

    y, py = arr(y0)
    assert k.fd_dopri5(4, stiff_rhs, None, py, 10.0, byref(h), 3, pw) == 4


def test_all_finite(k):
    ok, p = arr([0.0, 1e308, -1e-308])
    assert k.fd_all_finite(p, 3) == 1
    for bad in (np.nan, np.inf, -np.inf):
        x, p = arr([0.0, bad])
        assert k.fd_all_finite(p, 2) == 0


def test_mt19937_is_numpys_legacy_generator(k):
    """numpy.random.seed(seed); numpy.random.rand(n), to the bit (PyConTurb's phases)."""
    for seed in (0, 1, 7, 2**31 - 1, 2**32 - 1):
        out, po = arr(np.zeros(1500))  # more than one 624-word block
        k.fd_mt19937_uniform(seed, 1500, po)
        assert np.array_equal(out, np.random.RandomState(seed).random_sample(1500))


@pytest.mark.parametrize("n", [1, 2, 3, 5, 16, 100, 1000, 10007, 163840])
def test_inverse_dft_equals_numpy(k, n):
    """Bluestein over radix-2 FFTs: numpy's n ifft(X) to 1e-14 of the largest value, for
    powers of two, primes and the Wind FMU's default record (163840 = 2^15 5)."""
    rng = np.random.default_rng(n)
    X = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    x, px = arr(np.stack([X.real, X.imag], axis=1).ravel())
    y, py = arr(np.zeros(2 * n))
    assert k.fd_inverse_dft(n, px, py) == 0
    ref = np.fft.ifft(X) * n
    assert np.max(np.abs(y[0::2] + 1j * y[1::2] - ref)) <= 1e-14 * np.max(np.abs(ref))


def test_the_kernels_are_compiled_once_into_the_cache_and_refused_in_one_line_without_gcc(
        tmp_path):
    """The library is kept by the content of its sources in $XDG_CACHE_HOME (a second
    process compiles nothing); with no gcc and no library, a command that needs the
    kernels stops with one line naming gcc, and one that does not still runs."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path / "cache"))
    probe = ("from floatdamp.engine import kernels; from floatdamp.hydrodynamics import waves; "
             "print(kernels.library()._name, waves.wavenumber(1.0, 200.0, 9.80665)[0])")
    runs = [subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True,
                           text=True, check=True).stdout.split() for _ in range(2)]
    assert runs[0] == runs[1]
    folder = tmp_path / "cache" / "floatdamp" / "kernels"
    assert [p.name for p in folder.iterdir()] == [os.path.basename(runs[0][0])]
    assert float(runs[0][1]) == pytest.approx(1.0 / 9.80665, rel=1e-12)  # deep water at 200 m

    bare = dict(env, XDG_CACHE_HOME=str(tmp_path / "empty"),
                PATH=str(tmp_path / "no-gcc"), TMPDIR=str(tmp_path / "tmp"))
    os.makedirs(bare["TMPDIR"])
    os.makedirs(bare["PATH"])  # nothing to run: no gcc
    cli = [sys.executable, "-m", "floatdamp.harness.cli"]
    ok = subprocess.run([*cli, "--version"], env=bare, capture_output=True, text=True)
    assert ok.returncode == 0 and ok.stdout.startswith("floatdamp")
    bad = subprocess.run([*cli, "design", "--config", "tmd", "--mass-ratio", "0.02",
                          "--pareto", "--hs", "2", "--tp", "10", "--points", "3"], env=bare,
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "Traceback" not in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1 and "gcc" in bad.stderr


def test_the_bindings_refuse_arrays_the_kernels_would_read_beyond():
    """A pose of two numbers, forces for fewer points than levers, or a start the solutions
    cannot be written back into is refused before C reads past its end."""
    from floatdamp.platform import OC4

    lines = mooring.OC4_MOORING
    offsets = mooring._body_offsets(lines, OC4)
    with pytest.raises(ValueError, match="q has the shape"):
        kernels.pose_points(offsets, OC4.zG, (0.0, 0.0), (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="offsets has the shape"):
        kernels.pose_points(offsets[:, :2], OC4.zG, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="forces has the shape"):
        kernels.moment_sum(np.zeros((3, 2)), np.zeros((2, 3)))
    x, _, _ = kernels.pose_points(offsets, OC4.zG, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    line = CatenaryLine(lines.unstretched_length, lines.wet_weight(OC4.rho, OC4.g), lines.EA,
                        mooring.CATENARY_TOL, mooring.CATENARY_MAX_ITER)
    for start in (np.zeros((2, 2)), np.zeros((3, 2), np.float32), [[0.0, 0.0]] * 3):
        with pytest.raises(ValueError, match="start must be"):
            kernels.catenary_spread(line, lines.anchors(), x, start)
    with pytest.raises(ValueError, match="fairleads has the shape"):
        kernels.catenary_spread(line, lines.anchors(), x[:2], np.zeros((3, 2)))
