"""The pythonfmu FMUs, loaded by fmpy: valid, faithful to the core, robust."""
import json
import math
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from conftest import FMU_NAMES, reframe_state, state_payload
from floatdamp.dynamics.model import SemisubModel
from floatdamp.dynamics.protocol import decay_rms
from python_reference.simulate import free_decay, simulate
from floatdamp.engine.variables import variables_for
from floatdamp.harness.evaluation.fmu_runner import FMURunError, FMURunner, rms

TESTS = {"heave": {"z1_0": 1.0}, "pitch": {"theta1_0": math.radians(5.0)}}


@pytest.fixture(scope="module")
def runners(fmu_dir):
    rs = {c: FMURunner(fmu_dir / f"{n}.fmu", instance_name=f"{c}_a") for c, n in FMU_NAMES.items()}
    yield rs
    for r in rs.values():
        r.close()


def _initialised(runner, values):
    """Put a runner's slave through initialisation with ``values``; returns the slave."""
    s = runner.slave
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    runner.set_values(values)
    s.exitInitializationMode()
    return s


@pytest.mark.parametrize("config", FMU_NAMES)
def test_fmpy_validate_reports_no_problem(fmu_dir, config):
    assert validate_fmu(str(fmu_dir / f"{FMU_NAMES[config]}.fmu")) == []


def test_identifiers_and_modules_are_unique(fmu_dir):
    ids, modules, packages = set(), set(), set()
    for name in FMU_NAMES.values():
        path = fmu_dir / f"{name}.fmu"
        md = read_model_description(str(path))
        ids.add(md.coSimulation.modelIdentifier)
        assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
        with zipfile.ZipFile(path) as z:
            modules.add(z.read("resources/slavemodule.txt").decode().strip())
            packages |= {n.split("/")[1] for n in z.namelist()
                         if n.startswith("resources/") and "_core_" in n}
            names = z.namelist()
            # the compiled engine and its binding, and nothing of the Python physics core
            assert any(n.endswith("engine/native/modelDescription.xml") for n in names)
            assert any(n.endswith("engine/compiled.py") for n in names)
            assert not [n for n in names if n.endswith(".py") and "_core_" in n
                        and not n.endswith(("/__init__.py", "engine/compiled.py"))]
    assert len(ids) == len(modules) == len(packages) == 3


@pytest.mark.parametrize("config", FMU_NAMES)
def test_variables_units_and_causality_follow_the_table(fmu_dir, config):
    md = read_model_description(str(fmu_dir / f"{FMU_NAMES[config]}.fmu"))
    got = {v.name: v for v in md.modelVariables}
    table = variables_for(config)
    assert set(got) == {v.name for v in table}
    for v in table:
        assert got[v.name].causality == v.causality
        if v.type == "Real" and v.unit:
            assert got[v.name].unit == v.unit
    for name in ("F_surge", "F_heave", "M_pitch"):
        assert got[name].causality == "input"
    if config != "baseline":
        for i in (2, 3, 4):
            assert got[f"stroke_{i}"].unit == "m" and got[f"damper_force_{i}"].unit == "N"


@pytest.mark.parametrize("config", FMU_NAMES)
@pytest.mark.parametrize("test", TESTS)
def test_fmu_decay_matches_core_to_1e9(runners, config, test):
    out = runners[config].run(TESTS[test], 25000, 0.01, outputs=(test,))
    ref = decay_rms(free_decay(SemisubModel(config), test), test)
    assert rms(out[:, 0]) == pytest.approx(ref, rel=1e-9)


@pytest.mark.parametrize("dt", [0.037, 0.5])
def test_any_step_size_linear_is_exact(runners, dt):
    n = int(60 / dt)
    out = runners["tid"].run({"z1_0": 1.0}, n, dt, outputs=("heave", "stroke_2"))
    m = SemisubModel("tid")
    traj = simulate(m, m.initial_state(z1_0=1.0), n, dt)
    np.testing.assert_allclose(out[:, 0], traj.heave, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(out[:, 1], traj.coordinate("L2"), rtol=1e-9, atol=1e-12)


def test_nonlinear_substeps_to_its_own_accuracy(runners):
    """A coarse communication step gives the same nonlinear response as a fine one."""
    p = {"theta1_0": math.radians(5.0), "nonlinear": True}
    coarse = runners["tmd"].run(p, 40, 0.5, outputs=("pitch",))[:, 0]
    fine = runners["tmd"].run(p, 2000, 0.01, outputs=("pitch",))[49::50, 0]
    np.testing.assert_allclose(coarse, fine, rtol=1e-7, atol=1e-10)


def test_several_instances_in_one_process_are_independent(fmu_dir, runners):
    extra = {c: FMURunner(fmu_dir / f"{n}.fmu", instance_name=f"{c}_b")
             for c, n in FMU_NAMES.items()}
    try:
        params = {"baseline": {}, "tmd": {"k": 4.0e4, "c": 1.0e4},
                  "tid": {"k": 3.0e4, "b": 5.0e5, "kd": 2.0e5}}
        for c in FMU_NAMES:
            a = runners[c].run({"z1_0": 1.0}, 3000, 0.01)[:, 0]
            b = extra[c].run({"z1_0": 0.5, **params[c]}, 3000, 0.01)[:, 0]
            a2 = runners[c].run({"z1_0": 1.0}, 3000, 0.01)[:, 0]
            m = SemisubModel(c, **params[c])
            ref_b = simulate(m, m.initial_state(z1_0=0.5), 3000).heave
            ref_a = simulate(SemisubModel(c), SemisubModel(c).initial_state(z1_0=1.0), 3000).heave
            np.testing.assert_allclose(b, ref_b, rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(a, ref_a, rtol=1e-9, atol=1e-12)
            np.testing.assert_array_equal(a, a2)
    finally:
        for r in extra.values():
            r.close()


@pytest.mark.parametrize("nonlinear", [False, True])
def test_fmu_state_restores_the_full_physical_state(runners, nonlinear):
    r = runners["tid"]
    s = r.slave
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    r.set_values({"z1_0": 1.0, "theta1_0": 0.05, "nonlinear": nonlinear})
    s.exitInitializationMode()
    vr = [r.vr[n] for n in ("heave", "pitch", "stroke_2", "damper_force_3")]
    t = 0.0
    for _ in range(200):
        s.doStep(t, 0.05)
        t += 0.05
    snap = s.getFMUstate()
    at_snap = s.getReal(vr)
    blob = s.serializeFMUstate(snap)
    first = []
    for i in range(100):
        s.doStep(t + i * 0.05, 0.05)
        first.append(s.getReal(vr))
    s.setFMUstate(snap)
    again = []
    for i in range(100):
        s.doStep(t + i * 0.05, 0.05)
        again.append(s.getReal(vr))
    snap2 = s.deSerializeFMUstate(blob)
    s.setFMUstate(snap2)
    restored = s.getReal(vr)
    s.doStep(t, 0.05)
    np.testing.assert_array_equal(np.array(first), np.array(again))
    # deserialised state: outputs back at the snapshot (recomputed from the state, so equal
    # to round-off; the state itself is exact, as the identical continuation shows)
    np.testing.assert_allclose(restored, at_snap, rtol=1e-12, atol=0)
    assert s.getReal(vr) == first[0]
    s.freeFMUstate(snap)
    s.freeFMUstate(snap2)
    r.reset()


def test_reset_restarts_and_does_not_leak(runners):
    import os

    def rss_kb():
        with open(f"/proc/{os.getpid()}/statm") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") // 1024

    r = runners["tmd"]
    ref = r.run({"z1_0": 1.0}, 200, 0.01)
    for _ in range(50):
        r.run({"z1_0": 1.0}, 20, 0.01)
    before = rss_kb()
    for _ in range(300):
        r.run({"z1_0": 1.0}, 20, 0.01)
    grown = rss_kb() - before
    np.testing.assert_array_equal(r.run({"z1_0": 1.0}, 200, 0.01), ref)
    assert grown < 8 * 1024, f"RSS grew by {grown} kB over 300 resets"


@pytest.mark.parametrize("config, values, field, allowed", [
    ("tmd", {"mass_ratio": 0.7}, "mass_ratio", "[0.0001, 0.5]"),
    ("tmd", {"mass_ratio": -0.1}, "mass_ratio", "[0.0001, 0.5]"),
    ("tid", {"k": float("nan")}, "k", "[0, inf)"),
    ("tid", {"c": -5.0}, "c", "[0, 1e+12]"),
    ("tid", {"b": 0.0}, "b", "[0.0001, inf)"),
    ("baseline", {"hydro_omega": 99.0}, "hydro_omega", "hydrodynamic data"),
    ("baseline", {"m1": -1.0}, "m1", "(0, inf)"),
])
def test_bad_parameters_give_an_error_naming_the_variable(runners, config, values, field,
                                                          allowed):
    with pytest.raises(FMURunError) as err:
        runners[config].run({"z1_0": 1.0, **values}, 10, 0.01)
    assert field in str(err.value) and allowed in str(err.value)
    # the instance survives and works again after its reset
    ref = decay_rms(free_decay(SemisubModel(config), "heave", duration=5.0), "heave")
    assert rms(runners[config].run({"z1_0": 1.0}, 500, 0.01)[:, 0]) == pytest.approx(ref, rel=1e-9)


def test_bad_input_mid_run_is_refused_and_outputs_stay_finite(runners):
    r = runners["tmd"]
    s = _initialised(r, {"z1_0": 1.0})
    for i in range(10):
        s.doStep(i * 0.01, 0.01)
    good = s.getReal([r.vr["heave"]])[0]
    from fmpy.fmi1 import FMICallException

    r.messages.clear()
    with pytest.raises(FMICallException) as err:
        s.setReal([r.vr["F_heave"]], [float("nan")])
    assert err.value.status == 3 and any("F_heave" in m for m in r.messages)
    with pytest.raises(FMICallException):  # the refused value blocks the next step
        s.doStep(0.1, 0.01)
    assert s.getReal([r.vr["heave"]])[0] == good
    assert all(math.isfinite(x) for x in s.getReal([r.vr[n] for n in ("heave", "pitch")]))
    s.setReal([r.vr["F_heave"]], [1.0e5])  # a valid value clears the error
    s.doStep(0.1, 0.01)
    r.reset()


def test_tunable_parameter_changes_mid_run_keep_the_state(runners):
    r = runners["tmd"]
    s = _initialised(r, {"z1_0": 1.0})
    for i in range(500):
        s.doStep(i * 0.01, 0.01)
    before = s.getReal([r.vr["heave"], r.vr["stroke_2"]])
    s.setReal([r.vr["c"]], [5.0e4])
    after = s.getReal([r.vr["heave"], r.vr["stroke_2"]])
    assert after == before  # the physical state is untouched by the change
    m1, m2 = SemisubModel("tmd"), SemisubModel("tmd", c=5.0e4)
    y = simulate(m1, m1.initial_state(z1_0=1.0), 500).y[-1]
    ref = simulate(m2, y, 100).heave
    got = [s.doStep((500 + i) * 0.01, 0.01) or s.getReal([r.vr["heave"]])[0] for i in range(100)]
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-12)
    r.reset()


# ---------------------------------------------------------------------- hardening
from fmpy.fmi1 import FMICallException  # noqa: E402


def _refused(runner, call, *args):
    """Call a slave method that must be refused with fmi2Error (never fatal) and a message."""
    runner.messages.clear()
    with pytest.raises(FMICallException) as err:
        call(*args)
    assert err.value.status == 3, f"status {err.value.status}"
    assert runner.messages, "a refusal without a log message"
    return " ".join(runner.messages)


@pytest.mark.parametrize("config", FMU_NAMES)
def test_model_description_has_types_ranges_and_default_experiment(fmu_dir, config):
    md = read_model_description(str(fmu_dir / f"{FMU_NAMES[config]}.fmu"))
    assert md.defaultExperiment.startTime == "0.0" and md.defaultExperiment.stopTime == "250.0"
    assert md.defaultExperiment.stepSize == "0.01"
    assert md.author == "floatdamp developers" and md.license == "Apache-2.0" and md.version
    got = {v.name: v for v in md.modelVariables}
    for v in variables_for(config):
        assert got[v.name].type == v.type
        if v.type == "Integer":
            assert (int(got[v.name].min), int(got[v.name].max)) == (v.min, v.max)
        elif v.type == "Real" and v.causality == "parameter" and v.name != "hydro_omega":
            if v.min == 0 and not v.lo_open:
                assert float(got[v.name].min) == 0.0
            if v.lo_open:
                assert float(got[v.name].min) == math.nextafter(v.min, math.inf)
    assert float(got["hydro_omega"].min) == pytest.approx(0.05)


def test_harmonic_force_has_units_and_refuses_non_finite_values(fmu_dir):
    path = fmu_dir / "HarmonicForce.fmu"
    md = read_model_description(str(path))
    units = {v.name: v.unit for v in md.modelVariables}
    assert units == {"amplitude": "N", "omega": "rad/s", "phase": "rad", "offset": "N",
                     "force": "N"}
    assert md.defaultExperiment.stopTime == "250.0"
    with FMURunner(path) as r:
        s = r.slave
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        assert "amplitude" in _refused(r, s.setReal, [r.vr["amplitude"]], [float("inf")])
        assert "cannot be set" in _refused(r, s.setReal, [r.vr["force"]], [1.0])
        s.exitInitializationMode()
        s.doStep(0.0, 0.5)
        assert s.getReal([r.vr["force"]])[0] == pytest.approx(1e6 * math.sin(0.36 * 0.5))


@pytest.mark.parametrize("call", ["getReal", "setReal", "getInteger", "setInteger",
                                  "getBoolean", "setBoolean", "getString"])
def test_unknown_value_references_and_wrong_types_are_errors(runners, call):
    r = runners["tmd"]
    s = _initialised(r, {"z1_0": 1.0})
    real, integer = r.vr["heave"], r.vr["mooring_model"]
    args = {"getReal": [([999],), ([integer],)], "setReal": [([999], [1.0]), ([integer], [1.0])],
            "getInteger": [([999],), ([real],)], "setInteger": [([999], [1]), ([real], [1])],
            "getBoolean": [([999],), ([real],)], "setBoolean": [([999], [True]), ([real], [True])],
            "getString": [([0],)]}[call]
    for a in args:
        assert "value reference" in _refused(r, getattr(s, call), *a)
    s.doStep(0.0, 0.01)  # still usable
    r.reset()


def test_integer_parameters_set_and_refused(runners):
    r = runners["tid"]
    s = r.slave
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setInteger([r.vr["mooring_model"]], [1])
    assert s.getInteger([r.vr["mooring_model"]]) == [1]
    assert "from 0 to 3" in _refused(r, s.setInteger, [r.vr["mooring_model"]], [7])
    assert "mooring_model" in _refused(r, s.exitInitializationMode)  # the refusal blocks it
    s.setInteger([r.vr["mooring_model"]], [0])
    s.exitInitializationMode()
    s.doStep(0.0, 0.01)
    r.reset()


def test_fixed_parameter_after_initialisation_does_not_poison_steps(runners):
    r = runners["tmd"]
    s = _initialised(r, {"z1_0": 1.0})
    s.setReal([r.vr["z1_0"]], [1.0])  # the current value: accepted
    s.setInteger([r.vr["mooring_model"]], [0])
    assert "fixed parameter" in _refused(r, s.setReal, [r.vr["z1_0"]], [0.5])
    for i in range(3):
        s.doStep(i * 0.01, 0.01)
    assert s.getReal([r.vr["z1_0"]]) == [1.0]
    r.reset()


def test_failed_initialisation_is_an_error(runners):
    r = runners["tmd"]
    s = r.slave
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    r.set_values({"m1": 5e-324})
    assert "initialisation failed" in _refused(r, s.exitInitializationMode)
    assert "initialisation mode" in _refused(r, s.doStep, 0.0, 0.01)
    r.reset()


def test_huge_nonlinear_step_is_refused_quickly(runners):
    import time

    from floatdamp.engine.schedule import MAX_STEP

    r = runners["tmd"]
    s = _initialised(r, {"z1_0": 1.0, "nonlinear": True})
    t0 = time.perf_counter()
    assert f"at most {MAX_STEP:g} s" in _refused(r, s.doStep, 0.0, 1.0e6)  # beyond the bound
    assert time.perf_counter() - t0 < 0.5
    s.doStep(0.0, 0.01)  # the rejected step left no trace
    assert s.getReal([r.vr["heave"]])[0] == pytest.approx(1.0, abs=1e-3)
    r.reset()
    # within the bound, a stiff damper exhausts the engine's sub-step cap instead
    s = _initialised(r, {"z1_0": 1.0, "nonlinear": True, "k": 1e11})
    t0 = time.perf_counter()
    assert "sub-steps" in _refused(r, s.doStep, 0.0, MAX_STEP)
    assert time.perf_counter() - t0 < 5.0
    r.reset()


@pytest.mark.parametrize("sequence, text", [
    (["doStep"], "the instance is instantiated"),
    (["exit"], "fmi2ExitInitializationMode is not allowed now"),
    (["enter", "exit", "terminate", "terminate"], "already terminated"),
    (["enter", "exit", "terminate", "doStep"], "no step after fmi2Terminate"),
])
def test_calls_out_of_order_are_errors(runners, sequence, text):
    r = runners["baseline"]
    s = r.slave
    s.setupExperiment(startTime=0.0)
    calls = {"enter": s.enterInitializationMode, "exit": s.exitInitializationMode,
             "terminate": s.terminate, "doStep": lambda: s.doStep(0.0, 0.01)}
    for name in sequence[:-1]:
        calls[name]()
    assert text in _refused(r, calls[sequence[-1]])
    r.reset()


@pytest.mark.parametrize("t", [float("nan"), float("inf"), 0.5])
def test_communication_point_must_continue(runners, t):
    r = runners["baseline"]
    s = _initialised(r, {"z1_0": 1.0})
    s.doStep(0.0, 0.01)
    assert "currentCommunicationPoint" in _refused(r, s.doStep, t, 0.01)
    s.doStep(0.01, 0.01)
    r.reset()


def test_corrupted_extended_and_foreign_states_are_errors(runners, fmu_dir):
    from ctypes import c_void_p

    r = runners["tid"]
    s = _initialised(r, {"z1_0": 1.0})
    for i in range(5):
        s.doStep(i * 0.01, 0.01)
    st = s.getFMUstate()
    blob = s.serializeFMUstate(st)
    for i in range(0, len(blob), 7):  # every 7th byte flipped in turn
        bad = bytearray(blob)
        bad[i] ^= 0x5A
        _refused(r, s.deSerializeFMUstate, bytes(bad))
    for bad in (blob + b"\0", blob[:-3], b"{}"):
        _refused(r, s.deSerializeFMUstate, bad)
    with FMURunner(fmu_dir / "SemisubTMD.fmu") as other:  # a state of another model
        o = _initialised(other, {})
        foreign = o.serializeFMUstate(o.getFMUstate())
    assert "GUID" in _refused(r, s.deSerializeFMUstate, foreign)
    stale = c_void_p(st.value)
    s.freeFMUstate(st)
    assert "not an FMU state" in _refused(r, s.setFMUstate, stale)
    assert "NULL" in _refused(r, s.setFMUstate, None)
    good = s.deSerializeFMUstate(blob)
    s.setFMUstate(good)
    s.doStep(0.05, 0.01)
    s.freeFMUstate(good)
    r.reset()


def test_invalid_state_content_is_refused_by_the_engine(runners):
    """A well-framed state whose content is wrong (here: a value out of range in the
    engine's own state, both frames re-made with valid checksums) is refused at setFMUstate
    by the binary the FMU steps through, and changes nothing."""
    import base64
    import struct
    from xml.etree import ElementTree

    r = runners["tmd"]
    s = _initialised(r, {"z1_0": 1.0})
    blob = s.serializeFMUstate(s.getFMUstate())
    payload = state_payload(blob, r.md.guid)
    outer = json.loads(payload)
    inner = base64.b64decode(outer["engine"])
    engine_md = next(Path(r._unzip, "resources").glob("*/engine/native/modelDescription.xml"))
    guid = ElementTree.parse(engine_md).getroot().get("guid")
    values = state_payload(inner, guid)
    mu = struct.pack("<d", 0.05)
    assert values.count(mu) == 1  # the mass ratio, where the engine keeps the values
    outer["engine"] = base64.b64encode(reframe_state(inner, guid, values.replace(
        mu, struct.pack("<d", 0.95)))).decode()
    changed = json.dumps(outer).encode()
    st = s.deSerializeFMUstate(reframe_state(blob, r.md.guid, changed))
    before = s.getReal([r.vr["heave"]])
    assert "mass_ratio" in _refused(r, s.setFMUstate, st)
    assert s.getReal([r.vr["heave"]]) == before
    s.doStep(0.0, 0.01)
    r.reset()


def test_wrong_guid_and_model_exchange_are_refused(fmu_dir):
    import pathlib
    from ctypes import byref

    from floatdamp.harness.evaluation.fmu_runner import _callbacks

    with FMURunner(fmu_dir / "SemisubBaseline.fmu") as r:
        resources = pathlib.Path(r._unzip, "resources").as_uri().encode()
        name = r.instance_name.encode()
        for kind, guid, text in ((1, b"{00000000-0000-0000-0000-000000000000}", "wrong GUID"),
                                 (0, r.md.guid.encode(), "model exchange is not provided")):
            r.messages.clear()
            comp = r.slave.fmi2Instantiate(name, kind, guid, resources, byref(_callbacks()), 0, 0)
            assert not comp
            assert any(text in m for m in r.messages)
        r.run({"z1_0": 1.0}, 10, 0.01)  # the first instance is unaffected


def test_fmpy_simulate_reports_a_refused_start_value(fmu_dir, tmp_path):
    import subprocess
    import sys

    out = tmp_path / "out.csv"
    proc = subprocess.run([sys.executable, "-m", "fmpy", "simulate",
                           str(fmu_dir / "SemisubTMD.fmu"), "--start-values", "mass_ratio",
                           "0.9", "--output-file", str(out)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode != 0
    text = proc.stdout + proc.stderr
    assert "mass_ratio = 0.9" in text and "is not allowed: expected [0.0001, 0.5]" in text
    assert not out.exists()


_C_HOST = r"""
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c,
                   fmi2String m, ...)
{
    va_list ap;
    (void)e; (void)n; (void)c;
    va_start(ap, m);
    fprintf(stderr, "[%d] ", (int)s);
    vfprintf(stderr, m, ap);
    fprintf(stderr, "\n");
    va_end(ap);
}
#define GET(name) name##TYPE *name = (name##TYPE *)dlsym(h, #name)
int main(int argc, char **argv)
{
    void *h = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2ValueReference vr = (fmi2ValueReference)atoi(argv[4]);
    double y = 0.0, sum = 0.0;
    int i, st = 0;
    if (h == NULL) { printf("dlopen failed\n"); return 2; }
    GET(fmi2Instantiate); GET(fmi2SetupExperiment); GET(fmi2EnterInitializationMode);
    GET(fmi2ExitInitializationMode); GET(fmi2DoStep); GET(fmi2GetReal); GET(fmi2SetReal);
    GET(fmi2Terminate); GET(fmi2FreeInstance);
    fmi2Component c = fmi2Instantiate("c_host", fmi2CoSimulation, argv[2], argv[3], &cb, 0, 0);
    if (c == NULL) { printf("instantiate failed\n"); return 3; }
    st |= fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
    st |= fmi2EnterInitializationMode(c);
    y = 1.0;
    st |= fmi2SetReal(c, (fmi2ValueReference[]){(fmi2ValueReference)atoi(argv[5])}, 1, &y);
    st |= fmi2ExitInitializationMode(c);
    for (i = 0; i < 1000; i++) {
        st |= fmi2DoStep(c, i * 0.01, 0.01, fmi2True);
        st |= fmi2GetReal(c, &vr, 1, &y);
        sum += y * y;
    }
    st |= fmi2Terminate(c);
    fmi2FreeInstance(c);
    dlclose(h);
    printf("%d %.17g\n", st, sum);
    return 0;
}
"""


def test_python_fmu_runs_and_exits_cleanly_in_a_c_host(fmu_dir, tmp_path):
    """A host that is not Python (no libpython preloaded) loads, runs, unloads the FMU and
    exits with status 0: the guard brings in libpython and keeps pythonfmu from finalising
    it at unload or exit."""
    import shutil
    import subprocess

    from fmpy import extract

    from floatdamp.harness.fmus.native import fmi_headers_dir

    if shutil.which("gcc") is None:
        pytest.skip("gcc not available")
    (tmp_path / "host.c").write_text(_C_HOST)
    host = tmp_path / "host"
    subprocess.run(["gcc", "-std=c99", f"-I{fmi_headers_dir()}", str(tmp_path / "host.c"),
                    "-o", str(host), "-ldl"], check=True)
    path = fmu_dir / "SemisubTMD.fmu"
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(str(path))
    env = {k: v for k, v in __import__("os").environ.items() if k != "LD_PRELOAD"}
    for _ in range(2):
        proc = subprocess.run([str(host), f"{unzip}/binaries/linux64/SemisubTMD.so", md.guid,
                               f"file://{unzip}/resources", str(vr["heave"]), str(vr["z1_0"])],
                              capture_output=True, text=True, timeout=300, env=env)
        assert proc.returncode == 0, proc.stderr[-2000:]
        status, total = proc.stdout.split()
        assert status == "0"
        ref = decay_rms(free_decay(SemisubModel("tmd"), "heave", duration=10.0), "heave")
        assert math.sqrt(float(total) / 1000) == pytest.approx(ref, rel=1e-9)


_RAISING_SLAVE = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class Raising(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.x = 0.0
        self.register_variable(Real("x", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        raise RuntimeError("a bug in the slave")
'''


def test_a_slave_exception_does_not_crash_the_host(tmp_path):
    """An exception that escapes a slave (pythonfmu: fmi2Fatal and dangling pointers) is an
    fmi2Error from the guard; the instance then refuses every call and can be freed, and
    the process exits normally."""
    import subprocess
    import sys

    from floatdamp.harness.fmus.build import guard_fmu

    script = tmp_path / "raising_slave.py"
    script.write_text(_RAISING_SLAVE)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d",
                    str(tmp_path / "raw")], check=True, capture_output=True, cwd=tmp_path)
    fmu = guard_fmu(tmp_path / "raw" / "Raising.fmu", tmp_path / "Raising.fmu")
    code = f"""
import sys
from floatdamp.harness.evaluation.fmu_runner import FMURunner
from fmpy.fmi1 import FMICallException
r = FMURunner({str(fmu)!r})
s = r.slave
s.setupExperiment(startTime=0.0); s.enterInitializationMode(); s.exitInitializationMode()
statuses = []
for call in (lambda: s.doStep(0.0, 0.1), lambda: s.getReal([0]), s.reset):
    try:
        call(); statuses.append(0)
    except FMICallException as exc:
        statuses.append(exc.status)
r.close()
print(statuses, "a bug in the slave" in " ".join(r.messages), "failed fatally" in " ".join(r.messages))
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.split("\n")[-2] == "[3, 3, 3] True True"


def test_oc4_model_after_the_fmu_was_freed_and_loaded_again(fmu_dir):
    """A host that frees a Python FMU and loads it again in the same process (a new
    unpacked folder) can still switch on the oc4 model (drag, MoorDyn, Cummins), whose core
    modules the first instance had not needed."""
    path = fmu_dir / "SemisubTMD.fmu"
    with FMURunner(path, instance_name="first") as r:
        r.run({"z1_0": 1.0}, 5, 0.01)
    with FMURunner(path, instance_name="second") as r:
        out = r.run({"z1_0": 1.0, "radiation_model": 1, "viscous_drag": True,
                     "mooring_model": 2, "ballast_compensation": True}, 40, 0.0125)
    model = SemisubModel("tmd", radiation="cummins", drag=True, mooring="moordyn",
                         ballast_compensation=True)
    ref = simulate(model, model.initial_state(z1_0=1.0), 40, 0.0125)
    assert out[-1, 0] == pytest.approx(ref.heave[-1], rel=1e-9)


def test_python_fmu_runs_in_libcosim_without_numpy(fmu_dir, native_dir, tmp_path):
    """A Python FMU carries the compiled engine and its ctypes binding only: in a libcosim
    process where numpy cannot be imported it runs the 250 s heave decay, and its RMS is the
    native FMU's bit for bit (the same binary steps both)."""
    import subprocess
    import sys

    pytest.importorskip("libcosimpy")
    from test_native import _NO_NUMPY_OSP

    script = tmp_path / "osp_no_numpy.py"
    script.write_text(_NO_NUMPY_OSP)
    res = []
    for folder in (fmu_dir, native_dir):
        proc = subprocess.run([sys.executable, "-I", str(script),
                               str(folder / f"{FMU_NAMES['tmd']}.fmu")],
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr[-2000:]
        res.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    assert res[0]["n"] == 25000 and res[0]["rms"] == res[1]["rms"] > 0.1
