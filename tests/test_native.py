"""Native C FMUs: same model, same interface, no Python needed."""
import json
import math
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from conftest import FMU_NAMES, ReferenceRunner, reframe_state, state_payload
from fmpy.fmi1 import FMICallException

from floatdamp.harness.evaluation.fmu_runner import FMURunError, FMURunner, rms
from floatdamp.harness.fmus.native import C_FILES, CFLAGS, LDLIBS, fmi_headers_dir

TESTS = {"heave": {"z1_0": 1.0}, "pitch": {"theta1_0": math.radians(5.0)}}


def simulate_with(runner, values, n, dt, outputs, t0=0.0):
    """One run through ``runner.slave`` that also sets Integer variables; returns
    (n, len(outputs)) samples. Raises FMICallException on a refused call."""
    s = runner.slave
    s.reset()
    s.setupExperiment(startTime=t0)
    s.enterInitializationMode()
    for name, value in values.items():
        vr, kind = [runner.vr[name]], runner.types[name]
        {"Real": lambda: s.setReal(vr, [float(value)]),
         "Integer": lambda: s.setInteger(vr, [int(value)]),
         "Boolean": lambda: s.setBoolean(vr, [bool(value)])}[kind]()
    s.exitInitializationMode()
    vrs = [runner.vr[o] for o in outputs]
    out = np.empty((n, len(outputs)))
    for i in range(n):
        s.doStep(t0 + i * dt, dt)
        out[i] = s.getReal(vrs)
    s.reset()
    return out


def refused(runner, call, *args):
    """Call a slave method that must fail; returns the FMU's message for it."""
    runner.messages.clear()
    with pytest.raises(FMICallException) as err:
        call(*args)
    assert err.value.status == 3  # fmi2Error, never fatal
    assert runner.messages, "a refusal without a log message"
    return " ".join(runner.messages)


@pytest.mark.parametrize("config", FMU_NAMES)
def test_sources_compile_with_all_warnings_as_errors(native_dir, tmp_path, config):
    """The source FMU builds from its own sources/ with every warning an error (and
    -Wshadow); its SourceFiles list every C file in sources/."""
    path = native_dir / f"{FMU_NAMES[config]}.fmu"
    with zipfile.ZipFile(path) as z:
        z.extractall(tmp_path)
    assert {"-Wall", "-Wextra", "-Werror"} <= set(CFLAGS)
    src = tmp_path / "sources"
    listed = [f.name for f in src.glob("*.c")]
    from xml.etree import ElementTree

    with zipfile.ZipFile(path) as z:
        root = ElementTree.fromstring(z.read("modelDescription.xml"))
    files = [f.get("name") for f in root.iter("File")]
    assert sorted(files) == sorted(listed) == sorted(f for f in C_FILES if f.endswith(".c"))
    proc = subprocess.run(["gcc", *CFLAGS, "-Wshadow", f"-I{src}", f"-I{fmi_headers_dir()}",
                           *[str(src / f) for f in listed], "-o", str(tmp_path / "x.so"),
                           *LDLIBS], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_the_avx_water_velocity_gives_the_numbers_of_the_plain_one(native_dir, tmp_path):
    """The drag's water velocity sums the wave components in four lanes; where the CPU has
    AVX they sit in one register. A TMD decay in a JONSWAP sea with drag and the catenary
    lines from the FMU as built equals, bit for bit, the same FMU rebuilt without the AVX
    path (-DFLOATDAMP_NO_AVX)."""
    path = native_dir / f"{FMU_NAMES['tmd']}.fmu"
    root = tmp_path / "plain"
    with zipfile.ZipFile(path) as z:
        z.extractall(root)
    src = root / "sources"
    so = root / "binaries" / "linux64" / f"{FMU_NAMES['tmd']}.so"
    proc = subprocess.run(["gcc", *CFLAGS, "-DFLOATDAMP_NO_AVX", f"-I{src}",
                           f"-I{fmi_headers_dir()}", *map(str, sorted(src.glob("*.c"))), "-o",
                           str(so), *LDLIBS], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    plain = tmp_path / "plain.fmu"
    with zipfile.ZipFile(plain, "w") as z:
        for f in sorted(root.rglob("*")):
            if f.is_file():
                z.write(f, f.relative_to(root).as_posix())
    values = {"wave_model": 2, "wave_height": 3.0, "wave_period": 10.0, "viscous_drag": True,
              "mooring_model": 3, "radiation_model": 1, "z1_0": 0.5}
    runs = []
    for fmu in (path, plain):
        with FMURunner(fmu) as r:
            runs.append(r.run(values, 400, 0.025, outputs=["surge", "heave", "pitch",
                                                            "stroke_2", "fairlead_tension_1"]))
    assert np.array_equal(runs[0], runs[1])
    assert np.ptp(runs[0][:, 0]) > 0.01  # the sea moves the platform


@pytest.mark.parametrize("config", FMU_NAMES)
def test_native_fmu_validates_and_matches_python_interface(native_dir, fmu_dir, config):
    path = native_dir / f"{FMU_NAMES[config]}.fmu"
    assert validate_fmu(str(path)) == []
    nat = read_model_description(str(path))
    py = read_model_description(str(fmu_dir / f"{FMU_NAMES[config]}.fmu"))
    key = lambda v: (v.name, v.valueReference, v.causality, v.variability, v.unit)  # noqa: E731
    assert [key(v) for v in nat.modelVariables] == [key(v) for v in py.modelVariables]
    for a, b in zip(nat.modelVariables, py.modelVariables):
        if a.type == "Real" and b.start is not None:
            assert float(a.start) == pytest.approx(float(b.start), rel=1e-15)
    assert not nat.coSimulation.needsExecutionTool
    from floatdamp.harness.evaluation.backends import fmu_is_current

    assert fmu_is_current(path, native=True)
    assert nat.coSimulation.modelIdentifier == FMU_NAMES[config]


def _needed(so) -> list[str]:
    out = subprocess.run(["readelf", "-d", str(so)], capture_output=True, text=True,
                         check=True).stdout
    return sorted(line.split("[")[1].rstrip("]") for line in out.splitlines()
                  if "(NEEDED)" in line)


@pytest.mark.parametrize("config", FMU_NAMES)
def test_binary_depends_on_libc_and_libm_only(native_dir, tmp_path, config):
    """The FMU binary links libc and libm only (libdl too on a glibc older than 2.34); the
    MoorDyn library shipped beside it is not linked: it (and through it libstdc++) is
    loaded at run time by instances with mooring_model = 2 (test below)."""
    with zipfile.ZipFile(native_dir / f"{FMU_NAMES[config]}.fmu") as z:
        z.extractall(tmp_path)
    so = tmp_path / "binaries" / "linux64" / f"{FMU_NAMES[config]}.so"
    needed = _needed(so)
    assert set(needed) - {"libdl.so.2"} == {"libc.so.6", "libm.so.6"}, needed
    moordyn = [p for p in so.parent.iterdir() if p.name.startswith("libmoordyn")]
    assert len(moordyn) == 1 and "libstdc++.so.6" in _needed(moordyn[0])
    assert (tmp_path / "resources" / "oc4_moordyn.txt").is_file()
    assert "BSD 3-Clause" in (tmp_path / "documentation" / "licenses" /
                              "MoorDyn-LICENSE.txt").read_text()


_LOADED = r"""
import json, sys
from fmpy import read_model_description, extract
from fmpy.fmi2 import FMU2Slave
def mapped(word):
    return sorted({l.split()[-1] for l in open("/proc/self/maps") if word in l})
md = read_model_description(sys.argv[1])
vr = {v.name: v.valueReference for v in md.modelVariables}
unzipped = extract(sys.argv[1])
s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
              modelIdentifier=md.coSimulation.modelIdentifier, instanceName="p")
s.instantiate()
out = {"unzipped": str(unzipped)}
for model in (1, 2):
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setInteger([vr["mooring_model"]], [model])
    s.exitInitializationMode()
    s.doStep(0.0, 0.0125)
    out[model] = mapped("libmoordyn")
    s.reset()
s.freeInstance()
print(json.dumps(out))
"""


def test_moordyn_library_is_loaded_only_when_used(native_dir, tmp_path):
    """Linear mooring: no MoorDyn in the process; MoorDyn mooring: the library shipped in
    the FMU's own binaries/linux64 is mapped (found from the binary's location)."""
    script = tmp_path / "loaded.py"
    script.write_text(_LOADED)
    proc = subprocess.run([sys.executable, "-I", str(script), str(native_dir / "SemisubTMD.fmu")],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    assert res["1"] == []
    assert len(res["2"]) == 1 and res["2"][0].startswith(res["unzipped"])
    assert "/binaries/linux64/libmoordyn" in res["2"][0]


@pytest.fixture(scope="module")
def pairs(native_dir):
    """(the native FMU, the Python reference) of each configuration."""
    rs = {c: (FMURunner(native_dir / f"{n}.fmu", f"{c}_native"), ReferenceRunner(c))
          for c, n in FMU_NAMES.items()}
    yield rs
    for a, b in rs.values():
        a.close()
        b.close()


@pytest.mark.parametrize("config", FMU_NAMES)
@pytest.mark.parametrize("test", TESTS)
def test_native_fmu_and_the_python_reference_agree_to_1e9(pairs, config, test):
    nat, py = pairs[config]
    a = rms(nat.run(TESTS[test], 25000, 0.01, outputs=(test,))[:, 0])
    b = rms(py.run(TESTS[test], 25000, 0.01, outputs=(test,))[:, 0])
    assert a == pytest.approx(b, rel=1e-9)


@pytest.mark.parametrize("config", ["tmd", "tid"])
def test_every_output_agrees_linear_and_nonlinear(pairs, config):
    nat, py = pairs[config]
    outs = ("surge", "pitch", "heave_velocity", "stroke_2", "stroke_3", "damper_force_2",
            "damper_force_4", "hub_surge", "hub_velocity")
    for extra, dt in (({}, 0.01), ({"nonlinear": True}, 0.1), ({"mooring_model": 1}, 0.01),
                      ({"ballast_compensation": True, "nonlinear": True}, 0.1),
                      ({"ballast_compensation": True, "mass_ratio": 0.1}, 0.01),
                      ({"F_hub": 8e5}, 0.01), ({"F_hub": 8e5, "nonlinear": True}, 0.1)):
        p = {"z1_0": 1.0, "theta1_0": 0.05, "x1_0": 2.0, "mass_ratio": 0.03, "k": 2e4, **extra}
        a = simulate_with(nat, p, 400, dt, outs)
        b = simulate_with(py, p, 400, dt, outs)
        for j, name in enumerate(outs):
            np.testing.assert_allclose(a[:, j], b[:, j], rtol=1e-9,
                                       atol=1e-9 * np.abs(b[:, j]).max(), err_msg=name)


def test_bad_parameter_is_an_error_naming_it(pairs):
    nat, _ = pairs["tid"]
    for values, field, allowed in (({"mass_ratio": 0.8}, "mass_ratio", "[0.0001, 0.5]"),
                                   ({"b": -1.0}, "b", "[0.0001, inf)"),
                                   ({"hydro_omega": 7.0}, "hydro_omega", "hydrodynamic data")):
        with pytest.raises(FMURunError) as err:
            nat.run({"z1_0": 1.0, **values}, 10, 0.01)
        assert field in str(err.value) and allowed in str(err.value)
    assert rms(nat.run({"z1_0": 1.0}, 100, 0.01)[:, 0]) > 0.9  # still usable after reset


def test_native_state_round_trip(pairs):
    nat, _ = pairs["tmd"]
    s = nat.slave
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    nat.set_values({"theta1_0": 0.05, "nonlinear": True})
    s.exitInitializationMode()
    for i in range(50):
        s.doStep(i * 0.1, 0.1)
    blob = s.serializeFMUstate(s.getFMUstate())
    vr = [nat.vr["pitch"], nat.vr["stroke_3"]]
    first = []
    for i in range(20):
        s.doStep(5.0 + i * 0.1, 0.1)
        first.append(s.getReal(vr))
    s.setFMUstate(s.deSerializeFMUstate(blob))
    again = []
    for i in range(20):
        s.doStep(5.0 + i * 0.1, 0.1)
        again.append(s.getReal(vr))
    assert first == again
    nat.reset()


_NO_NUMPY_OSP = r"""
import json, math, sys
sys.modules["numpy"] = None  # numpy is not importable in this process
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimSlave import CosimLocalSlave
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimLogging import log_output_level, CosimLogLevel
log_output_level(CosimLogLevel.WARNING)
try:
    import numpy  # noqa: F401
    raise SystemExit("numpy was importable")
except ImportError:
    pass
ex = CosimExecution.from_step_size(step_size=10_000_000)
slave = CosimLocalSlave(fmu_path=sys.argv[1], instance_name="platform")
assert slave.ptr()
i = ex.add_local_slave(slave)
refs = {v.name.decode(): v.reference for v in ex.slave_variables(i)}
ex.real_initial_value(i, refs["z1_0"], 1.0)
ts = CosimObserver.create_time_series(buffer_size=25010)
ex.add_observer(ts)
ts.start_time_series(i, refs["heave"], CosimVariableType.REAL)
assert ex.step(25000)
_, _, ys = ts.time_series_real_samples(i, refs["heave"], from_step=1, sample_count=25000)
print(json.dumps({"rms": math.sqrt(sum(y * y for y in ys) / len(ys)), "n": len(ys)}))
"""


@pytest.mark.parametrize("config", FMU_NAMES)
def test_native_fmu_runs_in_libcosim_without_numpy(native_dir, config, tmp_path):
    pytest.importorskip("libcosimpy")
    script = tmp_path / "osp_no_numpy.py"
    script.write_text(_NO_NUMPY_OSP)
    path = native_dir / f"{FMU_NAMES[config]}.fmu"
    proc = subprocess.run([sys.executable, "-I", str(script), str(path)], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    with ReferenceRunner(config) as r:
        ref = rms(r.run({"z1_0": 1.0}, 25000, 0.01)[:, 0])
    assert res["n"] == 25000 and res["rms"] == pytest.approx(ref, rel=1e-9)


_ISOLATED_FMPY = r"""
import json, math, sys
from fmpy import read_model_description, extract
from fmpy.fmi2 import FMU2Slave
md = read_model_description(sys.argv[1])
vr = {v.name: v.valueReference for v in md.modelVariables}
s = FMU2Slave(guid=md.guid, unzipDirectory=extract(sys.argv[1]),
              modelIdentifier=md.coSimulation.modelIdentifier, instanceName="p")
s.instantiate()
s.setupExperiment(startTime=0.0)
s.enterInitializationMode()
s.setReal([vr["theta1_0"]], [math.radians(5.0)])
s.exitInitializationMode()
acc = 0.0
for i in range(25000):
    s.doStep(i * 0.01, 0.01)
    acc += s.getReal([vr["pitch"]])[0] ** 2
s.terminate(); s.freeInstance()
print(json.dumps({"rms": math.sqrt(acc / 25000),
                  "python_fmu_modules": sorted(m for m in sys.modules if "_core_" in m)}))
"""


@pytest.mark.parametrize("config", ["tmd", "tid"])
def test_native_fmu_runs_in_an_isolated_fmpy_process(native_dir, config, tmp_path):
    """fmpy itself imports numpy (its simulation module), so its process cannot be made
    numpy-free; this isolated run (python -I) shows the native FMU loads no Python code."""
    script = tmp_path / "fmpy_isolated.py"
    script.write_text(_ISOLATED_FMPY)
    proc = subprocess.run([sys.executable, "-I", str(script),
                           str(native_dir / f"{FMU_NAMES[config]}.fmu")],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    assert res["python_fmu_modules"] == []
    with ReferenceRunner(config) as r:
        ref = rms(r.run(TESTS["pitch"], 25000, 0.01, outputs=("pitch",))[:, 0])
    assert res["rms"] == pytest.approx(ref, rel=1e-9)


@pytest.mark.parametrize("argv", [
    ["decay", "--config", "tid", "--test", "pitch", "--backend", "native", "--json"],
    ["optimize", "--config", "tmd", "--test", "heave", "--mass-ratio", "0.05", "--backend",
     "native", "--json"],
])
def test_cli_native_backend(native_dir, argv):
    proc = subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", *argv, "--build-dir",
                           str(native_dir)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads(proc.stdout)
    assert res["backend"] == "native" and res["rms"] > 0
    from floatdamp.harness.evaluation.backends import ExactBackend
    if argv[0] == "optimize":
        from floatdamp.harness.results import PARAMETER_KEYS

        names = {key: name for name, key in PARAMETER_KEYS.items()}
        params = {names.get(k, k): v for k, v in res["parameters"].items()}
        exact = ExactBackend().rms("tmd", "heave", 0.05, res["omega_rad_s"], params)
        assert exact == pytest.approx(res["rms"], rel=1e-6)  # heave: m in both


# ---------------------------------------------------------------------- hardening
@pytest.fixture(scope="module")
def tmd(native_dir):
    r = FMURunner(native_dir / "SemisubTMD.fmu", "tmd_hardening")
    yield r
    r.close()


def _start(r, values=None, t0=0.0):
    s = r.slave
    s.reset()
    s.setupExperiment(startTime=t0)
    s.enterInitializationMode()
    if values:
        r.set_values(values)
    s.exitInitializationMode()
    return s


def test_integer_and_boolean_model_switches_checked(tmd):
    """radiation_model, mooring_model are Integers in their ranges, viscous_drag a Boolean;
    wrong types and values are refused with the variable's name and range."""
    s = tmd.slave
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    msg = refused(tmd, s.setInteger, [tmd.vr["mooring_model"]], [4])
    assert "mooring_model" in msg and "from 0 to 3" in msg
    assert "radiation_model" in refused(tmd, s.setInteger, [tmd.vr["radiation_model"]], [-1])
    assert "radiation_model" in refused(tmd, s.setInteger, [tmd.vr["radiation_model"]], [2])
    assert "no Integer variable" in refused(tmd, s.setInteger, [tmd.vr["k"]], [1])
    assert "no Real variable" in refused(tmd, s.getReal, [tmd.vr["mooring_model"]])
    assert "no Boolean variable" in refused(tmd, s.setBoolean, [tmd.vr["mooring_model"]], [True])
    s.setInteger([tmd.vr["radiation_model"], tmd.vr["mooring_model"]], [1, 2])
    s.setBoolean([tmd.vr["viscous_drag"]], [True])
    assert s.getInteger([tmd.vr["radiation_model"], tmd.vr["mooring_model"]]) == [1, 2]
    s.exitInitializationMode()  # the oc4 model is native now
    s.doStep(0.0, 0.0125)
    s.reset()


def test_linearised_mooring_restores_surge(tmd):
    """mooring_model = 1 adds the OC4 surge stiffness: a surge offset oscillates back through
    zero; without mooring surge has no restoring force and never crosses zero."""
    moored = simulate_with(tmd, {"x1_0": 5.0, "mooring_model": 1}, 20000, 0.01, ("surge",))[:, 0]
    free = simulate_with(tmd, {"x1_0": 5.0, "mooring_model": 0}, 20000, 0.01, ("surge",))[:, 0]
    assert moored.min() < -1.0
    assert free.min() > 0.0


@pytest.mark.parametrize("sequence, text", [
    (["doStep"], "fmi2DoStep is not allowed now: the instance is instantiated"),
    (["exit"], "fmi2ExitInitializationMode is not allowed now"),
    (["enter", "enter"], "fmi2EnterInitializationMode is not allowed now"),
    (["enter", "doStep"], "the instance is initialisation mode"),
    (["enter", "exit", "setup"], "fmi2SetupExperiment is not allowed now"),
    (["enter", "exit", "terminate", "terminate"], "it was already terminated"),
    (["enter", "exit", "terminate", "doStep"], "no step after fmi2Terminate"),
    (["terminate"], "fmi2Terminate is not allowed now"),
])
def test_calls_out_of_order_are_errors_with_a_message(tmd, sequence, text):
    s = tmd.slave
    s.reset()
    s.setupExperiment(startTime=0.0)
    calls = {"enter": s.enterInitializationMode, "exit": s.exitInitializationMode,
             "setup": lambda: s.setupExperiment(startTime=0.0),
             "terminate": s.terminate, "doStep": lambda: s.doStep(0.0, 0.01)}
    for name in sequence[:-1]:
        calls[name]()
    assert text in refused(tmd, calls[sequence[-1]])
    s.reset()


@pytest.mark.parametrize("t", [float("nan"), float("inf"), 0.5, -0.01])
def test_communication_point_must_continue_the_last_step(tmd, t):
    s = _start(tmd, {"z1_0": 1.0})
    s.doStep(0.0, 0.01)
    before = s.getReal([tmd.vr["heave"]])
    msg = refused(tmd, s.doStep, t, 0.01)
    assert "currentCommunicationPoint" in msg
    assert s.getReal([tmd.vr["heave"]]) == before
    s.doStep(0.01, 0.01)  # the right point still works
    assert s.getRealStatus(2) == pytest.approx(0.02)  # fmi2LastSuccessfulTime


def test_singular_model_is_refused_at_initialisation(tmd):
    s = tmd.slave
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    tmd.set_values({"m1": 5e-324})  # inside (0, inf): allowed by the table, singular model
    msg = refused(tmd, s.exitInitializationMode)
    assert "initialisation failed" in msg and "singular" in msg and "m1" in msg
    assert "initialisation mode" in refused(tmd, s.doStep, 0.0, 0.01)


def test_extreme_values_never_give_non_finite_outputs_with_ok(tmd):
    """The issue's example: M_pitch = 1.7e308 then k = 1e20. Every call either succeeds with
    finite outputs or is refused with a message and changes nothing."""
    outs = [v.valueReference for v in tmd.md.modelVariables if v.causality == "output"]
    s = _start(tmd, {"z1_0": 1.0})
    t = 0.0
    for name, value in (("M_pitch", 1.7e308), ("k", 1e20), ("c", 1e300), ("F_heave", -1e308),
                        ("k", 1e300)):
        before = s.getReal(outs)
        try:
            s.setReal([tmd.vr[name]], [value])
        except FMICallException:
            assert s.getReal(outs) == before and tmd.messages
            tmd.messages.clear()
            continue
        for _ in range(50):
            try:
                s.doStep(t, 0.01)
            except FMICallException:
                assert tmd.messages
                tmd.messages.clear()
                break
            t += 0.01
            assert all(math.isfinite(x) for x in s.getReal(outs))
    assert all(math.isfinite(x) for x in s.getReal(outs))


@pytest.mark.parametrize("dt", [1e-13, 1e-15, 1e-300])
def test_tiny_steps_are_legal_in_the_nonlinear_path(tmd, dt):
    s = _start(tmd, {"z1_0": 1.0, "nonlinear": True})
    t = 0.0
    for _ in range(3):
        s.doStep(t, dt)
        t += dt
    heave, vel = s.getReal([tmd.vr["heave"], tmd.vr["heave_velocity"]])
    assert heave == pytest.approx(1.0, abs=1e-12) and abs(vel) < 1e-6


def test_huge_nonlinear_step_is_refused_quickly(tmd):
    import time

    from floatdamp.engine.schedule import MAX_STEP

    s = _start(tmd, {"z1_0": 1.0, "nonlinear": True})
    t0 = time.perf_counter()
    assert f"at most {MAX_STEP:g} s" in refused(tmd, s.doStep, 0.0, 1e6)  # beyond the bound
    assert time.perf_counter() - t0 < 0.5
    s.doStep(0.0, 0.01)
    s = _start(tmd, {"z1_0": 1.0, "nonlinear": True, "k": 1e11})  # stiff: the sub-step cap
    t0 = time.perf_counter()
    assert "sub-steps" in refused(tmd, s.doStep, 0.0, MAX_STEP)
    assert time.perf_counter() - t0 < 5.0


def test_errors_are_logged_with_logging_off(tmd):
    s = tmd.slave
    s.setDebugLogging(False, [])
    try:
        for call, args in ((s.getReal, ([999],)), (s.doStep, (0.0, 0.01)),
                           (s.setReal, ([tmd.vr["k"]], [-1.0])), (s.cancelStep, ()),
                           (s.getString, ([0],))):
            s.reset()
            assert refused(tmd, call, *args)
    finally:
        s.setDebugLogging(True, [])
        s.reset()


def test_fixed_parameter_after_initialisation(tmd):
    s = _start(tmd, {"z1_0": 1.0})
    s.setReal([tmd.vr["z1_0"]], [1.0])  # its current value: accepted, changes nothing
    assert "fixed parameter" in refused(tmd, s.setReal, [tmd.vr["z1_0"]], [2.0])
    assert "fixed parameter" in refused(tmd, s.setInteger, [tmd.vr["mooring_model"]], [1])
    s.doStep(0.0, 0.01)  # neither poisons the next step
    assert s.getReal([tmd.vr["z1_0"]]) == [1.0]


def _state_blob(r):
    s = _start(r, {"z1_0": 1.0, "theta1_0": 0.02, "nonlinear": True})
    for i in range(5):
        s.doStep(i * 0.1, 0.1)
    return s, s.serializeFMUstate(s.getFMUstate())


def test_every_corrupted_state_byte_is_refused_or_valid(tmd):
    """Flip every byte of a serialised state in turn: a flip in the frame is refused by its
    checksum; a flip in the model's payload, re-framed with a valid checksum, either
    deserialises to a state that restores and steps with finite outputs, or is refused with
    a message by the model's own checks; never a crash. Truncated, extended and foreign bytes
    are refused."""
    outs = [v.valueReference for v in tmd.md.modelVariables if v.causality == "output"]
    s, blob = _state_blob(tmd)
    ref = s.getReal(outs)
    payload = state_payload(blob, tmd.md.guid)
    for i in (0, 20, len(blob) - 1):  # tag, GUID, checksum
        bad = bytearray(blob)
        bad[i] ^= 0xA5
        assert "fmi2DeSerializeFMUstate" in refused(tmd, s.deSerializeFMUstate, bytes(bad))
    n_refused = 0
    for i in range(len(payload)):
        flipped = bytearray(payload)
        flipped[i] ^= 0xA5
        bad = reframe_state(blob, tmd.md.guid, bytes(flipped))
        tmd.messages.clear()
        try:
            st = s.deSerializeFMUstate(bytes(bad))
        except FMICallException:
            assert tmd.messages
            n_refused += 1
            continue
        try:
            s.setFMUstate(st)
            t = s.getRealStatus(2)
            s.doStep(t, 0.1)
            assert all(math.isfinite(x) for x in s.getReal(outs))
        except FMICallException:
            assert tmd.messages
        s.freeFMUstate(st)
    assert n_refused > len(payload) // 4  # the layout and most numbers are checked
    for bad in (blob[:-1], blob + b"x", bytes(len(blob))):
        assert "fmi2DeSerializeFMUstate" in refused(tmd, s.deSerializeFMUstate, bad)
    st = s.deSerializeFMUstate(blob)
    s.setFMUstate(st)
    assert s.getReal(outs) == ref


def test_foreign_and_freed_state_pointers_are_refused(tmd):
    from ctypes import c_void_p

    s, blob = _state_blob(tmd)
    st = s.getFMUstate()
    stale = c_void_p(st.value)
    s.freeFMUstate(st)
    assert "not an FMU state" in refused(tmd, s.setFMUstate, stale)
    assert "not an FMU state" in refused(tmd, s.setFMUstate, c_void_p(12345))
    assert "NULL" in refused(tmd, s.setFMUstate, None)


@pytest.mark.parametrize("config, nonlinear", [("tmd", False), ("tid", True),
                                               ("tmd_inerter", False)])
def test_declared_output_dependencies_are_the_direct_feedthrough(native_dir, tmp_path, config,
                                                                  nonlinear):
    """ModelStructure declares which outputs depend directly on the inputs (the tower-base
    moment through the hub force and the accelerations; the damper forces where an inerter
    at the column top couples them to the platform's acceleration: examples/networks/
    tmd_inerter.toml's, not the TMD's or the TID's, whose inerter ends at a massless node)
    and that the others depend on none: setting an input between two steps moves no output
    that does not declare it (so hosts see no algebraic loop through hub_velocity), and each
    declared output is moved by some input."""
    if config == "tmd_inerter":
        from floatdamp.mechanics.networks import load_network
        from floatdamp.harness.fmus.native import build_native_fmu

        root = Path(__file__).resolve().parents[1]
        name = load_network(root / "examples" / "networks" / "tmd_inerter.toml").name
        r = FMURunner(build_native_fmu(name, tmp_path))
    else:
        r = FMURunner(native_dir / f"{FMU_NAMES[config]}.fmu")
    md = r.md
    declared = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    forces = ({"damper_force_2", "damper_force_3", "damper_force_4"}
              if config == "tmd_inerter" else set())
    assert {n for n, deps in declared.items() if deps} == {"tower_base_moment"} | forces
    assert all(deps in (set(), set(inputs)) for deps in declared.values())
    tmd = r
    s = _start(tmd, {"z1_0": 0.5, "theta1_0": 0.02, "nonlinear": nonlinear})
    for i in range(5):
        s.doStep(i * 0.1, 0.1)
    names = list(declared)
    vrs = [tmd.vr[n] for n in names]
    moved_by_any = set()
    for inp, value in zip(inputs, (2e5, 3e5, 4e6, 5e5)):
        before = s.getReal(vrs)
        s.setReal([tmd.vr[inp]], [value])
        after = s.getReal(vrs)
        moved = {n for n, a, b in zip(names, before, after) if a != b}
        assert moved <= {n for n, deps in declared.items() if inp in deps}, inp
        moved_by_any |= moved
        s.setReal([tmd.vr[inp]], [0.0])
    assert moved_by_any == {n for n, deps in declared.items() if deps}
    r.close()
