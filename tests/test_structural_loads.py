"""Structural loads of the platform FMUs (issue 18 item 3): the tower-base bending moment and
the fairlead tension of each mooring line, Python and native alike."""
import math

import numpy as np
import pytest
from scipy.optimize import fsolve

from conftest import FMU_NAMES, ReferenceRunner, initialised, stepped_outputs
from floatdamp.harness.evaluation.fmu_runner import FMURunner
from python_reference.engine import PlatformStepper
from python_reference.simulate import acceleration
from floatdamp.hydrodynamics.mooring import OC4_MOORING
from python_reference.mooring import CatenaryMooring
from floatdamp.platform import (OC4, RNA_MASSES, TOWER_BASE_HEIGHT, TOWER_DIAMETER,
                                TOWER_MASS, TOWER_TOP_HEIGHT, TOWER_WALL)

LOADS = ("tower_base_moment", "fairlead_tension_1", "fairlead_tension_2", "fairlead_tension_3")
THRUST = 7.0e5  # N, about the NREL 5 MW's rated thrust


def outputs_at_start(runner, values, names):
    """The outputs right after initialisation (t = 0, no step)."""
    s = initialised(runner, values)
    out = np.array(s.getReal([runner.vr[n] for n in names]))
    s.reset()
    return out


run = stepped_outputs  # (n, len(names)) outputs after each of n steps of dt


@pytest.fixture(scope="module")
def native_base(native_dir):
    with FMURunner(native_dir / f"{FMU_NAMES['baseline']}.fmu", "loads_native") as r:
        yield r


def static_pose(f_hub):
    """The platform's static pose under a constant hub thrust on the catenary lines:
    the baseline model's accelerations are zero there (exact nonlinear model)."""
    e = PlatformStepper("baseline")
    e.set("mooring_model", 3)
    assert e.initialize(0.0) is None
    model, cat = e.model, CatenaryMooring(OC4, OC4_MOORING)
    n = model.n

    def acc(q):
        y = np.zeros(2 * n)
        y[:3] = q
        u = np.asarray(OC4.hub_load(f_hub, q[2])) + cat.step(q, (0.0, 0.0, 0.0), 0.0, 0.0)
        return acceleration(model, y, u)[:3]

    q = fsolve(acc, np.zeros(3), xtol=1e-14)
    assert np.abs(acc(q)).max() < 1e-12
    return q


def tower_moment_by_hand(f_hub, theta):
    """Thrust x lever plus the weight moment of the tilted rotor-nacelle assembly and tower
    about the tower base, from the data (the tower's CM by integrating its taper)."""
    h = np.linspace(0.0, TOWER_TOP_HEIGHT - TOWER_BASE_HEIGHT, 400001)
    d = np.interp(h, [h[0], h[-1]], TOWER_DIAMETER)
    t = np.interp(h, [h[0], h[-1]], TOWER_WALL)
    mu = (d - t) * t
    z_cm = np.trapezoid(mu * h, h) / np.trapezoid(mu, h)  # above the base
    c, s = math.cos(theta), math.sin(theta)
    g = OC4.g
    moment = f_hub * (OC4.hub_height - TOWER_BASE_HEIGHT) * c  # horizontal thrust at the hub
    moment += TOWER_MASS * g * z_cm * s  # the tower's weight, its CM off the base by z s
    for _, m, x, z, _ in RNA_MASSES:  # each RNA mass at (x, z - 10) from the base, tilted
        moment += m * g * (x * c + (z - TOWER_BASE_HEIGHT) * s)
    return moment


def test_tower_base_moment_static_equals_thrust_and_weight_by_hand(native_base):
    """At the static pose under constant thrust (catenary lines) the tower-base moment is
    thrust x lever plus the weight moment of the tilted RNA and tower, to 1e-6; at rest
    without thrust it is the rotor's overhang weight alone (negative: it hangs upwind)."""
    q = static_pose(THRUST)
    assert 0.02 < q[2] < 0.1  # a real tilt: 2-6 deg
    values = {"mooring_model": 3, "x1_0": q[0], "z1_0": q[1], "theta1_0": q[2],
              "F_hub": THRUST}
    # one step, so the lines' load is held (outputs at t = 0 have no held load yet)
    native = run(native_base, values, 1, 0.01, ["tower_base_moment"])[0, 0]
    e = PlatformStepper("baseline")
    for k, v in values.items():
        assert e.set(k, v) is None
    assert e.initialize(0.0) is None and e.step(0.0, 0.01) is None
    python = e.outputs[e.output_names.index("tower_base_moment")]
    hand = tower_moment_by_hand(THRUST, q[2])
    assert native == pytest.approx(hand, rel=1e-6)
    assert python == pytest.approx(hand, rel=1e-6)
    # the weight moment is a real part of it here (not lost in the 1e-6)
    assert abs(hand - THRUST * (OC4.hub_height - TOWER_BASE_HEIGHT) * math.cos(q[2])) > 1e-2 * hand
    rest = outputs_at_start(native_base, {}, ["tower_base_moment"])[0]
    assert rest == pytest.approx(tower_moment_by_hand(0.0, 0.0), rel=1e-9)
    assert rest < 0


def test_tower_base_moment_inertia_matches_point_mass_sum():
    """In a pitch decay with waves the moment equals a brute-force sum over 2,000 tower
    point masses and the RNA masses of (weight - m a) moments about the base, the
    accelerations from finite differences of the FMU's velocity outputs (1e-3 of the
    moment's range: the differencing error); a sign error of any inertia term fails."""
    e = PlatformStepper("baseline")
    for k, v in {"mooring_model": 3, "theta1_0": 0.08, "wave_model": 2, "wave_height": 6.0,
                 "wave_period": 10.0}.items():
        assert e.set(k, v) is None
    assert e.initialize(0.0) is None
    dt, names = 0.01, ("surge", "heave", "pitch", "surge_velocity", "heave_velocity",
                       "pitch_velocity", "tower_base_moment")
    idx = [e.output_names.index(n) for n in names]
    rows = []
    for i in range(1500):
        assert e.step(i * dt, dt) is None
        rows.append([e.outputs[j] for j in idx])
    y = np.array(rows)
    acc = (y[2:, 3:6] - y[:-2, 3:6]) / (2 * dt)
    q, qd, fmu = y[1:-1, :3], y[1:-1, 3:6], y[1:-1, 6]
    # point masses, body frame from the CG: (mass, X, Z, own pitch inertia)
    L = TOWER_TOP_HEIGHT - TOWER_BASE_HEIGHT
    h = (np.arange(2000) + 0.5) * L / 2000
    mu = (np.interp(h, [0, L], TOWER_DIAMETER) - np.interp(h, [0, L], TOWER_WALL)) * np.interp(
        h, [0, L], TOWER_WALL)
    pts = [(TOWER_MASS * w / mu.sum(), 0.0, TOWER_BASE_HEIGHT + hi - OC4.zG, 0.0)
           for w, hi in zip(mu, h)]
    pts += [(m, x, z - OC4.zG, J) for _, m, x, z, J in RNA_MASSES]
    zb = TOWER_BASE_HEIGHT - OC4.zG
    th, thd, thdd = q[:, 2], qd[:, 2], acc[:, 2]
    c, s = np.cos(th), np.sin(th)
    hand = (OC4.hub_height - TOWER_BASE_HEIGHT) * c * 0.0  # no thrust
    for m, X, Z, J in pts:
        dx, dz = X * c + (Z - zb) * s, -X * s + (Z - zb) * c  # from the base, inertial axes
        # acceleration of the point: CG's plus rotation (alpha x r - omega^2 r)
        rx, rz = X * c + Z * s, -X * s + Z * c
        ax = acc[:, 0] + thdd * rz - thd ** 2 * rx
        az = acc[:, 1] - thdd * rx - thd ** 2 * rz
        fx, fz = -m * ax, -m * (OC4.g + az)  # weight and d'Alembert force
        hand = hand + dz * fx - dx * fz - J * thdd
    span = fmu.max() - fmu.min()
    assert span > 1e7  # a real dynamic load
    assert np.abs(fmu - hand).max() < 1e-3 * span


def rest_tensions():
    return [math.hypot(*hv) for hv in CatenaryMooring(OC4, OC4_MOORING).rest_tensions]


@pytest.mark.parametrize("kind", ["native", "python"])
def test_fairlead_tensions_at_rest_are_the_catenary_pretensions(native_base, kind):
    """At rest the catenary lines' outputs are each line's pretension sqrt(H^2 + V^2) of
    the mooring module (1e-12), MoorDyn's within 0.3 % (its lumped-mass lines: 0.14 %
    measured); still after 10 s of still water; linear and no mooring give 0."""
    expect = rest_tensions()
    assert expect[0] == pytest.approx(1.1054e6, rel=1e-3)
    names = list(LOADS[1:])

    def get(values, steps=0):
        if kind == "native":
            return (outputs_at_start(native_base, values, names) if steps == 0 else
                    run(native_base, values, steps, 0.05, names)[-1])
        e = PlatformStepper("baseline")
        for k, v in values.items():
            assert e.set(k, v) is None
        assert e.initialize(0.0) is None
        for i in range(steps):
            assert e.step(i * 0.05, 0.05) is None
        return np.array([e.outputs[e.output_names.index(n)] for n in names])

    np.testing.assert_allclose(get({"mooring_model": 3}), expect, rtol=1e-12)
    np.testing.assert_allclose(get({"mooring_model": 3}, 200), expect, rtol=1e-9)
    np.testing.assert_allclose(get({"mooring_model": 2}), expect, rtol=3e-3)
    np.testing.assert_allclose(get({"mooring_model": 2}, 200), expect, rtol=3e-3)
    for mm in (0, 1):
        assert list(get({"mooring_model": mm}, 2)) == [0.0, 0.0, 0.0]


def test_fairlead_numbering_line_1_is_upwind(native_base):
    """Surged 8 m downwind the upwind line 1 pulls harder, lines 2 and 3 (the downwind
    pair, +-60 deg) slacken and stay equal (symmetry about the x-z plane)."""
    for mm in (2, 3):
        t = outputs_at_start(native_base, {"mooring_model": mm, "x1_0": 8.0}, list(LOADS[1:]))
        t0 = rest_tensions()[0]
        assert t[0] > 1.05 * t0 and t[1] < 0.97 * t0
        assert t[1] == pytest.approx(t[2], rel=1e-9)


@pytest.mark.parametrize("mooring", [2, 3])
def test_python_reference_and_native_loads_agree(native_dir, mooring):
    """A pitch decay in JONSWAP waves under thrust, the native FMU and the Python reference
    (PlatformStepper): every structural load within 1e-9 of its range (MoorDyn lines and
    catenary lines)."""
    values = {"mooring_model": mooring, "theta1_0": 0.06, "wave_model": 2,
              "wave_height": 5.0, "wave_period": 11.0, "F_hub": 4e5}
    names = list(LOADS) + ["damper_force_2", "damper_force_3", "pitch"]
    out = {}
    with FMURunner(native_dir / f"{FMU_NAMES['tid']}.fmu", "loads_native") as r:
        out["native"] = run(r, values, 150, 0.05, names)
    with ReferenceRunner("tid") as r:
        out["python"] = run(r, values, 150, 0.05, names)
    scale = np.abs(out["python"]).max(axis=0)
    assert np.all(scale > 0)
    err = np.abs(out["native"] - out["python"]).max(axis=0) / scale
    assert err.max() < 1e-9, dict(zip(names, err))
    assert np.all(np.isfinite(out["native"]))


@pytest.mark.parametrize("kind", ["native", "python"])
def test_moordyn_messages_reach_the_logger(native_dir, fmu_dir, kind):
    """MoorDyn's banner, captured while the lines are built, is logged as information."""
    folder = native_dir if kind == "native" else fmu_dir
    with FMURunner(folder / f"{FMU_NAMES['baseline']}.fmu", f"md_log_{kind}") as r:
        r.messages.clear()
        outputs_at_start(r, {"mooring_model": 2}, ["fairlead_tension_1"])
        assert any("MoorDyn:" in m and "MoorDyn (v2" in m for m in r.messages), r.messages


@pytest.mark.parametrize("kind", ["native", "python"])
def test_moordyn_tensions_follow_fmu_states(native_dir, fmu_dir, kind):
    """An FMU state restored gives back its fairlead tensions (MoorDyn's come with the
    state, not from the lines' last step), and stepping on repeats the same loads."""
    folder = native_dir if kind == "native" else fmu_dir
    names = list(LOADS)
    with FMURunner(folder / f"{FMU_NAMES['baseline']}.fmu", f"md_state_{kind}") as r:
        s = r.slave
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        r.set_values({"mooring_model": 2, "theta1_0": 0.05})
        s.exitInitializationMode()
        vrs = [r.vr[n] for n in names]
        for i in range(40):
            s.doStep(i * 0.05, 0.05)
        saved, state = np.array(s.getReal(vrs)), s.getFMUstate()
        later = []
        for i in range(40, 80):
            s.doStep(i * 0.05, 0.05)
            later.append(s.getReal(vrs))
        assert np.abs(np.array(later[-1]) - saved).max() > 1e3  # the lines moved on
        s.setFMUstate(state)
        assert list(s.getReal(vrs)) == list(saved)
        again = []
        for i in range(40, 80):
            s.doStep(i * 0.05, 0.05)
            again.append(s.getReal(vrs))
        assert again == later
        s.freeFMUstate(state)
