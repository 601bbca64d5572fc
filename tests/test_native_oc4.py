"""Native C FMUs with the oc4 model: Cummins radiation, Morison drag and MoorDyn lines
(and the quasi-static catenary lines of mooring_model = 3).

The native FMUs (the compiled engine every platform FMU steps through) and the Python
reference (:class:`python_reference.engine.PlatformStepper`, driven by
``conftest.ReferenceRunner``) share no code at run time except the MoorDyn library (the
same wheel file: the native FMU bundles a copy), so agreement of their decays tests the C
implementation of every ingredient. MoorDyn is fed identical numbers by both (same fairlead
kinematics, same coupling inputs, same static load), so no extra tolerance is needed for it.

Durations: the Python reference needs about 1 ms per 12.5 ms step with MoorDyn, i.e. about
20 s per 250 s decay, and about 0.45 ms with the catenary lines. The full 250 s heave decay
is compared for the baseline; the other oc4 and ingredient decays are compared over their
first 40 s (3200 steps, past the first two heave extremes and the first pitch half-period,
where drag and the lines do the most), Cummins alone (the fast linear path) over 250 s.
"""
import json
import math
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from conftest import FMU_NAMES, ReferenceRunner, reframe_state, state_payload
from floatdamp.harness.evaluation.fmu_runner import FMURunner
from test_native import refused, simulate_with

DT = 0.0125
N_FULL = 20000  # 250 s
N_SHORT = 3200  # 40 s
TOL = 1e-6
TESTS = {"heave": {"z1_0": 1.0}, "pitch": {"theta1_0": math.radians(5.0)}}
OC4 = {"radiation_model": 1, "viscous_drag": True, "mooring_model": 2}
INGREDIENTS = {"drag": {"viscous_drag": True}, "cummins": {"radiation_model": 1},
               "cummins_nonlinear": {"radiation_model": 1, "nonlinear": True},
               "moordyn": {"mooring_model": 2}, "catenary": {"mooring_model": 3}}
PLATFORM_OUTPUTS = ("surge", "heave", "pitch", "surge_velocity", "heave_velocity",
                    "pitch_velocity", "hub_surge", "hub_velocity", "tower_base_moment",
                    "fairlead_tension_1", "fairlead_tension_2", "fairlead_tension_3")
DAMPER_OUTPUTS = ("stroke_2", "stroke_3", "stroke_4", "damper_force_2", "damper_force_3",
                  "damper_force_4")


def oc4_settings(config, test):
    p = {**TESTS[test], **OC4}
    if config != "baseline":
        p["ballast_compensation"] = True  # the oc4 preset (floatdamp.dynamics.model.MODELS)
    return p


def outputs_of(config):
    return PLATFORM_OUTPUTS + (DAMPER_OUTPUTS if config != "baseline" else ())


@pytest.fixture(scope="module")
def pairs(native_dir):
    """(the native FMU, the Python reference) of each configuration."""
    rs = {c: (FMURunner(native_dir / f"{n}.fmu", f"{c}_native_oc4"), ReferenceRunner(c))
          for c, n in FMU_NAMES.items()}
    yield rs
    for a, b in rs.values():
        a.close()
        b.close()


def rel_rms(a, b) -> float:
    """RMS of the difference over the RMS of the reference (-)."""
    return float(math.sqrt(np.mean((a - b) ** 2)) / math.sqrt(np.mean(b ** 2)))


def assert_agree(nat, py, values, n, outputs, excited):
    """The excited DOF to TOL relative RMS (difference and RMS value); every other output
    to TOL relative to its largest magnitude."""
    a = simulate_with(nat, values, n, DT, outputs)
    b = simulate_with(py, values, n, DT, outputs)
    j = outputs.index(excited)
    assert rel_rms(a[:, j], b[:, j]) <= TOL
    ra, rb = (math.sqrt(np.mean(x[:, j] ** 2)) for x in (a, b))
    assert abs(ra / rb - 1.0) <= TOL
    for k, name in enumerate(outputs):
        np.testing.assert_allclose(a[:, k], b[:, k], rtol=0,
                                   atol=TOL * np.abs(b[:, k]).max(), err_msg=name)
    return a, b


# ---------------------------------------------------------------------- agreement
def test_oc4_full_250s_heave_decay_agrees_baseline(pairs):
    nat, py = pairs["baseline"]
    a, _ = assert_agree(nat, py, oc4_settings("baseline", "heave"), N_FULL, ("heave", "pitch"),
                        "heave")
    # a real decay: the heave amplitude falls (drag and radiation damp it)
    assert np.abs(a[-800:, 0]).max() < 0.2 * np.abs(a[:800, 0]).max()


@pytest.mark.parametrize("config", FMU_NAMES)
@pytest.mark.parametrize("test", TESTS)
def test_oc4_decays_agree(pairs, config, test):
    nat, py = pairs[config]
    assert_agree(nat, py, oc4_settings(config, test), N_SHORT, outputs_of(config), test)


@pytest.mark.parametrize("test", TESTS)
@pytest.mark.parametrize("ingredient", ["drag", "moordyn", "catenary", "cummins_nonlinear"])
def test_each_ingredient_alone_agrees(pairs, ingredient, test):
    nat, py = pairs["tmd"]
    assert_agree(nat, py, {**TESTS[test], **INGREDIENTS[ingredient]}, N_SHORT,
                 outputs_of("tmd"), test)


@pytest.mark.parametrize("config", FMU_NAMES)
@pytest.mark.parametrize("test", TESTS)
def test_cummins_alone_agrees_over_250s(pairs, config, test):
    """radiation_model = 1 without drag or MoorDyn takes the exact linear path with the
    memory states in the zero-order-hold discretisation."""
    nat, py = pairs[config]
    assert_agree(nat, py, {**TESTS[test], **INGREDIENTS["cummins"]}, N_FULL,
                 outputs_of(config), test)


def test_each_ingredient_changes_the_decay(pairs):
    """The switches act: each ingredient alone changes the heave decay of the constant-
    coefficient model by more than 1000 x TOL RMS, so the agreement above is not that of
    two models ignoring it (Cummins changes it least, 0.8 %: at the heave frequency the
    constant coefficients are close to the memory's)."""
    nat, _ = pairs["tmd"]
    ref = simulate_with(nat, {"z1_0": 1.0, "nonlinear": True}, N_SHORT, DT, ("heave",))[:, 0]
    for name, extra in INGREDIENTS.items():
        y = simulate_with(nat, {"z1_0": 1.0, **extra}, N_SHORT, DT, ("heave",))[:, 0]
        assert rel_rms(y, ref) > 1e3 * TOL, name


@pytest.mark.parametrize("config", FMU_NAMES)
@pytest.mark.parametrize("test", TESTS)
def test_oc4_with_the_catenary_agrees(pairs, config, test):
    """mooring_model = 3: the C Newton solve of the three catenaries against the Python
    one, in the oc4 decays with the quasi-static lines in place of MoorDyn."""
    nat, py = pairs[config]
    assert_agree(nat, py, {**oc4_settings(config, test), "mooring_model": 3}, N_SHORT,
                 outputs_of(config), test)


@pytest.mark.parametrize("test", TESTS)
def test_catenary_and_moordyn_agree_in_a_decay(pairs, test):
    """The native FMU's two nonlinear moorings in the full 250 s oc4 decay of the baseline:
    the same period within 1 %, and an RMS within 5 %. MoorDyn's lines add the damping of
    their drag and inertia, which the quasi-static catenary has not: its decay is the
    larger (measured: heave RMS +1.7 %, pitch +3.7 %)."""
    from floatdamp.dynamics.analysis import zero_upcrossing_period

    nat, _ = pairs["baseline"]
    t = DT * np.arange(1, N_FULL + 1)
    cat = simulate_with(nat, {**oc4_settings("baseline", test), "mooring_model": 3}, N_FULL,
                        DT, (test,))[:, 0]
    md = simulate_with(nat, oc4_settings("baseline", test), N_FULL, DT, (test,))[:, 0]
    assert zero_upcrossing_period(t, cat) == pytest.approx(zero_upcrossing_period(t, md),
                                                           rel=0.01)
    r_cat, r_md = (math.sqrt(np.mean(x ** 2)) for x in (cat, md))
    assert r_md < r_cat < 1.05 * r_md


# ---------------------------------------------------------------------- physics checks
def test_oc4_platform_released_at_rest_stays_at_rest(pairs):
    """MoorDyn's static load at rest is subtracted and its lines start settled: from rest
    the moored platform moves by less than 1 mm and 1e-5 rad in 100 s (the settled lines
    drift by < 10 N, floatdamp.hydrodynamics.mooring.write_moordyn_input)."""
    nat, _ = pairs["tid"]
    y = simulate_with(nat, {**OC4, "ballast_compensation": True}, N_SHORT, DT,
                      ("surge", "heave", "pitch"))
    assert np.abs(y[:, :2]).max() < 1e-3 and np.abs(y[:, 2]).max() < 1e-5


def test_moordyn_restores_surge_like_the_linearised_mooring(pairs):
    """A 5 m surge offset swings back through zero with MoorDyn, at a period within 5 % of
    the linearised OC4 mooring's (both about 110 s); without mooring it never crosses."""
    nat, _ = pairs["baseline"]

    def first_crossing(extra):
        x = simulate_with(nat, {"x1_0": 5.0, **extra}, 8000, DT, ("surge",))[:, 0]
        below = np.flatnonzero(x < 0.0)
        return (below[0] + 1) * DT if below.size else math.inf

    t_moordyn = first_crossing({"mooring_model": 2})
    t_linear = first_crossing({"mooring_model": 1})
    assert 20.0 < t_linear < 40.0  # a quarter period of the ~110 s surge mode
    assert t_moordyn == pytest.approx(t_linear, rel=0.05)


# ---------------------------------------------------------------------- FMU states
def _start(r, values, n=0):
    s = r.slave
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    for name, value in values.items():
        vr, kind = [r.vr[name]], r.types[name]
        {"Real": lambda: s.setReal(vr, [float(value)]),
         "Integer": lambda: s.setInteger(vr, [int(value)]),
         "Boolean": lambda: s.setBoolean(vr, [bool(value)])}[kind]()
    s.exitInitializationMode()
    for i in range(n):
        s.doStep(i * DT, DT)
    return s


def _steps(r, t0, n, names=("heave", "pitch", "surge", "damper_force_2")):
    s, vrs, out = r.slave, [r.vr[x] for x in names], []
    for i in range(n):
        s.doStep(t0 + i * DT, DT)
        out.append(s.getReal(vrs))
    return out


@pytest.fixture
def two_tmd(native_dir):
    a = FMURunner(native_dir / "SemisubTMD.fmu", "tmd_a")
    b = FMURunner(native_dir / "SemisubTMD.fmu", "tmd_b")
    yield a, b
    a.close()
    b.close()


def test_catenary_tensions_follow_the_pose_not_the_hub_load(two_tmd):
    """The quasi-static lines' tensions are a function of the pose alone: setting the hub
    load between steps moves the tower-base moment (direct feedthrough) but leaves every
    fairlead tension bit for bit where it was, and a step from there is the step of an
    instance that had that load all along."""
    a, b = two_tmd
    values = {**oc4_settings("tmd", "pitch"), "mooring_model": 3}
    sa, sb = _start(a, values, 80), _start(b, values, 80)
    names = ("fairlead_tension_1", "fairlead_tension_2", "fairlead_tension_3")
    tension, moment = [a.vr[x] for x in names], [a.vr["tower_base_moment"]]
    before, m0 = sa.getReal(tension), sa.getReal(moment)[0]
    assert min(before) > 1e5  # the lines hold the platform
    for f_hub in (8e5, -3e5, 1e5):  # from 0 N
        sa.setReal([a.vr["F_hub"]], [f_hub])
        assert sa.getReal(tension) == before
        assert sa.getReal(moment)[0] != m0
    sb.setReal([b.vr["F_hub"]], [1e5])
    assert _steps(a, 80 * DT, 40, names) == _steps(b, 80 * DT, 40, names)


def test_moordyn_state_serialises_and_restores_in_another_instance(two_tmd):
    """An FMU state with MoorDyn's lines, serialised at 2.5 s and restored in a fresh
    instance, continues bit for bit like the original; restoring it in the same instance
    after it went on gives the same again. The outputs read right after a restore are
    the ones at the state."""
    a, b = two_tmd
    values = {**oc4_settings("tmd", "pitch"), "x1_0": 2.0}
    s = _start(a, values, 200)
    outs = [a.vr[x] for x in outputs_of("tmd")]
    at_state = s.getReal(outs)
    blob = s.serializeFMUstate(s.getFMUstate())
    assert len(blob) > 40000  # MoorDyn's lines are in it (5352 words)
    first = _steps(a, 200 * DT, 300)
    sb = _start(b, {"z1_0": 0.5, **OC4})  # a different run, then the state
    sb.setFMUstate(sb.deSerializeFMUstate(blob))
    assert sb.getReal(outs) == at_state
    assert _steps(b, 200 * DT, 300) == first
    s.setFMUstate(s.deSerializeFMUstate(blob))
    assert _steps(a, 200 * DT, 300) == first


def _md_words(payload):
    """The MoorDyn words of a native state's payload (its last MD_STATE_WORDS words)."""
    return np.frombuffer(payload[-5352 * 8:], dtype=np.uint64)


def test_corrupted_moordyn_words_are_refused(two_tmd, native_dir):
    """A count word that differs from the layout, or a real word that would unpack to
    infinity, is refused by name; the instance carries on unchanged."""
    from floatdamp.harness.fmus.native import moordyn_layout

    a, _ = two_tmd
    s = _start(a, {**OC4, "z1_0": 1.0}, 50)
    blob = s.serializeFMUstate(s.getFMUstate())
    payload = state_payload(blob, a.md.guid)
    words = _md_words(payload)
    counts = moordyn_layout(words, 6, 3)
    count_pos = {p for p, _ in counts}
    real_pos = next(i for i in range(len(words)) if i not in count_pos and words[i] != 0)
    base = len(payload) - 5352 * 8
    reference = _steps(a, 50 * DT, 20)
    s.setFMUstate(s.deSerializeFMUstate(blob))
    for pos, word, text in ((counts[5][0], counts[5][1] + 1, "is a count of"),
                            (real_pos, 0x7FF << 52, "not a finite real")):
        bad = bytearray(payload)
        bad[base + 8 * pos: base + 8 * pos + 8] = int(word).to_bytes(8, sys.byteorder)
        assert text in refused(a, s.deSerializeFMUstate, reframe_state(blob, a.md.guid,
                                                                       bytes(bad)))
    assert _steps(a, 50 * DT, 20) == reference
    # a state without MoorDyn words where the model needs them (re-framed: the model's check)
    assert "MoorDyn" in refused(a, s.deSerializeFMUstate,
                                reframe_state(blob, a.md.guid, payload[:base]))


def test_failed_step_after_the_lines_moved_leaves_no_trace(two_tmd):
    """A step whose integration fails after MoorDyn advanced its lines (here: a damper
    spring of 1e20 N/m over a 9.9 s step, whose trial sub-steps overflow) is rejected and
    undone: the run then
    continues bit for bit like a twin that never tried it. 200 steps first, so the undo
    restores a checkpoint and replays the steps since."""
    a, b = two_tmd
    values = {**oc4_settings("tmd", "heave")}
    sa, sb = _start(a, values, 200), _start(b, values, 200)
    k = a.vr["k"]
    for s in (sa, sb):
        s.setReal([k], [1e20])
    msg = refused(a, sa.doStep, 200 * DT, 9.9)
    assert "the nonlinear integration failed" in msg
    assert "at most 10 s" in refused(a, sa.doStep, 200 * DT, 10.5)  # refused before MoorDyn
    for s in (sa, sb):
        s.setReal([k], [2.8e4])
    assert _steps(a, 200 * DT, 100) == _steps(b, 200 * DT, 100)


def test_python_fmu_failed_step_after_the_lines_moved_leaves_no_trace(fmu_dir):
    """The same in the pythonfmu FMU, which hands the step to the engine it carries: after
    100 steps, a step whose integration fails after MoorDyn moved is rejected, and the run
    continues bit for bit like a twin that never tried it."""
    a = FMURunner(fmu_dir / "SemisubTMD.fmu", "tmd_py_a")
    b = FMURunner(fmu_dir / "SemisubTMD.fmu", "tmd_py_b")
    try:
        values = {**oc4_settings("tmd", "heave")}
        sa, sb = _start(a, values, 100), _start(b, values, 100)
        k = a.vr["k"]
        for s in (sa, sb):
            s.setReal([k], [1e20])
        assert "the nonlinear integration failed at t = 1.25 s" in refused(a, sa.doStep,
                                                                           100 * DT, 9.9)
        for s in (sa, sb):
            s.setReal([k], [2.8e4])
        assert _steps(a, 100 * DT, 60) == _steps(b, 100 * DT, 60)
    finally:
        a.close()
        b.close()


def test_moordyn_domain_refuses_absurd_poses(two_tmd):
    a, _ = two_tmd
    s = a.slave
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setInteger([a.vr["mooring_model"]], [2])
    s.setReal([a.vr["x1_0"]], [1e4])
    msg = refused(a, s.exitInitializationMode)
    assert "outside the MoorDyn mooring model" in msg and "twice the line length" in msg
    s.setReal([a.vr["x1_0"]], [1.0])
    s.exitInitializationMode()
    s.doStep(0.0, DT)


# ---------------------------------------------------------------------- run time
_SILENT = r"""
import json, os, sys
from fmpy import read_model_description, extract
from fmpy.fmi2 import FMU2Slave
md = read_model_description(sys.argv[1])
vr = {v.name: v.valueReference for v in md.modelVariables}
s = FMU2Slave(guid=md.guid, unzipDirectory=extract(sys.argv[1]),
              modelIdentifier=md.coSimulation.modelIdentifier, instanceName="p")
s.instantiate()
s.setupExperiment(startTime=0.0)
s.enterInitializationMode()
s.setInteger([vr["mooring_model"]], [2])
s.setReal([vr["z1_0"]], [1.0])
s.exitInitializationMode()
for i in range(10):
    s.doStep(i * 0.0125, 0.0125)
s.getFMUstate()
tmp = os.environ["TMPDIR"]
during = [d for d in os.listdir(tmp) if d.startswith("floatdamp-moordyn-")]
heave = s.getReal([vr["heave"]])[0]
s.terminate()
s.freeInstance()
after = [d for d in os.listdir(tmp) if d.startswith("floatdamp-moordyn-")]
sys.stderr.write(json.dumps({"during": during, "after": after, "heave": heave}))
"""


def test_moordyn_prints_nothing_and_cleans_its_directory(native_dir, tmp_path):
    """MoorDyn's banner (printed before its verbosity can be set) never reaches the host's
    stdout or stderr; its private directory (input copy, header-only .out) exists only
    while a MoorDyn system is created: none is left while the instance steps (a host that
    never frees the instance leaves nothing) or after fmi2FreeInstance."""
    script = tmp_path / "silent.py"
    script.write_text(_SILENT)
    private = tmp_path / "tmp"
    private.mkdir()
    proc = subprocess.run([sys.executable, "-I", str(script), str(native_dir / "SemisubTMD.fmu")],
                          capture_output=True, text=True, timeout=300,
                          env={**os.environ, "TMPDIR": str(private)})
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout == ""
    res = json.loads(proc.stderr)  # the only thing on stderr is the script's own report
    assert res["during"] == [] and res["after"] == []
    assert 0.0 < res["heave"] < 1.0  # the moored decay ran


_RESOURCES = r"""
import json, shutil, sys
from ctypes import byref, c_double, c_int, c_uint
from pathlib import Path
sys.path.insert(0, sys.argv[1])
from test_fmu_fuzz import Binding
fmu, workdir, uri, remove = Path(sys.argv[2]), Path(sys.argv[3]), sys.argv[4], sys.argv[5] == "1"
b = Binding(fmu, workdir)
if remove:
    shutil.rmtree(workdir / b.name / "resources")
b.messages.clear()
c = b.instantiate(b"r", 1, b.md.guid.encode(), None if uri == "NULL" else uri.encode(),
                  byref(b.cbs), 0, 1)
assert c
b.setup(c, 0, 0.0, 0.0, 0, 0.0)
b.enter(c)
vr = (c_uint * 1)(b.vr["mooring_model"].valueReference)
assert b.set["Integer"](c, vr, 1, (c_int * 1)(2)) == 0
status = b.exit(c)
if status == 0:
    status = b.do_step(c, c_double(0.0), c_double(0.0125), 1)
messages = [m for _, m in b.messages]
b.free_instance(c)
print(json.dumps({"status": status, "messages": messages}))
"""


def _ctypes_session(fmu, workdir, resource_uri, remove_own_resources=False):
    """In a subprocess (fmpy's logger proxy is per process): instantiate through ctypes
    with a chosen fmuResourceLocation, initialise with MoorDyn, step once; returns (exit
    status, messages)."""
    script = workdir.parent / "resources_session.py"
    script.write_text(_RESOURCES)
    proc = subprocess.run([sys.executable, str(script), str(Path(__file__).parent), str(fmu),
                           str(workdir), resource_uri or "NULL",
                           "1" if remove_own_resources else "0"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    return res["status"], res["messages"]


def test_moordyn_input_from_the_resource_uri_or_next_to_the_binary(native_dir, tmp_path):
    """The input is read from fmuResourceLocation (a percent-encoded file URI; here a copy
    in a folder with a space, the FMU's own resources removed); with no usable URI from the
    resources folder next to binaries/; with neither, initialisation is refused naming
    the file."""
    fmu = native_dir / "SemisubBaseline.fmu"
    elsewhere = tmp_path / "my resources"
    elsewhere.mkdir()
    with zipfile.ZipFile(fmu) as z:
        (elsewhere / "oc4_moordyn.txt").write_bytes(z.read("resources/oc4_moordyn.txt"))
    status, msgs = _ctypes_session(fmu, tmp_path / "a", elsewhere.as_uri(),
                                   remove_own_resources=True)
    assert "%20" in elsewhere.as_uri() and status == 0, msgs
    status, msgs = _ctypes_session(fmu, tmp_path / "b", "http://example.org/resources")
    assert status == 0, msgs
    status, msgs = _ctypes_session(fmu, tmp_path / "c", None, remove_own_resources=True)
    assert status == 3 and any("oc4_moordyn.txt" in m for m in msgs)


def test_moordyn_layout_is_the_libraries_own(native_dir):
    """The count words of MoorDyn's serialised state (the layout the FMU validates
    against) do not depend on the state: a system that moved has the same counts at the
    same places, and its reals differ; a truncated state does not fit the layout."""
    from python_reference.mooring import MoorDynMooring
    from floatdamp.harness.fmus.native import moordyn_layout

    with MoorDynMooring() as m:
        rest = np.frombuffer(m.get_state(), dtype=np.uint64)
        for i in range(40):
            m.step((0.5, 0.2, 0.01), (0.1, -0.05, 0.002), i * DT, DT)
        moved = np.frombuffer(m.get_state(), dtype=np.uint64)
    a, b = moordyn_layout(rest, 6, 3), moordyn_layout(moved, 6, 3)
    assert a == b and len(a) > 100
    reals = np.setdiff1d(np.arange(len(rest)), [p for p, _ in a])
    assert np.count_nonzero(rest[reals] != moved[reals]) > len(reals) // 4
    with pytest.raises(RuntimeError):
        moordyn_layout(rest[:-1], 6, 3)
