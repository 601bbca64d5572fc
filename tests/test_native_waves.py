"""Native C FMUs in waves: the sea, its load and its kinematics against the Python engine.

The native FMU rebuilds the sea of floatdamp.hydrodynamics.waves in C (SplitMix64 draws,
JONSWAP amplitudes, the dispersion relation, the excitation interpolated from the data and
moved to the CG, the Airy water velocity at the drag points) and steps it as
:class:`python_reference.engine.PlatformStepper` does (the wave load held at sub-step
mid-points, sub-steps of at most WAVE_SUBSTEP, the water velocity in the held drag). The
reference here is the PlatformStepper itself, fed the same parameters; nothing is shared
at run time, so agreement tests the C sea and stepping.

The hydrodynamic data: the shipped dataset, whose excitation the FMUs need for any sea that
is not still water: every test that steps a sea fails while the data has none (the
refusals and the data-without-excitation test hold either way). For development the
environment variable FLOATDAMP_TEST_WAVE_HYDRO names another dataset with the excitation
(the FMUs are then built from it here).

Durations: the Python reference needs about 15 ms per sub-step with drag in a JONSWAP sea
(522 drag points x 256 components), so the drag cases are 10 to 20 s long.
"""
import math
import os

import numpy as np
import pytest

from conftest import FMU_NAMES, initialised
from floatdamp.harness.evaluation.fmu_runner import FMURunner
from test_native import refused, simulate_with

from floatdamp.engine.schedule import WAVE_SUBSTEP

from python_reference.engine import PlatformStepper
from floatdamp.hydrodynamics.hydro import HydroTable, as_table

HYDRO = os.environ.get("FLOATDAMP_TEST_WAVE_HYDRO") or None  # None: the shipped dataset
TOL = 1e-9  # relative to each output's largest magnitude (measured: about 1e-13)
ETA_TOL = 1e-9  # m
REGULAR = {"wave_model": 1, "wave_height": 4.0, "wave_period": 10.0}
JONSWAP = {"wave_model": 2, "wave_height": 6.0, "wave_period": 10.0, "wave_gamma": 3.3,
           "wave_seed": 7}
OC4_DRAG = {"radiation_model": 1, "viscous_drag": True, "mooring_model": 1}
DAMPER = {"mass_ratio": 0.03, "k": 2.0e4}
OUTPUTS = ("surge", "heave", "pitch", "surge_velocity", "heave_velocity", "pitch_velocity",
           "hub_surge", "hub_velocity", "wave_elevation")
DAMPER_OUTPUTS = ("stroke_2", "stroke_3", "damper_force_2", "damper_force_4")


def outputs_of(config):
    return OUTPUTS + (DAMPER_OUTPUTS if config != "baseline" else ())


@pytest.fixture(scope="module")
def wave_dir(request, tmp_path_factory):
    """The native FMUs of HYDRO (the session's shipped-data build when it is the default)."""
    if HYDRO is None:
        return request.getfixturevalue("native_dir")
    from floatdamp.harness.fmus.native import build_native_all

    out = tmp_path_factory.mktemp("native_waves")
    build_native_all(out, hydro=HYDRO, progress=None)
    return out


@pytest.fixture(scope="module")
def runners(wave_dir):
    rs = {c: FMURunner(wave_dir / f"{n}.fmu", f"{c}_waves") for c, n in FMU_NAMES.items()}
    yield rs
    for r in rs.values():
        r.close()


def python_run(config, values, n, dt, outputs):
    """(n, len(outputs)) outputs of the PlatformStepper after each step."""
    p = PlatformStepper(config, HYDRO)
    for name, value in values.items():
        assert p.set(name, value) is None
    msg = p.initialize(0.0)
    assert msg is None, msg
    idx = [p.output_names.index(o) for o in outputs]
    out = np.empty((n, len(outputs)))
    for i in range(n):
        assert p.step(i * dt, dt) is None
        out[i] = [p.outputs[j] for j in idx]
    return out


def assert_agree(a, b, outputs, tol=TOL):
    for k, name in enumerate(outputs):
        if name == "wave_elevation":
            np.testing.assert_allclose(a[:, k], b[:, k], rtol=0, atol=ETA_TOL, err_msg=name)
        else:
            np.testing.assert_allclose(a[:, k], b[:, k], rtol=0,
                                       atol=tol * np.abs(b[:, k]).max(), err_msg=name)


# ---------------------------------------------------------------------- agreement
def test_an_hour_of_jonswap_waves_matches_python(runners):
    """One hour of a JONSWAP sea in 1 s communication steps (20 sub-steps each) on the
    linear path: the elevation to 1e-9 m, the motions to 1e-9 of their range; the record
    has its Hs (4 std of the elevation within 5 %) and moves the platform."""
    outs = ("surge", "heave", "pitch", "hub_velocity", "wave_elevation")
    values = {**JONSWAP, "mooring_model": 1}
    a = simulate_with(runners["baseline"], values, 3600, 1.0, outs)
    b = python_run("baseline", values, 3600, 1.0, outs)
    assert_agree(a, b, outs)
    assert 4.0 * a[:, 4].std() == pytest.approx(JONSWAP["wave_height"], rel=0.05)
    assert a[:, 1].std() > 0.05 and a[:, 2].std() > 1e-3  # heave (m) and pitch (rad) move


@pytest.mark.parametrize("config, values, dt, n", [
    ("tmd", REGULAR, 0.1, 600),
    ("tid", {**JONSWAP, "nonlinear": True}, 0.1, 300),
    ("baseline", {**REGULAR, **OC4_DRAG}, 0.0125, 800),
    ("tmd", {**JONSWAP, **OC4_DRAG, "ballast_compensation": True}, 0.1, 200),
    ("baseline", {**REGULAR, **OC4_DRAG, "zG": -6.0, "wave_period": 8.0}, 0.05, 300),
], ids=["tmd-regular-linear", "tid-jonswap-nonlinear", "baseline-regular-drag",
        "tmd-jonswap-drag", "baseline-regular-drag-other-zG"])
def test_response_matches_python(runners, config, values, dt, n):
    """Every output to 1e-9 of its range (measured: about 1e-14): the linear path's
    zero-order-hold sub-steps, the nonlinear path's DOPRI5 sub-steps and the drag in the
    waves' water velocity (steps shorter and longer than WAVE_SUBSTEP); with another CG
    height the excitation is moved to that CG and the drag points stay where they are."""
    values = {**values, **(DAMPER if config != "baseline" else {})}
    outs = outputs_of(config)
    a = simulate_with(runners[config], values, n, dt, outs)
    b = python_run(config, values, n, dt, outs)
    assert_agree(a, b, outs)
    assert np.abs(a[:, outs.index("heave")]).max() > 0.01  # the waves move it


def test_moordyn_in_waves_matches_python(runners):
    """MoorDyn lines stepped per wave sub-step (0.1 s steps, two sub-steps each), 10 s."""
    values = {**JONSWAP, **OC4_DRAG, "mooring_model": 2}
    outs = outputs_of("baseline")
    a = simulate_with(runners["baseline"], values, 100, 0.1, outs)
    b = python_run("baseline", values, 100, 0.1, outs)
    assert_agree(a, b, outs, tol=1e-8)


def python_steady_run(config, values, n, dt, outputs, t0):
    p = PlatformStepper(config, HYDRO)
    for name, value in values.items():
        assert p.set(name, value) is None
    assert p.initialize(t0) is None
    idx = [p.output_names.index(o) for o in outputs]
    out = np.empty((n, len(outputs)))
    for i in range(n):
        assert p.step(t0 + i * dt, dt) is None
        out[i] = [p.outputs[j] for j in idx]
    return p, out


@pytest.mark.parametrize("config, values", [
    ("baseline", {**JONSWAP, "mooring_model": 1}),
    ("tmd", {**JONSWAP, **OC4_DRAG, "ballast_compensation": True, **DAMPER}),
    ("tid", {**JONSWAP, "radiation_model": 1, "mooring_model": 3, **DAMPER}),
], ids=["linear", "drag-cummins", "catenary"])
def test_wave_steady_start_matches_python(runners, config, values):
    """wave_steady_start at a start time that is not 0: the state the native FMU solves for
    (its own complex solves) equals the Python engine's, so every output agrees to 1e-9."""
    values = {**values, "wave_steady_start": True}
    outs = outputs_of(config)
    a = simulate_with(runners[config], values, 50, 0.1, outs, t0=37.3)
    _, b = python_steady_run(config, values, 50, 0.1, outs, 37.3)
    assert_agree(a, b, outs)


def test_wave_steady_start_is_the_steady_state_of_the_linear_model():
    """On the linear model (linear mooring, no drag) the platform started in its steady wave
    response stays on it: surge, heave and pitch equal the frequency-domain record
    sum_j Re(x_j e^{i w_j t}) over 300 s to 1e-3 of their range (the load held at sub-step
    mid-points: about 2e-4). Started at rest the same sea kicks the surge mode (110 s) off
    that record by more than half its range."""
    values = {**JONSWAP, "mooring_model": 1, "radiation_model": 1}
    outs = ("surge", "heave", "pitch")
    n, dt, t0 = 3000, 0.1, 12.0
    t = t0 + dt * np.arange(1, n + 1)
    deviation = {}
    for steady in (True, False):
        p, got = python_steady_run("baseline", {**values, "wave_steady_start": steady}, n, dt,
                                   outs, t0)
        record = p.steady_wave_response(t)[:, :3]
        deviation[steady] = np.abs(got - record).max(axis=0) / np.ptp(record, axis=0)
    assert np.all(deviation[True] < 1e-3), deviation[True]
    assert deviation[False][0] > 0.5, deviation[False]


def test_the_water_velocity_enters_the_drag(runners):
    """The agreement with drag above is not that of two models ignoring the water velocity:
    the Python engine without it (its kinematics removed) moves otherwise by more than
    1000 x TOL, and the native FMU agrees with the engine with it. Still water with drag
    stays at rest."""
    values = {**JONSWAP, **OC4_DRAG}
    outs = ("heave", "pitch")
    p = PlatformStepper("baseline", HYDRO)
    for name, value in values.items():
        p.set(name, value)
    assert p.initialize(0.0) is None and p._kinematics is not None
    p._kinematics = None  # drag on the platform's own velocity only
    idx = [p.output_names.index(o) for o in outs]
    without = np.empty((100, 2))
    for i in range(100):
        assert p.step(i * 0.1, 0.1) is None
        without[i] = [p.outputs[j] for j in idx]
    a = simulate_with(runners["baseline"], values, 100, 0.1, outs)
    b = python_run("baseline", values, 100, 0.1, outs)
    assert_agree(a, b, outs)
    for k in range(2):
        assert np.abs(without[:, k] - b[:, k]).max() > 1e3 * TOL * np.abs(b[:, k]).max()
    still = simulate_with(runners["baseline"], {**OC4_DRAG, "wave_model": 0, "wave_height": 6.0},
                          200, 0.1, ("heave", "pitch", "wave_elevation"))
    assert np.abs(still).max() == 0.0


def test_regular_wave_elevation_is_a_cosine_with_its_crest_at_zero(runners):
    a = simulate_with(runners["tmd"], {**REGULAR, **DAMPER}, 200, 0.05, ("wave_elevation",))
    t = 0.05 * np.arange(1, 201)
    w = 2.0 * math.pi / REGULAR["wave_period"]
    np.testing.assert_allclose(a[:, 0], 0.5 * REGULAR["wave_height"] * np.cos(w * t),
                               rtol=0, atol=1e-12)


def test_a_new_sea_at_the_same_time_is_computed_anew(runners):
    """The wave load and the elevation are kept for the last time asked (a step's outputs
    and the hub load a host sets before the next step ask for the same time): reset and
    initialised again at t = 0 with the wave height doubled (same seed), the elevation at
    t = 0 doubles exactly, and so does the elevation read after ten steps and a hub load
    set at the same time."""
    r = runners["tmd"]

    def elevations(height, steps):
        s = initialised(r, {**JONSWAP, **DAMPER, "wave_height": height})
        for i in range(steps):
            s.doStep(i * 0.1, 0.1)
        before = s.getReal([r.vr["wave_elevation"], r.vr["tower_base_moment"]])
        s.setReal([r.vr["F_hub"]], [5.0e5])
        after = s.getReal([r.vr["wave_elevation"], r.vr["tower_base_moment"]])
        assert after[0] == before[0] and (steps == 0 or after[1] != before[1])
        return after[0]

    for steps in (0, 10):
        one = elevations(3.0, steps)
        assert abs(one) > 1e-3 and elevations(6.0, steps) == 2.0 * one


def test_substeps_follow_python(runners):
    """Communication steps of 0.05 s (one sub-step) and 0.05 s + 1e-12 (two), and a
    varying step: the sub-step count of PlatformStepper._substeps (ceil(h/0.05 - 1e-9))."""
    r = runners["baseline"]
    outs = ("heave", "pitch", "wave_elevation")
    for dt in (WAVE_SUBSTEP, WAVE_SUBSTEP + 1e-12, 0.137):
        a = simulate_with(r, {**REGULAR, "nonlinear": True}, 100, dt, outs)
        b = python_run("baseline", {**REGULAR, "nonlinear": True}, 100, dt, outs)
        assert_agree(a, b, outs)


# ---------------------------------------------------------------------- refusals
def _python_refusal(config, values):
    p = PlatformStepper(config, HYDRO)
    for name, value in values.items():
        msg = p.set(name, value)
        if msg is not None:
            return msg
    return p.initialize(0.0)


@pytest.mark.parametrize("values, field", [
    ({"wave_model": 2, "wave_height": 0.5, "wave_period": 3.0}, "wave_period"),
    ({"wave_model": 2, "wave_height": 12.0, "wave_period": 6.0}, "wave_height"),
    ({"wave_model": 1, "wave_height": 2.0, "wave_period": 2.0}, "wave_period"),
    ({"wave_model": 1, "wave_height": 20.0, "wave_period": 5.0}, "wave_height"),
    ({"wave_model": 2, "wave_height": 2.0, "wave_period": 150.0, "wave_gamma": 7.0},
     "wave_period"),
])
def test_seas_the_data_cannot_carry_are_refused_as_in_python(runners, values, field):
    """exitInitializationMode fails with the parameter's name and the allowed range of the
    Python engine's FloatdampInputError (the JONSWAP period range found by the same
    brentq); the instance stays in initialisation mode and accepts valid values. (These
    refusals come before the excitation is needed: they hold for data without it too.)"""
    r = runners["tmd"]
    py = _python_refusal("tmd", values)
    assert py is not None and py.startswith(field)
    allowed = py.split("is not allowed: expected ", 1)[1]
    s = r.slave
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    r.set_values(values)
    msg = refused(r, s.exitInitializationMode)
    assert "initialisation failed" in msg and f"{field} = " in msg
    assert allowed in msg, (msg, allowed)
    assert "initialisation mode" in refused(r, s.doStep, 0.0, 0.1)
    r.set_values({"wave_model": 0})  # still water: valid with any data
    s.exitInitializationMode()
    s.doStep(0.0, 0.1)
    s.reset()


def test_wave_model_out_of_range_is_refused_at_the_set(runners):
    r = runners["baseline"]
    s = r.slave
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    py = _python_refusal("baseline", {"wave_model": 3})
    assert "expected an integer from 0 to 2" in py
    msg = refused(r, s.setInteger, [r.vr["wave_model"]], [3])
    assert "wave_model" in msg and "an integer from 0 to 2" in msg
    assert "wave_model" in refused(r, s.exitInitializationMode)  # it holds a refused value
    s.setInteger([r.vr["wave_model"]], [2])
    assert "wave_height" in refused(r, s.setReal, [r.vr["wave_height"]], [-1.0])
    s.reset()


def test_data_without_excitation_refuse_waves_only(tmp_path):
    """A native FMU built from data without the wave excitation refuses a sea that is not
    still water by a message naming it (as the Python engine refuses it) and runs still
    water, zero wave height included."""
    from floatdamp.harness.fmus.native import build_native_fmu

    t = as_table(HYDRO)
    bare = HydroTable(t.omega, t.A, t.B, t.K, t.reference_point, t.attrs, t.A_inf, t.radiation)
    path = build_native_fmu("baseline", tmp_path, hydro=bare)
    py = PlatformStepper("baseline", bare)
    for name, value in JONSWAP.items():
        py.set(name, value)
    assert "wave excitation" in py.initialize(0.0)
    with FMURunner(path, "no_excitation") as r:
        s = r.slave
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        r.set_values(JONSWAP)
        msg = refused(r, s.exitInitializationMode)
        assert "wave excitation" in msg and "wave_model = 2" in msg
        r.set_values({"wave_height": 0.0})
        s.exitInitializationMode()
        s.doStep(0.0, 0.1)
        s.reset()
        y = simulate_with(r, {"wave_model": 1, "wave_height": 0.0, "z1_0": 1.0}, 50, 0.1,
                          ("heave", "wave_elevation"))
        assert np.abs(y[:, 0]).max() > 0.5 and np.all(y[:, 1] == 0.0)


# ---------------------------------------------------------------------- FMU states
def _start(r, values, n, dt):
    s = initialised(r, values)
    for i in range(n):
        s.doStep(i * dt, dt)
    return s


def _steps(r, t0, n, dt, names):
    s, vrs, out = r.slave, [r.vr[x] for x in names], []
    for i in range(n):
        s.doStep(t0 + i * dt, dt)
        out.append(s.getReal(vrs))
    return out


@pytest.mark.parametrize("values", [{**JONSWAP, **OC4_DRAG}, {**JONSWAP, "mooring_model": 1}],
                         ids=["drag", "linear"])
def test_state_restores_its_sea_in_an_instance_with_another(wave_dir, values):
    """The sea is not saved: it is rebuilt from the restored parameters. A state serialised
    at 5 s, restored in an instance initialised with another sea (another seed and
    height), continues bit for bit like the original, and so does the original after it
    went on. The outputs read right after a restore are those at the state (the platform's
    motions and, on the nonlinear path, all of them)."""
    a = FMURunner(wave_dir / "SemisubTMD.fmu", "tmd_state_a")
    b = FMURunner(wave_dir / "SemisubTMD.fmu", "tmd_state_b")
    try:
        values = {**values, **DAMPER}
        names = outputs_of("tmd")
        s = _start(a, values, 50, 0.1)
        at_state = s.getReal([a.vr[x] for x in names])
        blob = s.serializeFMUstate(s.getFMUstate())
        first = _steps(a, 5.0, 100, 0.1, names)
        sb = _start(b, {**values, "wave_seed": 99, "wave_height": 2.0}, 3, 0.1)
        sb.setFMUstate(sb.deSerializeFMUstate(blob))
        restored = sb.getReal([b.vr[x] for x in names])
        same = names if values.get("viscous_drag") else OUTPUTS
        assert [restored[names.index(x)] for x in same] == [at_state[names.index(x)]
                                                            for x in same]
        assert _steps(b, 5.0, 100, 0.1, names) == first
        s.setFMUstate(s.deSerializeFMUstate(blob))
        assert _steps(a, 5.0, 100, 0.1, names) == first
    finally:
        a.close()
        b.close()


def test_failed_step_in_waves_leaves_no_trace(wave_dir):
    """A step of several wave sub-steps that fails after MoorDyn advanced its lines is
    undone lines and all: the integration failing in the first sub-step (a locking damper,
    k = 1e20), and the mooring model refusing a fairlead speed above 100 m/s in a later one
    (F_surge = 1e10 N: five sub-steps of 0.05 s went through). The run then continues bit
    for bit like a twin that never tried it."""
    a = FMURunner(wave_dir / "SemisubTMD.fmu", "tmd_fail_a")
    b = FMURunner(wave_dir / "SemisubTMD.fmu", "tmd_fail_b")
    try:
        values = {**JONSWAP, **OC4_DRAG, "mooring_model": 2, "ballast_compensation": True,
                  **DAMPER}
        sa, sb = _start(a, values, 20, 0.1), _start(b, values, 20, 0.1)
        k, f = a.vr["k"], a.vr["F_surge"]
        sa.setReal([k], [1e20])
        assert "the nonlinear integration failed at t = 2 s" in refused(a, sa.doStep, 2.0, 1.0)
        sa.setReal([k], [DAMPER["k"]])
        sa.setReal([f], [1e10])
        msg = refused(a, sa.doStep, 2.0, 0.5)
        assert "mooring step failed at t = 2.25 s" in msg and "faster" in msg
        sa.setReal([f], [0.0])
        names = ("heave", "pitch", "surge", "damper_force_2", "wave_elevation")
        assert _steps(a, 2.0, 30, 0.1, names) == _steps(b, 2.0, 30, 0.1, names)
    finally:
        a.close()
        b.close()


def test_a_huge_step_in_waves_is_refused(runners):
    """A step beyond the FMU's bound (engine.schedule.MAX_STEP = 100 s, before the sub-step
    cap is reached) is refused at once; the instance steps on."""
    from floatdamp.engine.schedule import MAX_STEP

    r = runners["baseline"]
    s = _start(r, REGULAR, 0, 0.1)
    assert f"at most {MAX_STEP:g} s" in refused(r, s.doStep, 0.0, 1e6)
    s.doStep(0.0, 0.1)
    s.reset()
