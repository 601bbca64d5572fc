"""Issue 19, FMU items: bounded steps, the mass-ratio floor, freed instances, where warnings
go, and the memory a Rotor5MW instance leaves behind.

The FMUs are driven through raw ctypes bindings (``test_fmu_fuzz.Binding``: every status and
every logged (status, message) as the FMU gives them).
"""
from __future__ import annotations

import math
import subprocess
import sys
import time
from pathlib import Path

import pytest

from test_fmu_fuzz import ERROR, OK, WARNING, Binding

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def turbine_dir(tmp_path_factory):
    from floatdamp.harness.fmus.turbine_build import build_rotor_fmu, build_wind_fmu

    out = tmp_path_factory.mktemp("turbine")
    build_rotor_fmu(out)
    build_wind_fmu(out)
    return out


class Instance:
    """One instance of one FMU through a Binding."""

    def __init__(self, fmu: Path, workdir: Path):
        from ctypes import byref

        self.b = Binding(fmu, workdir)
        self.b.messages.clear()
        self.c = self.b.instantiate(b"hardening", 1, self.b.md.guid.encode(), self.b.resources,
                                    byref(self.b.cbs), 0, 1)  # logging on: info and warnings
        assert self.c

    def status(self, call, *args):
        self.b.messages.clear()
        return call(self.c, *args)

    def messages(self):
        return " | ".join(m for _, m in self.b.messages)

    def set(self, values: dict) -> int:
        from ctypes import c_double, c_int, c_uint

        worst = OK
        for name, value in values.items():
            var = self.b.vr[name]
            vr = (c_uint * 1)(var.valueReference)
            arr = (c_double * 1)(value) if var.type == "Real" else (c_int * 1)(int(value))
            worst = max(worst, self.b.set[var.type](self.c, vr, 1, arr))
        return worst

    def start(self, values=None) -> int:
        b = self.b
        assert b.setup(self.c, 0, 0.0, 0.0, 0, 0.0) == OK
        assert b.enter(self.c) == OK
        assert self.set(values or {}) == OK, self.messages()
        b.messages.clear()
        return b.exit(self.c)

    def get(self, name: str) -> float:
        from ctypes import c_double, c_uint

        val = (c_double * 1)()
        assert self.b.get["Real"](self.c, (c_uint * 1)(self.b.vr[name].valueReference), 1,
                                  val) == OK
        return val[0]

    def step(self, t: float, dt: float) -> int:
        return self.status(self.b.do_step, t, dt, 1)

    def free(self):
        self.b.free_instance(self.c)


# ---------------------------------------------------------------------- item 1: step bounds
def _bounds():
    from floatdamp.aero import rotor, wind
    from floatdamp.engine import schedule

    return {"platform": schedule.MAX_STEP, "Rotor5MW": rotor.MAX_STEP, "Wind": wind.MAX_STEP,
            "HarmonicForce": 100.0}


def _fmus(fmu_dir, native_dir, turbine_dir):
    out = [(p, "platform") for d in (fmu_dir, native_dir) for p in sorted(d.glob("Semisub*.fmu"))]
    out += [(turbine_dir / "Rotor5MW.fmu", "Rotor5MW"), (turbine_dir / "Wind.fmu", "Wind"),
            (fmu_dir / "HarmonicForce.fmu", "HarmonicForce")]
    return out


def test_harmonic_force_declares_the_platform_bound():
    from floatdamp.engine import schedule

    src = (ROOT / "fmu_src" / "harmonic_force_fmu.py").read_text()
    assert f"MAX_STEP = {schedule.MAX_STEP!r}" in src  # it bundles no core to import it from


def test_every_fmu_refuses_a_step_beyond_its_bound_at_once(fmu_dir, native_dir, turbine_dir,
                                                           tmp_path):
    bounds = _bounds()
    for fmu, family in _fmus(fmu_dir, native_dir, turbine_dir):
        bound = bounds[family]
        inst = Instance(fmu, tmp_path / fmu.parent.name)
        assert inst.start() in (OK, WARNING), inst.messages()
        for dt in (math.nextafter(bound, math.inf), 1e4, 1e300, 1.7e308):
            t0 = time.perf_counter()
            st = inst.step(0.0, dt)
            took = time.perf_counter() - t0
            assert st == ERROR and took < 0.5, (fmu.name, dt, st, took)
            assert f"at most {bound:g} s" in inst.messages(), (fmu.name, inst.messages())
        assert inst.step(0.0, 0.01) in (OK, WARNING), (fmu.name, inst.messages())  # no trace
        inst.free()


@pytest.mark.parametrize("kind", ["python", "native"])
def test_a_step_at_the_bound_in_waves_with_drag_is_taken_and_bounded(fmu_dir, native_dir,
                                                                       tmp_path, kind):
    """The issue's case: regular waves and Morison drag, where every step is split into
    0.05 s sub-steps (1e4 s: 2e5 of them on main); at the bound, 2000."""
    from floatdamp.engine.schedule import MAX_STEP

    fmu = (fmu_dir if kind == "python" else native_dir) / "SemisubTMD.fmu"
    inst = Instance(fmu, tmp_path)
    assert inst.start({"wave_model": 1, "wave_height": 2.0, "wave_period": 10.0,
                       "viscous_drag": 1}) == OK, inst.messages()
    t0 = time.perf_counter()
    assert inst.step(0.0, 1e4) == ERROR
    assert time.perf_counter() - t0 < 0.5
    t0 = time.perf_counter()
    assert inst.step(0.0, MAX_STEP) == OK, inst.messages()
    took = time.perf_counter() - t0
    assert took < 20.0 and abs(inst.get("heave")) < 5.0
    print(f"\n{kind}: one {MAX_STEP:g} s step in regular waves with drag took {took:.2f} s")
    inst.free()


# ---------------------------------------------------------------------- item 2: mass ratio
@pytest.mark.parametrize("config", ["tmd", "tid"])
def test_mass_ratio_floor_is_declared_once_and_kept_alike(fmu_dir, native_dir, config):
    from fmpy import read_model_description

    from conftest import FMU_NAMES
    from floatdamp.engine.variables import MASS_RATIO_FMU_MIN
    from floatdamp.harness.evaluation.fmu_runner import FMURunError, FMURunner

    name = FMU_NAMES[config]
    lows = set()
    for d in (fmu_dir, native_dir):
        var = {v.name: v for v in read_model_description(str(d / f"{name}.fmu")).modelVariables}
        lows.add(float(var["mass_ratio"].min))
    assert lows == {MASS_RATIO_FMU_MIN}
    ic = {"z1_0": 1.0, "theta1_0": 0.05}
    with FMURunner(fmu_dir / "SemisubBaseline.fmu") as base:
        ref = base.run(ic, 3000, 0.01, outputs=("heave", "pitch"))
    ic["J_damper"] = 1e-3  # the dampers' own pitch inertia, not scaled by mass_ratio
    got = {}
    for kind, d in (("python", fmu_dir), ("native", native_dir)):
        with FMURunner(d / f"{name}.fmu") as r:
            for mu in (1e-300, 5e-324, math.nextafter(MASS_RATIO_FMU_MIN, 0.0)):
                with pytest.raises(FMURunError, match=r"mass_ratio = .* is not allowed"):
                    r.run({**ic, "mass_ratio": mu}, 10, 0.01)
            got[kind] = r.run({**ic, "mass_ratio": MASS_RATIO_FMU_MIN}, 3000, 0.01,
                              outputs=("heave", "pitch"))
    # at the floor both kinds give the baseline's answer within the dampers' O(mu) effect
    for kind in got:
        assert abs(got[kind][:, 0] - ref[:, 0]).max() < 5.0 * MASS_RATIO_FMU_MIN
        assert abs(got[kind][:, 1] - ref[:, 1]).max() < 5.0 * MASS_RATIO_FMU_MIN * 0.05
    assert abs(got["python"] - got["native"]).max() < 1e-8


# ---------------------------------------------------------------------- item 3: freed instances
_FREED = """
import sys
from ctypes import byref, c_double, c_uint
from pathlib import Path
sys.path.insert(0, {tests!r})
from test_fmu_fuzz import Binding
b = Binding(Path({fmu!r}), Path({work!r}))
c = b.instantiate(b"x", 1, b.md.guid.encode(), b.resources, byref(b.cbs), 0, 0)
assert b.setup(c, 0, 0.0, 0.0, 0, 0.0) == 0 and b.enter(c) == 0 and b.exit(c) == 0
assert b.do_step(c, 0.0, 0.01, 1) == 0
b.free_instance(c)
print("step", b.do_step(c, 0.01, 0.01, 1), flush=True)
val = (c_double * 1)()
print("get", b.get["Real"](c, (c_uint * 1)(0), 1, val), flush=True)
b.free_instance(c)
print("freed twice", flush=True)
other = b.instantiate(b"y", 1, b.md.guid.encode(), b.resources, byref(b.cbs), 0, 0)
assert b.setup(other, 0, 0.0, 0.0, 0, 0.0) == 0 and b.enter(other) == 0
print("fresh", b.exit(other), b.do_step(other, 0.0, 0.01, 1), flush=True)
b.free_instance(other)
"""


@pytest.mark.parametrize("name", ["SemisubTMD", "SemisubBaseline"])
def test_native_fmu_refuses_a_freed_instance(native_dir, tmp_path, name):
    code = _FREED.format(tests=str(ROOT / "tests"), fmu=str(native_dir / f"{name}.fmu"),
                         work=str(tmp_path))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, (proc.returncode, proc.stdout, proc.stderr[-2000:])
    assert proc.stdout.split("\n")[:4] == ["step 3", "get 3", "freed twice", "fresh 0 0"]


# ---------------------------------------------------------------------- item 4: warnings
_OVERFLOW = """
import sys
from ctypes import byref, c_double, c_uint
from pathlib import Path
sys.path.insert(0, {tests!r})
from test_fmu_fuzz import Binding
b = Binding(Path({fmu!r}), Path({work!r}))
c = b.instantiate(b"x", 1, b.md.guid.encode(), b.resources, byref(b.cbs), 0, 1)
assert b.setup(c, 0, 0.0, 0.0, 0, 0.0) == 0 and b.enter(c) == 0
vr = (c_uint * 1)(b.vr["z1_0"].valueReference)
print("set", b.set["Real"](c, vr, 1, (c_double * 1)(1.7e308)))
print("exit", b.exit(c))
print("step", b.do_step(c, 0.0, 0.01, 1))
for status, text in b.messages:
    print("LOG", status, text)
b.free_instance(c)
"""


def test_an_overflowing_start_value_is_refused_by_a_message_not_on_stderr(fmu_dir, tmp_path):
    """z1_0 = 1.7e308 overflows the outputs: the engine refuses the initialisation with
    fmi2Error and a message naming the output, and the step after it; nothing reaches the
    host's standard error."""
    code = _OVERFLOW.format(tests=str(ROOT / "tests"), fmu=str(fmu_dir / "SemisubTMD.fmu"),
                                 work=str(tmp_path))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Warning" not in proc.stderr, proc.stderr
    logs = [ln for ln in proc.stdout.splitlines() if ln.startswith("LOG")]
    assert "exit 3" in proc.stdout and "step 3" in proc.stdout
    assert any(ln.startswith("LOG 3 initialisation failed") and "not finite" in ln
               for ln in logs), proc.stdout


def test_rotor_initialises_with_ok_and_logs_rosco_banner_as_information(turbine_dir, tmp_path):
    inst = Instance(turbine_dir / "Rotor5MW.fmu", tmp_path)
    assert inst.start() == OK, inst.b.messages
    banner = [(st, m) for st, m in inst.b.messages if "Running ROSCO" in m]
    assert len(banner) == 1 and banner[0][0] == OK
    assert "F_NotchFreqs" in banner[0][1]  # ROSCO's note on the empty arrays, with it
    assert not [m for st, m in inst.b.messages if st != OK]
    inst.free()


def test_real_rosco_warnings_stay_warnings():
    from floatdamp.aero.rotor import rosco_notices

    lines = ["Running ROSCO-2.10.6", "Developed in collaboration: NREL",
             "ROSCO Warning: Did not find correct size F_NotchFreqs in input file.  Using "
             "default value of [ 0.0 ]",
             "ROSCO Warning: Did not find correct size F_FlpCornerFreq in input file.",
             "WARNING: the wind speed estimator is outside its operating range"]
    got = rosco_notices(lines, frozenset({"F_NotchFreqs"}))
    assert got == [(False, "\n".join(lines[:3])), (True, lines[3]), (True, lines[4])]
    # an array the file does declare non-empty: its size note is a real warning
    assert rosco_notices(lines[2:3]) == [(True, lines[2])]


# ---------------------------------------------------------------------- item 5: memory
_CYCLES = """
import sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
md = read_model_description({fmu!r}); unzipped = extract({fmu!r})

def rss_kb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 1024

marks = {{}}
for i in range({n}):
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=f"i{{i}}")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.doStep(0.0, 0.0125)
    s.terminate()
    s.freeInstance()
    if i in ({warm}, {n} - 1):
        marks[i] = rss_kb()
print((marks[{n} - 1] - marks[{warm}]) / ({n} - 1 - {warm}))
"""

#: RSS growth allowed per instantiate/initialise/free cycle of Rotor5MW, kB: a guard against a
#: new leak, not a fix (78-91 kB on main and now). Where it goes: ROSCO about 29 kB (its
#: parameter and Cp/Ct/Cq arrays, allocated by its initialisation and never freed; a loaded
#: copy refuses a second initialisation, "This ROSCO dynamic library has already been
#: loaded", so copies cannot be reused); pythonfmu 0.7 about 28 kB (it runs the FMU script
#: again per instance and keeps every class it defines; keeping the classes or their
#: functions across instances instead made pythonfmu crash: it also drops references to
#: what it finds); the rest not traced.
ROTOR_KB_PER_CYCLE = 100.0


def test_rotor_instances_release_their_memory(turbine_dir):
    code = _CYCLES.format(fmu=str(turbine_dir / "Rotor5MW.fmu"), n=150, warm=30)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    kb = float(proc.stdout.split()[-1])
    print(f"\nRotor5MW: {kb:.1f} kB RSS per instantiate/initialise/free cycle")
    assert kb < ROTOR_KB_PER_CYCLE
