"""The exact closed-form objective and the FMU co-simulation agree."""
import math

import pytest

from floatdamp.harness.evaluation.backends import ExactBackend, FMUBackend

CASES = [
    ("baseline", "heave", None, {}),
    ("baseline", "pitch", None, {}),
    ("tmd", "heave", 0.03, {"k": 1.7e4, "c": 6.0e3}),
    ("tmd", "pitch", 0.07, {"k": 1.8e4, "c": 9.0e3}),
    ("tid", "heave", 0.05, {"k": 2.9e4, "c": 1.0e3, "b": 1.0e4, "kd": 1.4e3}),
    ("tid", "pitch", 0.01, {"k": 2.6e3, "c": 300.0, "b": 5.0e3, "kd": 100.0}),
]


@pytest.mark.parametrize("config, test, mu, params", CASES)
def test_exact_equals_fmu_to_1e6(fmu_dir, config, test, mu, params):
    omega = 0.3628 if test == "heave" else 0.238
    exact = ExactBackend().rms(config, test, mu, omega, params)
    fmu = FMUBackend(fmu_dir).rms(config, test, mu, omega, params)
    assert exact == pytest.approx(fmu, rel=1e-6)
    assert math.isfinite(exact) and exact > 0


def _other_hydro(path):
    """The shipped dataset with its added mass 1 % higher, as a NetCDF file: other data."""
    from floatdamp.hydrodynamics.hydro import load_dataset

    ds = load_dataset().copy(deep=True)
    ds["added_mass"] = ds["added_mass"] * 1.01
    ds.to_netcdf(path)
    return path


def test_stale_fmus_are_rebuilt_only_when_built_by_a_backend(tmp_path):
    """FMUs built from other hydro data are never used silently: a backend rebuilds them
    when it built them itself, and refuses (naming the data) when a user built them."""
    from floatdamp.errors import FloatdampInputError
    from floatdamp.harness.evaluation.backends import (FMUBackend, ensure_fmus, fmu_is_current, read_manifest,
                                  record_build)
    from floatdamp.harness.fmus.build import build_fmu

    other = _other_hydro(tmp_path / "other.nc")
    mine, users = tmp_path / "auto", tmp_path / "user"
    for folder, auto in ((mine, True), (users, False)):
        record_build(folder, [build_fmu("tmd", folder, hydro=str(other))], auto=auto,
                     hydro=str(other))
    path = users / "SemisubTMD.fmu"
    before = path.read_bytes()
    assert not fmu_is_current(path, native=False)
    assert fmu_is_current(path, native=False, hydro=str(other))
    with pytest.raises(FloatdampInputError, match="other.nc") as err:
        ensure_fmus(FMUBackend(users), configs=("tmd",), progress=lambda m: None)
    assert err.value.field == "build_dir"
    assert path.read_bytes() == before  # untouched
    assert ensure_fmus(FMUBackend(users, hydro=str(other)), configs=("tmd",)) == []
    notices = []
    be = FMUBackend(mine)
    built = ensure_fmus(be, configs=("tmd",), progress=notices.append)
    assert built == [mine / "SemisubTMD.fmu"] and len(notices) == 1
    assert "building the Python FMUs SemisubTMD" in notices[0]
    assert fmu_is_current(be.fmu_path("tmd"), native=False)
    assert read_manifest(mine)["SemisubTMD.fmu"]["hydro"] is None
    omega = 0.3628
    params = {"k": 1.7e4, "c": 6.0e3}
    assert be.rms("tmd", "heave", 0.03, omega, params) == pytest.approx(
        ExactBackend().rms("tmd", "heave", 0.03, omega, params), rel=1e-6)


# ------------------------------------------------------------------ limits of the exact backend
# Each limit is computed independently: the limiting model is assembled from the generated
# linear matrices by hand (locked, condensed or massless coordinates) and stepped in time
# with its own zero-order-hold matrix (none of them is stiff), then compared with the exact
# backend at extreme but accepted damper values.
import numpy as np
from scipy.linalg import expm

from floatdamp.dynamics.exact import FreeDecayRMS
from floatdamp.dynamics.model import SemisubModel
from floatdamp.dynamics.protocol import DT, decay_initial_offsets

OMEGA = {"heave": 0.3628, "pitch": 0.238}
N_STEPS = 25000


def _matrices(config, mu, test, **params):
    m = SemisubModel(config, mass_ratio=mu, omega=OMEGA[test], **params)
    M, C, K = (np.array(X, float) for X in m.eom.linear_matrices(m.p))
    M[:3, :3] += m.A_hyd
    C[:3, :3] += m.B_hyd
    K[:3, :3] += m.K_hyd
    return m, M, C, K


def _stepped_rms(A, x0, out):
    """RMS of state ``out`` over samples 1..N of x' = A x, by repeated ZOH steps."""
    Phi = expm(A * DT)
    x, total = np.array(x0, float), 0.0
    for _ in range(N_STEPS):
        x = Phi @ x
        total += x[out] ** 2
    return math.sqrt(total / N_STEPS)


def _second_order(M, C, K):
    n = M.shape[0]
    return np.block([[np.zeros((n, n)), np.eye(n)],
                     [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])


def _platform_x0(test, n):
    x0 = np.zeros(2 * n)
    for name, v in decay_initial_offsets(test).items():
        x0[{"x1_0": 0, "z1_0": 1, "theta1_0": 2}[name]] = v
    return x0


def _point_masses(m, axial: bool, lateral: bool):
    """Rigid-body inertia about the CG (3, 3) of the three damper masses at rest, with their
    motion along the column (axial: heave and the x-lever of pitch) and across it (lateral:
    surge and the z-lever of pitch); J_damper rotates with the platform."""
    pf = m.platform
    md = m.mass_ratio * pf.m1 / 3
    z = pf.Lz - pf.L_mass0  # rest height of each damper mass above the CG
    out = np.zeros((3, 3))
    for col in pf.columns:
        if lateral:  # dx = z theta
            out[np.ix_([0, 2], [0, 2])] += md * np.array([[1.0, z], [z, z * z]])
        if axial:  # dz = -x theta
            x = col.x_top
            out[np.ix_([1, 2], [1, 2])] += md * np.array([[1.0, -x], [-x, x * x]])
    out[2, 2] += 3 * pf.J_damper
    return out


@pytest.mark.parametrize("test", ["heave", "pitch"])
def test_infinite_dashpot_locks_the_damper_mass_to_the_platform(test):
    """c -> inf: the TMD mass rides with its column; the platform is the baseline plus the
    damper masses as rigid point masses (RMS 0.6857 m in heave at mu = 0.05)."""
    mu = 0.05
    m, M, C, K = _matrices("tmd", mu, test, k=0.0, c=0.0)
    base = _matrices("baseline", None, test)[1]
    Mp = M[:3, :3]
    np.testing.assert_allclose(Mp - base[:3, :3], _point_masses(m, True, True), rtol=1e-12,
                               atol=1e-6 * np.abs(Mp).max())
    out = 1 if test == "heave" else 2
    locked = _stepped_rms(_second_order(Mp, C[:3, :3], K[:3, :3]), _platform_x0(test, 3), out)
    f = FreeDecayRMS("tmd", test, mass_ratio=mu, omega=OMEGA[test])
    gaps = [abs(f({"k": 2.8e4, "c": c}) / locked - 1) for c in (1e8, 1e10, 1e12)]
    assert gaps[0] > gaps[1] > gaps[2]  # approaches the limit, O(1/c)
    for c in (1e12, 1e20, 1e30, 1e300, 1.7e308):  # accepted: must give the limit
        assert f({"k": 2.8e4, "c": c}) == pytest.approx(locked, rel=1e-7), c
    if test == "heave":
        assert locked == pytest.approx(0.6857, abs=1e-4)


@pytest.mark.parametrize("test", ["heave", "pitch"])
def test_free_damper_mass_is_not_carried_along_its_column(test):
    """k = c = 0: the mass slides freely; the platform carries only its inertia across the
    column (static condensation of the axial coordinate), and k -> 0 tends to it."""
    mu = 0.05
    m, M, C, K = _matrices("tmd", mu, test, k=0.0, c=0.0)
    base = _matrices("baseline", None, test)[1]
    p, L = slice(0, 3), slice(3, 6)
    Meff = M[p, p] - M[p, L] @ np.linalg.solve(M[L, L], M[L, p])
    np.testing.assert_allclose(Meff - base[:3, :3], _point_masses(m, False, True),
                               rtol=1e-9, atol=1e-9 * np.abs(Meff).max())
    out = 1 if test == "heave" else 2
    free = _stepped_rms(_second_order(Meff, C[p, p], K[p, p]), _platform_x0(test, 3), out)
    f = FreeDecayRMS("tmd", test, mass_ratio=mu, omega=OMEGA[test])
    assert f({"k": 0.0, "c": 0.0}) == pytest.approx(free, rel=1e-9)
    for k in (1e-6, 1e-300):
        assert f({"k": k, "c": 0.0}) == pytest.approx(free, rel=1e-9), k


@pytest.mark.parametrize("test", ["heave", "pitch"])
def test_vanishing_inerter_leaves_a_massless_maxwell_branch(test):
    """b -> 0: the TID's intermediate point is massless; its coordinate u obeys the first-order
    law c u' = -(force of kd), the spring k and the Maxwell branch (kd in series with c) act
    on the mass."""
    mu, kw = 0.05, {"k": 2.8e4, "c": 2.1e4, "kd": 1.0e5}
    m, M, C, K = _matrices("tid", mu, test, b=1.0, **kw)
    M[6:, 6:] = 0.0  # b = 0: the inerter is the only inertia of the intermediate points
    r, u = np.arange(6), np.arange(6, 9)
    assert not np.any(M[np.ix_(u, r)]) and not np.any(C[np.ix_(u, r)])
    assert not np.any(C[np.ix_(r, u)])
    nr, nu = len(r), len(u)
    A = np.zeros((2 * nr + nu, 2 * nr + nu))
    Mr = M[np.ix_(r, r)]
    A[:nr, nr:2 * nr] = np.eye(nr)
    A[nr:2 * nr, :nr] = -np.linalg.solve(Mr, K[np.ix_(r, r)])
    A[nr:2 * nr, nr:2 * nr] = -np.linalg.solve(Mr, C[np.ix_(r, r)])
    A[nr:2 * nr, 2 * nr:] = -np.linalg.solve(Mr, K[np.ix_(r, u)])
    Cu = C[np.ix_(u, u)]
    A[2 * nr:, :nr] = -np.linalg.solve(Cu, K[np.ix_(u, r)])
    A[2 * nr:, 2 * nr:] = -np.linalg.solve(Cu, K[np.ix_(u, u)])
    x0 = np.zeros(2 * nr + nu)
    x0[:2 * nr] = _platform_x0(test, nr)
    out = 1 if test == "heave" else 2
    limit = _stepped_rms(A, x0, out)
    f = FreeDecayRMS("tid", test, mass_ratio=mu, omega=OMEGA[test])
    gaps = [abs(f(dict(kw, b=b)) / limit - 1) for b in (1e2, 1.0, 1e-2)]
    assert gaps[0] > gaps[1] > gaps[2]
    for b in (1e-4, 1e-12, 1e-300, 5e-324):  # accepted: must give the limit
        assert f(dict(kw, b=b)) == pytest.approx(limit, rel=1e-7), b


@pytest.mark.parametrize("test", ["heave", "pitch"])
def test_rigid_series_spring_is_a_tmd_with_a_parallel_inerter(test):
    """kd -> inf: the intermediate point moves with the mass, so the TID is a TMD whose mass
    also carries the inerter b and the dashpot c to the top; beyond the accepted bound the
    exact backend refuses (naming kd and the bound) instead of losing k to round-off."""
    mu, kw = 0.05, {"k": 2.8e4, "c": 2.1e4, "b": 2.0e5}
    m, M, C, K = _matrices("tmd", mu, test, k=kw["k"], c=kw["c"])
    L = np.arange(3, 6)
    M[L, L] += kw["b"]
    out = 1 if test == "heave" else 2
    rigid = _stepped_rms(_second_order(M, C, K), _platform_x0(test, 6), out)
    f = FreeDecayRMS("tid", test, mass_ratio=mu, omega=OMEGA[test])
    kd_max = f.kd_max()
    assert kd_max == pytest.approx(1e6 * mu * m.platform.m1 / 3)
    assert f(dict(kw, kd=kd_max)) == pytest.approx(rigid, rel=1e-7)
    from floatdamp.errors import FloatdampInputError

    with pytest.raises(FloatdampInputError, match=r"^kd \(tid\) = .*expected \[0, "):
        f(dict(kw, kd=kd_max * 1.01))


def test_exact_matches_a_30_digit_reference_where_modes_lose_digits():
    """A lightly damped 490 rad/s inerter mode: the modal sum loses 3e-9 to eigenvalue
    round-off, the doubling sum (chosen by the error estimate) keeps 1e-12. Reference: the
    same model stepped 25,000 times in 30-digit arithmetic (mpmath), 0.05981238706473012."""
    f = FreeDecayRMS("tid", "pitch", mass_ratio=0.01, omega=0.238)
    p = {"k": 1699.2110403463018, "c": 545.8672172988813, "b": 215.4508703687374,
         "kd": 52102400.27134384}
    assert f(p) == pytest.approx(0.05981238706473012, rel=1e-11)
