"""The native Rotor5MW FMU (fmu_src/native/rotor_model.c, harness/fmus/native_rotor.py): the Python
Rotor5MW's interface and numbers (1e-9 over one hour of turbulent wind with an oscillating hub),
ROSCO private per instance, its output logged and never printed, refusals; 1,000 fuzzed
sessions."""
import json
import os
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from test_fmu_fuzz import _assert_clean, _run_batches

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not available")

OUTPUTS = ("thrust", "rotor_speed", "blade_pitch", "generator_torque", "generator_power",
           "aero_power")
#: the floating controller of `system --controller floating` (floatdamp.harness.system.ssp), oc4's pitch mode
FLOATING = {"pitch_loop_frequency": 0.232, "pitch_loop_damping": 1.0,
            "floating_feedback_gain": -0.07, "floating_filter_frequency": 0.247,
            "peak_shaving": 0}


@pytest.fixture(scope="module")
def rotors(tmp_path_factory):
    from floatdamp.harness.fmus.native_rotor import build_native_rotor_fmu

    out = tmp_path_factory.mktemp("rotor")
    return {"native": build_native_rotor_fmu(out / "native"),
            "fmi3": build_native_rotor_fmu(out / "fmi3", fmi=3)}


class Native:
    """The native FMU through fmpy, driven as RotorStepper is (set, initialise, step)."""

    def __init__(self, fmu, name="rotor", logger=None):
        self.md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.integer = {v.name for v in self.md.modelVariables if v.type == "Integer"}
        self.dir = extract(str(fmu))
        self.s = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir, instanceName=name,
                           modelIdentifier="Rotor5MW")
        if logger is None:
            self.s.instantiate()
        else:
            from floatdamp.harness.evaluation.fmu_runner import _callbacks, register_logger

            self.logger = logger  # the registry holds it weakly
            register_logger(name, logger)
            self.s.instantiate(callbacks=_callbacks(), loggingOn=True)
        self.s.setupExperiment(startTime=0.0)
        self.s.enterInitializationMode()

    def set(self, name, value):
        if name in self.integer:
            self.s.setInteger([self.vr[name]], [int(value)])
        else:
            self.s.setReal([self.vr[name]], [float(value)])

    def start(self):
        self.s.exitInitializationMode()

    def step(self, t, h, wind, hub):
        self.s.setReal([self.vr["wind_speed"], self.vr["hub_velocity"]], [wind, hub])
        self.s.doStep(t, h)
        return self.s.getReal([self.vr[o] for o in OUTPUTS])

    def close(self):
        self.s.terminate()
        self.s.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def _inputs(duration, h=0.025, mean=13.0, seed=5):
    """Kaimal turbulence (TI 0.12, the Python Wind's PyConTurb record) and a hub oscillating at
    oc4's pitch and a wave period: what the platform feeds the rotor."""
    from floatdamp.aero.wind import WindField

    field = WindField(mean, 0.12, seed, record_length=duration + 10.0)
    t = np.arange(int(round(duration / h))) * h
    wind = np.array([field.speed(x) for x in t])
    hub = 0.8 * np.sin(2 * np.pi * t / 26.8) + 0.2 * np.sin(2 * np.pi * t / 9.0)
    return t, wind, hub


def _run_native(fmu, params, t, wind, hub, h=0.025):
    rotor = Native(fmu)
    for k, v in params.items():
        rotor.set(k, v)
    rotor.set("wind_speed", wind[0])
    rotor.set("hub_velocity", hub[0])
    rotor.start()
    out = np.array([rotor.step(t[i], h, wind[i], hub[i]) for i in range(len(t))])
    rotor.close()
    return out


def _run_python(params, t, wind, hub, h=0.025):
    from floatdamp.aero.rotor import RotorStepper

    rotor = RotorStepper()
    for k, v in {**params, "wind_speed": wind[0], "hub_velocity": hub[0]}.items():
        assert rotor.set(k, v) is None
    assert rotor.initialize(0.0) is None
    out = np.empty((len(t), len(OUTPUTS)))
    for i in range(len(t)):
        rotor.set("wind_speed", wind[i])
        rotor.set("hub_velocity", hub[i])
        assert rotor.step(t[i], h) is None
        out[i] = [rotor.get(o) for o in OUTPUTS]
    rotor.close()
    return out


def test_the_interface_is_the_python_rotors_and_carries_rosco(rotors):
    """Validated by fmpy (FMI 2.0 and 3.0); the Python Rotor5MW's variables (names, value
    references, causalities, units, starts); ROSCO's library, runtime and inputs in
    resources/rosco, the C sources listed; nothing of Python; no FMU states."""
    from floatdamp.aero.rotor import ROTOR_VARIABLES

    for key in ("native", "fmi3"):
        assert validate_fmu(str(rotors[key])) == [], key
    md = read_model_description(str(rotors["native"]))
    assert [(v.name, v.valueReference, v.causality, v.unit or "")
            for v in md.modelVariables] == [(v.name, i, v.causality, v.unit)
                                            for i, v in enumerate(ROTOR_VARIABLES)]
    assert [u.dependencies for u in md.outputs] == [[]] * len(OUTPUTS)
    assert not md.coSimulation.canGetAndSetFMUstate
    assert md.defaultExperiment.stopTime == "3600.0"
    with zipfile.ZipFile(rotors["native"]) as z:
        names = z.namelist()
    assert "binaries/linux64/Rotor5MW.so" in names
    for f in ("libdiscon.so", "DISCON.IN", "Cp_Ct_Cq.NREL5MW.txt"):
        assert f"resources/rosco/{f}" in names
    assert any(n.startswith("resources/rosco/runtime/libgfortran") for n in names)
    assert "sources/rotor_model.c" in names and "sources/rotor_model.h" in names
    assert not any("python" in n.lower() or n.endswith(".py") for n in names)


@pytest.mark.parametrize("params,duration", [(FLOATING, 3600.0), ({}, 600.0)],
                         ids=["floating-hour", "shipped-10min"])
def test_one_hour_equals_the_python_rotor(rotors, params, duration):
    """One hour at 0.025 s of Kaimal wind around 13 m/s (ROSCO switching between its regions)
    with the hub oscillating: every output equals the Python Rotor5MW's to 1e-9 of its range,
    with the floating tuning (gain schedule and floating feedback made by the C file from the
    generated tuning data); and ten minutes with ROSCO's shipped controller."""
    t, wind, hub = _inputs(duration)
    nat = _run_native(rotors["native"], params, t, wind, hub)
    py = _run_python(params, t, wind, hub)
    scale = np.max(np.abs(py), axis=0)
    assert np.all(np.max(np.abs(nat - py), axis=0) <= 1e-9 * scale)
    # a real run: the pitch loop acted and the rotor stayed near rated speed
    assert np.ptp(py[:, OUTPUTS.index("blade_pitch")]) > 3.0
    assert abs(np.mean(py[:, OUTPUTS.index("rotor_speed")]) - 12.1) < 0.5


def test_fmi3_equals_fmi2(rotors):
    t, wind, hub = _inputs(120.0)
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(rotors["fmi3"]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    folder = extract(str(rotors["fmi3"]))
    s = FMU3Slave(guid=md.guid, unzipDirectory=folder, instanceName="r3",
                  modelIdentifier="Rotor5MW")
    s.instantiate()
    s.setFloat64([vr["wind_speed"], vr["hub_velocity"]], [wind[0], hub[0]])
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    out = []
    for i in range(len(t)):
        s.setFloat64([vr["wind_speed"], vr["hub_velocity"]], [wind[i], hub[i]])
        s.doStep(t[i], 0.025)
        out.append(s.getFloat64([vr[o] for o in OUTPUTS]))
    s.terminate()
    s.freeInstance()
    shutil.rmtree(folder, ignore_errors=True)
    assert np.array_equal(np.array(out), _run_native(rotors["native"], {}, t, wind, hub))


def test_two_instances_in_one_process_equal_each_alone(rotors):
    """At 7 and 16 m/s, stepped alternately in one process, each equals itself run alone bit
    for bit: each instance has its own copy of ROSCO's state."""
    t = np.arange(2400) * 0.025
    hub = 0.5 * np.sin(2 * np.pi * t / 26.8)
    alone = {v: _run_native(rotors["native"], {}, t, np.full(t.size, v), hub) for v in (7, 16)}
    a, b = Native(rotors["native"], "a"), Native(rotors["native"], "b")
    for r, v in ((a, 7.0), (b, 16.0)):
        r.set("wind_speed", v)
        r.set("hub_velocity", hub[0])
        r.start()
    together = {7: [], 16: []}
    for i in range(t.size):
        together[7].append(a.step(t[i], 0.025, 7.0, hub[i]))
        together[16].append(b.step(t[i], 0.025, 16.0, hub[i]))
    a.close()
    b.close()
    for v in (7, 16):
        assert np.array_equal(np.array(together[v]), alone[v])
    # and the two operating points are the rotor's: region 2 at 7 m/s, pitched at 16 m/s
    assert alone[7][-1, OUTPUTS.index("blade_pitch")] < 1.0
    assert alone[16][-1, OUTPUTS.index("blade_pitch")] > 8.0


#: a native rotor at 12 m/s whose messages go to `msgs`, initialised (the scripts' start)
_LOGGED_ROTOR = """
from test_native_rotor import Native
msgs = []
class Log:
    def log_message(self, status, text):
        msgs.append((status, text))
r = Native({fmu!r}, {name!r}, Log())
r.set("wind_speed", 12.0)
r.start()
"""

_QUIET_SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
""" + _LOGGED_ROTOR + """
for i in range(40):
    r.step(i * 0.025, 0.025, 12.0, 0.0)
r.close()
print("JSON" + __import__("json").dumps(msgs))
"""


_THREADS_SCRIPT = """
import sys, threading
sys.path.insert(0, {tests!r})
import numpy as np
from test_native_rotor import Native
def run(wind, out):
    r = Native({fmu!r}, "w%g" % wind)
    r.set("wind_speed", wind)
    r.start()
    out[wind] = np.array([r.step(i * 0.025, 0.025, wind, 0.0) for i in range(800)])
    r.close()
alone, together = {{}}, {{}}
for w in (7.0, 16.0):
    run(w, alone)
threads = [threading.Thread(target=run, args=(w, together)) for w in (7.0, 16.0)]
for t in threads:
    t.start()
for t in threads:
    t.join()
print("equal", all(np.array_equal(alone[w], together[w]) for w in alone))
"""


def test_instances_stepping_in_parallel_threads_keep_the_hosts_stdout(rotors):
    """Two instances stepped at once in two threads (as libcosim steps its FMUs): each
    ROSCO call's redirection of standard output is one at a time in the process, so the
    host's standard output survives (a lost race would leave it in a capture file) and each
    instance equals itself run alone."""
    script = _THREADS_SCRIPT.format(tests=os.path.dirname(__file__), fmu=str(rotors["native"]))
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.splitlines() == ["equal True"], proc.stdout[-2000:]


def test_rosco_output_goes_to_the_logger_not_stdout(rotors, tmp_path):
    """ROSCO's banner reaches the FMI logger as information, and the host's standard output
    holds only what the host printed; no file is left in the temporary folder."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    script = _QUIET_SCRIPT.format(tests=os.path.dirname(__file__), fmu=str(rotors["native"]),
                                  name="quiet")
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          env={**os.environ, "TMPDIR": str(tmp)}, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = proc.stdout.splitlines()
    assert len(lines) == 1 and lines[0].startswith("JSON"), proc.stdout[:2000]
    msgs = json.loads(lines[0][4:])
    assert any(status == 0 and "Running ROSCO-2.10.6" in text for status, text in msgs)
    # the shipped file's empty notch-filter arrays are a note, not a warning
    assert not any(status == 1 and "F_NotchFreqs" in text for status, text in msgs)
    assert list(tmp.iterdir()) == []


_HOST_THREAD_SCRIPT = """
import json, os, sys, threading
sys.path.insert(0, {tests!r})
if {scipy_first!r}:
    import scipy.linalg  # its wheel's libgfortran: the soname of ROSCO's runtime, loaded first
""" + _LOGGED_ROTOR + """
stop, written = threading.Event(), []
def host_prints():  # the host's own output on another thread, while ROSCO runs
    while not stop.is_set():
        line = "host %d\\n" % len(written)
        os.write(1, line.encode())
        written.append(line)
writer = threading.Thread(target=host_prints)
writer.start()
for i in range(2000):
    r.step(i * 0.025, 0.025, 12.0, 0.0)
stop.set()
writer.join()
r.close()
os.write(1, ("JSON" + json.dumps([len(written), msgs]) + "\\n").encode())
"""


@pytest.mark.parametrize("scipy_first", [False, True], ids=["own-runtime", "scipy-runtime"])
def test_the_hosts_output_from_other_threads_stays_the_hosts(rotors, scipy_first):
    """ROSCO's standard output is taken from its Fortran runtime's writes on the thread of the
    DISCON call, not by sending descriptor 1 elsewhere: a host thread printing all the while
    ROSCO steps (2,000 steps) has every line on its standard output, none in the FMU's
    messages, and ROSCO's banner still reaches the logger, with the runtime the FMU ships or
    with scipy's of the same soname loaded first (as in `floatdamp cosim`'s child)."""
    script = _HOST_THREAD_SCRIPT.format(tests=os.path.dirname(__file__), name="host",
                                        fmu=str(rotors["native"]), scipy_first=scipy_first)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = proc.stdout.splitlines()
    assert lines and lines[-1].startswith("JSON"), proc.stdout[-2000:]
    n, msgs = json.loads(lines[-1][4:])
    assert n > 100  # the writer ran while ROSCO stepped
    assert lines[:-1] == [f"host {i}" for i in range(n)]
    assert not any("host " in text for _status, text in msgs)
    assert any(status == 0 and "Running ROSCO-2.10.6" in text for status, text in msgs)


def test_refusals(rotors):
    """Out-of-range values refused by name (initialisation then fails); a parameter cannot
    change after initialisation; a step beyond 10 s and FMU states are refused; a parked
    rotor stays at zero speed and an idling one keeps its speed."""
    messages = []

    class Log:
        def log_message(self, status, text):
            messages.append(text)

    r = Native(rotors["native"], "refusals", Log())
    with pytest.raises(FMICallException):
        r.set("controller_dt", 0.5)
    assert any("controller_dt" in m and "0.1" in m for m in messages)
    with pytest.raises(FMICallException):
        r.start()
    r.set("controller_dt", 0.0125)
    r.set("wind_speed", 10.0)
    r.start()
    with pytest.raises(FMICallException):
        r.set("peak_shaving", 0)
    with pytest.raises(FMICallException):
        r.s.doStep(0.0, 11.0)
    with pytest.raises(FMICallException):
        r.s.getFMUstate()
    assert any("FMU states" in m or "FMUstate" in m for m in messages)
    r.step(0.0, 0.025, 10.0, 0.0)
    r.close()
    for state, speed in ((1, 0.0), (2, 5.0)):
        p = Native(rotors["native"], f"state{state}")
        p.set("rotor_state", state)
        p.set("initial_rotor_speed", 5.0)
        p.set("wind_speed", 20.0)
        p.start()
        out = [p.step(i * 0.025, 0.025, 20.0, 0.0) for i in range(100)]
        p.close()
        assert all(o[OUTPUTS.index("rotor_speed")] == speed for o in out)
        assert all(o[OUTPUTS.index("thrust")] == 0.0 and o[OUTPUTS.index("blade_pitch")] == 90.0
                   for o in out)


def test_fmpy_rebuilds_it_from_its_sources(rotors, tmp_path):
    """fmpy's source-FMU builder (CMake) compiles the binary from the FMU's sources/ (its
    SourceFiles) and the rebuilt rotor steps two minutes of turbulence bit for bit as built."""
    from fmpy.build import build_platform_binary

    if shutil.which("cmake") is None:
        pytest.skip("cmake not available (pip install cmake)")
    unzipped = tmp_path / "u"
    with zipfile.ZipFile(rotors["native"]) as z:
        z.extractall(unzipped)
    (unzipped / "binaries" / "linux64" / "Rotor5MW.so").unlink()
    build_platform_binary(str(unzipped))
    rebuilt = tmp_path / "Rotor5MW.fmu"
    with zipfile.ZipFile(rebuilt, "w") as z:
        for f in sorted(unzipped.rglob("*")):
            if f.is_file():
                z.write(f, f.relative_to(unzipped).as_posix())
    t, wind, hub = _inputs(120.0)
    assert np.array_equal(_run_native(rebuilt, FLOATING, t, wind, hub),
                          _run_native(rotors["native"], FLOATING, t, wind, hub))


def test_build_native_writes_the_whole_turbine(tmp_path):
    """`floatdamp build --native` (no --config): beside the platform FMUs, the native Wind and
    Rotor5MW, FMI 2.0 or 3.0 as asked."""
    from floatdamp.harness.cli.build import build_native_turbine

    said = []
    for fmi in (2, 3):
        paths = build_native_turbine(tmp_path / str(fmi), fmi, said.append)
        assert [p.name for p in paths] == ["Wind.fmu", "Rotor5MW.fmu"]
        for p in paths:
            assert read_model_description(str(p)).fmiVersion == f"{fmi}.0"
    assert len(said) == 4 and all(m.startswith("built ") for m in said)


def test_native_rotor_survives_random_sessions(rotors):
    _assert_clean(_run_batches([rotors["native"]], 1000, timeout=400), 1000)
