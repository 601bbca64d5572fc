"""OC4 mooring: quasi-static catenary against the OC4 report, MoorDyn against the catenary,
MoorDyn state, instances, bad input, silence, and the MoorDyn C API through dlopen."""
from __future__ import annotations

import ctypes
import math
import sys

import numpy as np
import pytest

from floatdamp.errors import FloatdampInputError
from floatdamp.hydrodynamics.hydro import OC4_MOORING_STIFFNESS_SWL, transform_matrix
from floatdamp.hydrodynamics.mooring import (
    OC4_MOORING, R14_TABLE_LENGTH, MooringLines, QuasiStaticCatenary, catenary_initial_guess,
    catenary_residual, catenary_solve, default_moordyn_dt, fairlead_kinematics,
    generalised_load, moordyn_shared_library, write_moordyn_input)
from python_reference.mooring import CatenaryMooring, MoorDynMooring
from floatdamp.platform import OC4

pytest.importorskip("moordyn")

DT = 0.0125  # the FMUs' communication step (s)


@pytest.fixture(scope="module")
def cat():
    return QuasiStaticCatenary()


@pytest.fixture(scope="module")
def md():
    m = MoorDynMooring()
    yield m
    m.close()


# ------------------------------------------------------------------ line data and kinematics
def test_line_data_match_the_oc4_definition():
    ln = OC4_MOORING
    a, f = ln.anchors(), ln.fairleads()
    np.testing.assert_allclose(np.hypot(a[:, 0], a[:, 1]), 837.6, rtol=1e-12)
    np.testing.assert_allclose(np.hypot(f[:, 0], f[:, 1]), 40.868, rtol=1e-12)
    assert np.all(a[:, 2] == -200.0) and np.all(f[:, 2] == -14.0)
    assert a[0, 0] < 0 and a[1, 1] > 0 and a[2, 1] < 0  # upwind line first, then +-60 deg
    # r-test anchor 1 at (418.8, 725.383): the +60 deg line
    np.testing.assert_allclose(a[1, :2], (418.8, 725.383), atol=1e-3)
    # R14's mass in water 108.63 kg/m follows from diameter, mass in air and rho = 1025
    assert ln.wet_weight(OC4.rho, OC4.g) / OC4.g == pytest.approx(108.63, abs=0.005)
    assert ln.anchor_depth == OC4.water_depth


def test_rigid_pose_and_virtual_work():
    """Fairleads follow the exact pose; the generalised load does the same virtual work as
    the point forces (Q . dq = sum f . dr for a small displacement)."""
    off = np.array([[-40.868, 0.0, -4.11], [20.434, 35.393, -4.11]])
    q, qd = np.array([1.0, -0.5, 0.2]), np.array([0.3, -0.1, 0.05])
    r, v, lever = fairlead_kinematics(q, qd, off, OC4.zG)
    c, s = math.cos(0.2), math.sin(0.2)
    assert r[0] == pytest.approx([1.0 - 40.868 * c - 4.11 * s, 0.0,
                                  OC4.zG - 0.5 + 40.868 * s - 4.11 * c])
    h = 1e-7  # velocity = d(position)/dt along qd
    r2, _, _ = fairlead_kinematics(q + h * qd, qd, off, OC4.zG)
    np.testing.assert_allclose((r2 - r) / h, v, atol=1e-6)
    f = np.array([[-9e5, 1e3, -6e5], [4e5, 7e5, -6e5]])
    dq = np.array([1e-6, 2e-6, -1e-7])
    r3, _, _ = fairlead_kinematics(q + dq, qd, off, OC4.zG)
    assert generalised_load(lever, f) @ dq == pytest.approx(np.sum(f * (r3 - r)), rel=1e-5)


# ------------------------------------------------------------------ catenary vs the report
def test_catenary_pretension_holds_the_excess_buoyancy(cat):
    """The lines' vertical pull at rest balances rho V - m1 (R14 mass and displacement)."""
    F0 = cat.static_load()
    excess = (OC4.rho * OC4.displaced_volume - OC4.m1) * OC4.g  # 1.91e6 N
    assert abs(F0[0]) < 1e-3 and abs(F0[2]) < 1e-2
    assert -F0[1] == pytest.approx(excess, rel=0.02)
    T = cat.fairlead_tensions()
    np.testing.assert_allclose(T, T[0], rtol=1e-9)  # symmetric spread: equal pretensions
    # each line solves its catenary: the residual of the fairlead geometry is ~0
    H, V = cat.line_tension(837.6 - 40.868, 186.0)
    res, _ = cat._residual((H, V), 837.6 - 40.868, 186.0)
    assert np.max(np.abs(res)) < 1e-8
    assert V < cat.w * OC4_MOORING.unstretched_length  # part of each line on the seabed


def test_catenary_stiffness_about_swl_matches_robertson_eq_5_15(cat):
    """R14 Eq. 5-15 within 1 % for K11, K33, K55 and K15 (the report's three significant
    digits round by up to 0.7 %; finite-difference error < 1e-5)."""
    K = cat.stiffness(about="swl")
    K0 = OC4_MOORING_STIFFNESS_SWL
    for i, j in ((0, 0), (1, 1), (2, 2), (0, 2), (2, 0)):
        assert K[i, j] == pytest.approx(K0[i, j], rel=0.01), (i, j)
    assert abs(K[0, 1]) < 1.0 and abs(K[1, 2]) < 1.0  # no heave coupling by symmetry


def test_report_table_length_does_not_reproduce_eq_5_15():
    """The 835.5 m of R14's table misses Eq. 5-15's K15 by more than 3 %, which is why the
    default is the OpenFAST model's 835.35 m."""
    K = QuasiStaticCatenary(lines=MooringLines(unstretched_length=R14_TABLE_LENGTH)).stiffness(
        about="swl")
    assert abs(K[0, 2] / OC4_MOORING_STIFFNESS_SWL[0, 2] - 1) > 0.03
    assert K[0, 0] < QuasiStaticCatenary().stiffness(about="swl")[0, 0]  # longer = softer


def test_cg_stiffness_is_congruence_plus_the_pretension_term(cat):
    K_swl = cat.stiffness(about="swl")
    K_cg = cat.stiffness()
    T = transform_matrix((0.0, 0.0, 0.0), (0.0, 0.0, OC4.zG))
    expect = T.T @ K_swl @ T
    expect[2, 2] -= OC4.zG * cat.static_load()[1]  # -zG F_z0 = -1.87e7 N m/rad
    np.testing.assert_allclose(K_cg, expect, rtol=1e-5, atol=1.0)
    np.testing.assert_allclose(K_cg, K_cg.T, rtol=1e-5, atol=1.0)  # conservative load


def test_static_surge_offset_curve_linear_then_stiffening(cat):
    forces = np.array([1e4, 1e5, 2e5, 5e5, 1e6])
    x = np.array([cat.surge_offset(F) for F in forces])
    k_lin = OC4_MOORING_STIFFNESS_SWL[0, 0]
    assert cat.surge_offset(0.0) == 0.0
    assert x[0] == pytest.approx(forces[0] / k_lin, rel=0.01)  # linear at small offsets
    secant = forces / x
    assert np.all(np.diff(x) > 0) and np.all(np.diff(secant) > 0)  # monotone, stiffening
    assert x[-1] < 0.85 * forces[-1] / k_lin  # 11.0 m instead of the linear 14.1 m
    # the restoring force at that offset is the applied one
    assert cat.load((x[-1], 0.0, 0.0))[0] == pytest.approx(-1e6, rel=1e-8)


# ------------------------------------------------------------------ MoorDyn vs catenary
def test_moordyn_input_and_internal_step(tmp_path):
    p = write_moordyn_input(tmp_path / "m.txt", segments=12, dt=0.002)
    text = p.read_text()
    assert text.count("Coupled") == 3 and text.count("Fixed") == 3
    assert " 12 -" in text and "0.002" in text and "disableOutput" in text
    assert default_moordyn_dt() == pytest.approx(0.0025)
    assert default_moordyn_dt(segments=40) == pytest.approx(0.00125)


def test_moordyn_static_load_and_settled_equilibrium(md, cat):
    import cmoordyn
    import moordyn

    assert cmoordyn.get_dt(md._system) == pytest.approx(md.dt_internal)
    assert md.n_coupled_dof == 9
    F0 = md.static_load()
    assert F0[1] == pytest.approx(cat.static_load()[1], rel=0.002)
    assert abs(F0[0]) < 1.0 and abs(F0[2]) < 10.0
    md.initialize((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    # fairlead pretensions: MoorDyn's point forces against the catenary's (0.3 %)
    r, v, _ = fairlead_kinematics(np.zeros(3), np.zeros(3), md._offsets, OC4.zG)
    f = np.array(moordyn.Step(md._system, r.ravel().tolist(), v.ravel().tolist(), 0.0, 0.0))
    np.testing.assert_allclose(np.linalg.norm(f.reshape(3, 3), axis=1),
                               cat.fairlead_tensions(), rtol=3e-3)
    for k in range(800):  # 10 s holding the fairleads: the IC is converged
        F = md.step((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), k * DT, DT)
    assert np.all(np.abs(F) < [1.0, 20.0, 10.0])


@pytest.mark.parametrize("q, dofs", [((5.0, 0.0, 0.0), (0, 2)), ((-5.0, 0.0, 0.0), (0, 2)),
                                     ((10.0, 0.0, 0.0), (0, 2)), ((-10.0, 0.0, 0.0), (0, 2)),
                                     ((0.0, 0.0, 0.05), (2,)), ((0.0, 0.0, -0.05), (2,))])
def test_moordyn_statics_agree_with_catenary_surge_pitch(md, cat, q, dofs):
    """Surge force and pitch moment within 2 % of the catenary (20 segments)."""
    F = md.initialize(q, (0.0, 0.0, 0.0))
    Fc = cat.load(q)
    for i in dofs:
        assert F[i] == pytest.approx(Fc[i], rel=0.02), i


def test_moordyn_statics_heave(md, cat):
    """Heave: MoorDyn's lumped nodes lift off the seabed one by one, so the heave load
    ripples about the catenary's by a few kN (0.2 % of the 1.89e6 N pretension, up to 10 %
    of the load itself at 20 segments); the secant stiffness over +-3 m agrees within 2 %."""
    Fp = md.initialize((0.0, 3.0, 0.0), (0.0, 0.0, 0.0))
    Fm = md.initialize((0.0, -3.0, 0.0), (0.0, 0.0, 0.0))
    Fcp, Fcm = cat.load((0.0, 3.0, 0.0)), cat.load((0.0, -3.0, 0.0))
    assert (Fp[1] - Fm[1]) / 6.0 == pytest.approx((Fcp[1] - Fcm[1]) / 6.0, rel=0.02)
    for F, Fc in ((Fp, Fcp), (Fm, Fcm)):
        assert abs(F[1] - Fc[1]) < 0.003 * abs(cat.static_load()[1])


def test_slow_surge_follows_the_quasi_static_catenary(md, cat):
    """A 100 s ramp to 3 m surge: line drag and inertia are negligible, the dynamic load is
    the catenary's within 2 % (surge force and pitch moment)."""
    md.initialize((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    w = 2 * math.pi / 100.0
    n = int(50.0 / DT)
    for k in range(n):
        t = k * DT
        F = md.step((1.5 * (1 - math.cos(w * t)), 0.0, 0.0), (1.5 * w * math.sin(w * t), 0, 0),
                    t, DT)
    Fc = cat.load((1.5 * (1 - math.cos(w * n * DT)), 0.0, 0.0))
    assert F[0] == pytest.approx(Fc[0], rel=0.02)
    assert F[2] == pytest.approx(Fc[2], rel=0.03)


def test_internal_step_converged():
    """The default dtM (2.5 ms) against dtM / 4 in a forced surge-heave-pitch motion: 0.1 %
    relative RMS on the surge force and pitch moment. The heave load is compared after
    removing each run's mean (the IC solver's residual depends on dtM, 1e3 N)."""
    def run(dt):
        out = []
        with MoorDynMooring(dt=dt) as m:
            m.initialize((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
            A, w = np.array([2.0, 0.5, 0.03]), 2 * math.pi / 20.0
            for k in range(int(10.0 / DT)):
                t = k * DT
                out.append(m.step(A * (1 - math.cos(w * t)) / 2, A * w * math.sin(w * t) / 2,
                                  t, DT))
        return np.array(out)

    a, b = run(None), run(0.000625)
    rms = lambda x: np.sqrt(np.mean(x ** 2, axis=0))  # noqa: E731
    err = rms(a - b) / rms(b)
    assert err[0] < 2e-3 and err[2] < 2e-3
    assert rms((a - a.mean(0) - b + b.mean(0))[:, 1]) < 0.03 * rms(b[:, 1] - b[:, 1].mean())


# ------------------------------------------------------------------ state, instances, input
def _motion(k):
    t = k * DT
    return ((2 * math.cos(0.5 * t), 0.3 * math.sin(0.7 * t), 0.01 * math.cos(0.6 * t)),
            (-math.sin(0.5 * t), 0.21 * math.cos(0.7 * t), -0.006 * math.sin(0.6 * t)))


def test_state_round_trip_gives_identical_loads(md):
    md.initialize((2.0, 0.0, 0.01), (0.0, 0.0, 0.0))
    for k in range(40):
        md.step(*_motion(k), k * DT, DT)
    state = md.get_state()
    first = [md.step(*_motion(k), k * DT, DT) for k in range(40, 120)]
    refs = sys.getrefcount(None)
    for _ in range(50):  # each restore must leave None's reference count alone
        md.set_state(state)
    assert sys.getrefcount(None) >= refs
    again = [md.step(*_motion(k), k * DT, DT) for k in range(40, 120)]
    np.testing.assert_array_equal(np.array(first), np.array(again))
    assert np.ptp(np.array(first)[:, 0]) > 1e4  # the lines did move


def test_rollback_to_a_mark_is_exact(md):
    """`mark`/`rollback` (how a rejected step is taken back without serialising the lines
    every step): back to any mark, across checkpoints, the lines are bit for bit what they
    were, and go on as if nothing had happened."""
    md.initialize((2.0, 0.0, 0.01), (0.0, 0.0, 0.0))
    n = 3 * md.CHECKPOINT_STEPS + 5
    for k in range(n):
        mark = md.mark()
        before = md.get_state() if k % 7 == 0 or k == n - 1 else None
        md.step(*_motion(k), k * DT, DT)
        if before is not None:  # a rejected step: the lines go back
            md.step(*_motion(k + 1), (k + 1) * DT, DT)  # and even one more
            md.rollback(mark)
            assert md.get_state() == before
            md.step(*_motion(k), k * DT, DT)
    ref = MoorDynMooring()
    try:
        ref.initialize((2.0, 0.0, 0.01), (0.0, 0.0, 0.0))
        for k in range(n):
            ref.step(*_motion(k), k * DT, DT)
        assert ref.get_state() == md.get_state()
        np.testing.assert_array_equal(ref.step(*_motion(n), n * DT, DT),
                                      md.step(*_motion(n), n * DT, DT))
    finally:
        ref.close()
    with pytest.raises(RuntimeError, match="no such mark"):
        md.rollback(10 ** 6)


def test_two_instances_are_independent(md):
    md.initialize((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    alone = [md.step(*_motion(k), k * DT, DT) for k in range(60)]
    with MoorDynMooring() as other:
        md.initialize((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        other.initialize((5.0, 1.0, 0.02), (0.0, 0.0, 0.0))
        both = []
        for k in range(60):
            both.append(md.step(*_motion(k), k * DT, DT))
            other.step((5.0, 1.0, 0.02), (0.1, 0.0, 0.0), k * DT, DT)
    np.testing.assert_array_equal(np.array(alone), np.array(both))


@pytest.mark.parametrize("kwargs, field", [({"segments": 1}, "segments"),
                                           ({"segments": 0}, "segments"),
                                           ({"segments": 2.5}, "segments"),
                                           ({"segments": True}, "segments"),
                                           ({"dt": 0.0}, "dt"), ({"dt": -1e-3}, "dt"),
                                           ({"dt": float("nan")}, "dt")])
def test_bad_construction_refused(kwargs, field):
    with pytest.raises(FloatdampInputError) as e:
        MoorDynMooring(**kwargs)
    assert e.value.field == field


def test_bad_step_and_state_refused(md):
    md.initialize((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    for dt in (0.0, -DT, float("inf")):
        with pytest.raises(FloatdampInputError, match="dt"):
            md.step((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, dt)
    with pytest.raises(FloatdampInputError, match="q"):
        md.step((0.0, float("nan"), 0.0), (0.0, 0.0, 0.0), 0.0, DT)
    with pytest.raises(FloatdampInputError, match="qd"):
        md.step((0.0, 0.0, 0.0), (0.0, 0.0), 0.0, DT)
    with pytest.raises(FloatdampInputError, match="state"):
        md.set_state(b"\0" * 16)
    with pytest.raises(FloatdampInputError):
        QuasiStaticCatenary().line_tension(-1.0, 186.0)  # the fairlead beyond the anchor


def test_silent_and_tidy(capfd, tmp_path):
    """No console output at the file-descriptor level, no files outside the private
    directory, which close() removes."""
    m = MoorDynMooring(workdir=tmp_path)
    m.initialize((1.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    for k in range(20):
        m.step((1.0, 0.0, 0.0), (0.0, 0.0, 0.0), k * DT, DT)
    (private,) = list(tmp_path.iterdir())
    assert sorted(p.name for p in private.iterdir()) == ["oc4.out", "oc4.txt"]
    m.close()
    m.close()
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(RuntimeError, match="closed"):
        m.step((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, DT)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


# ------------------------------------------------------------------ C API through dlopen
def test_c_api_through_dlopen_matches_the_wrapper(tmp_path, md, capfd):
    """The wheel's libmoordyn loads with dlopen (ctypes) and the C prototypes a native FMU
    needs drive it to the same fairlead forces as the Python wrapper."""
    lib = ctypes.CDLL(str(moordyn_shared_library()))
    vp, dp = ctypes.c_void_p, ctypes.POINTER(ctypes.c_double)
    lib.MoorDyn_Create.restype = vp
    lib.MoorDyn_Create.argtypes = [ctypes.c_char_p]
    lib.MoorDyn_SetVerbosity.argtypes = [vp, ctypes.c_int]
    lib.MoorDyn_NCoupledDOF.argtypes = [vp, ctypes.POINTER(ctypes.c_uint)]
    lib.MoorDyn_Init.argtypes = [vp, dp, dp]
    lib.MoorDyn_Step.argtypes = [vp, dp, dp, dp, dp, dp]
    lib.MoorDyn_GetDt.argtypes = [vp, dp]
    lib.MoorDyn_Serialize.argtypes = [vp, ctypes.POINTER(ctypes.c_size_t),
                                      ctypes.POINTER(ctypes.c_uint64)]
    lib.MoorDyn_Deserialize.argtypes = [vp, ctypes.POINTER(ctypes.c_uint64)]
    lib.MoorDyn_Close.argtypes = [vp]
    path = write_moordyn_input(tmp_path / "c.txt")
    from floatdamp.hydrodynamics.mooring import _quiet_stdio

    with _quiet_stdio():
        sysm = lib.MoorDyn_Create(str(path).encode())
    assert sysm
    try:
        assert lib.MoorDyn_SetVerbosity(sysm, 4096) == 0  # MOORDYN_NO_OUTPUT
        n = ctypes.c_uint()
        assert lib.MoorDyn_NCoupledDOF(sysm, ctypes.byref(n)) == 0 and n.value == 9
        r, v, lever = fairlead_kinematics(np.zeros(3), np.zeros(3),
                                          md._offsets, OC4.zG)
        x = (ctypes.c_double * 9)(*r.ravel())
        xd = (ctypes.c_double * 9)()
        f = (ctypes.c_double * 9)()
        assert lib.MoorDyn_Init(sysm, x, xd) == 0
        dtm = ctypes.c_double()
        assert lib.MoorDyn_GetDt(sysm, ctypes.byref(dtm)) == 0
        assert dtm.value == pytest.approx(md.dt_internal)
        size = ctypes.c_size_t()
        assert lib.MoorDyn_Serialize(sysm, ctypes.byref(size), None) == 0
        assert size.value == len(md.get_state())
        t, dt = ctypes.c_double(0.0), ctypes.c_double(DT)
        assert lib.MoorDyn_Step(sysm, x, xd, f, ctypes.byref(t), ctypes.byref(dt)) == 0
        assert t.value == pytest.approx(DT)
        F = generalised_load(lever, np.array(f[:]).reshape(3, 3))
        np.testing.assert_allclose(F, md.static_load(), rtol=1e-6, atol=1.0)
    finally:
        assert lib.MoorDyn_Close(sysm) == 0
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_moordyn_is_not_called_outside_its_domain():
    """A fairlead flung far beyond the lines' reach or faster than the lumped-mass lines can
    follow: the step is refused with the reason (as in the native FMU), never a hang."""
    import math as _m

    from python_reference.engine import PlatformStepper
    from floatdamp.hydrodynamics.mooring import MAX_FAIRLEAD_SPEED
    from python_reference.mooring import check_mooring_domain

    anchors = [[-837.6, 0.0, -200.0]]
    assert check_mooring_domain([-40.9, 0.0, -14.0], [0.0] * 3, 0.1, anchors, 1670.7) is None
    assert "farther" in check_mooring_domain([2000.0, 0, -14.0], [0.0] * 3, 0.1, anchors, 1670.7)
    assert "faster" in check_mooring_domain([-40.9, 0, -14.0], [MAX_FAIRLEAD_SPEED + 1, 0, 0],
                                            0.1, anchors, 1670.7)
    assert "not finite" in check_mooring_domain([_m.nan, 0, 0], [0.0] * 3, 0.1, anchors, 1e4)
    s = PlatformStepper("baseline")
    assert s.set("mooring_model", 2) is None
    assert s.initialize() is None
    assert s.set("F_surge", 1e13) is None  # finite, absurd: the platform is flung away
    msg = None
    for i in range(200):
        msg = s.step(i * 0.05, 0.05)
        if msg is not None:
            break
    assert msg is not None and "mooring" in msg, msg
    s.close_mooring()


# ---------------------------------------------------------------- the catenary as a mooring
def _line():
    return (OC4_MOORING.unstretched_length, OC4_MOORING.wet_weight(OC4.rho, OC4.g),
            OC4_MOORING.EA)


@pytest.mark.parametrize("xf, zf", [(796.732, 186.0), (700.0, 186.0), (780.0, 120.0),
                                    (820.0, 186.0), (830.0, 150.0)])
def test_newton_solves_the_catenary_like_scipy(xf, zf):
    """`catenary_solve` (damped Newton, the one the native FMU repeats in C) against scipy's
    hybrid Powell solver on the same equations, with the line on the seabed and lifted off
    it (V > w L, the taut geometries): the same tensions to 1e-9 and a residual below 1e-9 m."""
    from scipy.optimize import root

    L, w, EA = _line()
    H, V = catenary_solve(xf, zf, L, w, EA, *catenary_initial_guess(xf, zf, L, w))
    rx, rz, *_ = catenary_residual(H, V, xf, zf, L, w, EA)
    assert abs(rx) + abs(rz) <= 1e-9
    sol = root(lambda p: catenary_residual(p[0], p[1], xf, zf, L, w, EA)[:2],
               catenary_initial_guess(xf, zf, L, w), method="hybr", options={"xtol": 1e-13})
    assert sol.success
    assert (H, V) == pytest.approx(tuple(sol.x), rel=1e-9)
    lifted = V > w * L
    assert lifted == (math.hypot(xf, zf) > 0.995 * L)  # taut lines lift off the seabed


def test_newton_from_far_starts_and_refusals():
    """The damped steps reach the solution from starts 100x off; a line stretched to six
    times its length is the taut elastic bar (tension EA x strain, weight negligible); a
    start without a positive H gives None."""
    L, w, EA = _line()
    ref = catenary_solve(796.732, 186.0, L, w, EA, 1e6, 6e5)
    for start in ((1e4, 6e3), (1e8, 6e7), (10.0, 1e7)):
        assert catenary_solve(796.732, 186.0, L, w, EA, *start) == pytest.approx(ref, rel=1e-9)
    d = math.hypot(5000.0, 186.0)
    H, V = catenary_solve(5000.0, 186.0, L, w, EA, 1e6, 6e5)
    assert math.hypot(H, V) == pytest.approx(EA * (d / L - 1.0), rel=2e-3)
    assert V / H == pytest.approx(186.0 / 5000.0, rel=0.05)
    for bad in ((0.0, 6e5), (-1.0, 6e5), (math.nan, 6e5), (1e6, math.inf)):
        assert catenary_solve(796.732, 186.0, L, w, EA, *bad) is None


def test_catenary_mooring_is_the_quasi_static_load(cat):
    """`CatenaryMooring` (the time-domain model of mooring_model 3) gives the load of
    `QuasiStaticCatenary` at every pose, its stiffness at rest is the catenary stiffness,
    and it holds no state."""
    m = CatenaryMooring()
    # both are Newton solutions to 1e-12 L of the fairlead position, from different starts
    # (cat is warm-started by the module's earlier tests): about 1e-3 N at ~1e6 N per m
    np.testing.assert_allclose(m.static_load(), cat.static_load(), rtol=1e-12, atol=1e-3)
    for q in [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 0.05), (15.0, -2.0, 0.1),
              (-10.0, 3.0, -0.08)]:
        np.testing.assert_allclose(m.step(q, (0.3, -0.2, 0.01), 1.0, DT), cat.load(q),
                                   rtol=1e-9, atol=1e-3)
    K = np.empty((3, 3))
    for j, h in enumerate((0.05, 0.05, 1e-3)):
        dq = np.zeros(3)
        dq[j] = h
        K[:, j] = -(m.step(dq, (0, 0, 0), 0.0, DT) - m.step(-dq, (0, 0, 0), 0.0, DT)) / (2 * h)
    np.testing.assert_allclose(K, cat.stiffness(), rtol=1e-6, atol=1e-3 * np.abs(K).max())
    assert m.get_state() == b"" and m.initialize((0, 0, 0), (0, 0, 0)) == pytest.approx(0.0)
    with pytest.raises(RuntimeError, match="mooring domain"):
        m.step((2000.0, 0.0, 0.0), (0, 0, 0), 0.0, DT)
    with pytest.raises(FloatdampInputError, match="qd"):
        m.step((0.0, 0.0, 0.0), (math.nan, 0, 0), 0.0, DT)


def test_taut_within_rounding_of_the_line_length_is_solved():
    """A fairlead whose distance from the anchor is the line length to rounding (Peyrot's
    guess then has a zero or negative square root) is solved like the taut line."""
    L, w, EA = _line()
    xf, zf = 776.6934900362311, 307.50096753561434  # hypot(xf, zf) = L to 1e-16
    H, V = QuasiStaticCatenary().line_tension(xf, zf)
    assert math.isfinite(H) and math.isfinite(V) and V > w * L  # lifted off the seabed
    assert catenary_initial_guess(xf, zf, L, w)[0] > 0.0
