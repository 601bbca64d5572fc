"""FMI 3.0 native FMUs (`floatdamp build --native --fmi 3`): the same models through the frame's
FMI 3.0 layer (fmu_src/native/fmi3_frame.c), validated by fmpy, with the FMI 2.0 FMUs'
interface and decays."""
import math
import shutil
import zipfile
from xml.etree import ElementTree

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from floatdamp.harness.evaluation.fmu_runner import FMURunner
from floatdamp.harness.fmus.native import build_native_fmu, c_files

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not available")

FMU3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
OC4_CATENARY = {"radiation_model": 1, "viscous_drag": True, "mooring_model": 3}


@pytest.fixture(scope="module")
def fmi3(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmi3")
    return {c: build_native_fmu(c, out, fmi=3) for c in ("baseline", "tmd", "tid")}


class Session:
    """One FMI 3.0 instance run by fmpy's low-level API, the way FMURunner runs FMI 2.0."""

    def __init__(self, path, tmp_path):
        self.md = read_model_description(str(path))
        self.dir = tmp_path / path.stem
        with zipfile.ZipFile(path) as z:
            z.extractall(self.dir)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.messages = []
        self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=str(self.dir),
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName="fmi3")
        self.fmu.instantiate(logMessage=lambda env, status, cat, msg:
                             self.messages.append(msg.decode()))

    def start(self, values):
        self.fmu.enterInitializationMode(startTime=0.0)
        for name, value in values.items():
            setter = {"Float64": self.fmu.setFloat64, "Int32": self.fmu.setInt32,
                      "Boolean": self.fmu.setBoolean}[self.types[name]]
            setter([self.vr[name]], [value])
        self.fmu.exitInitializationMode()

    def steps(self, t0, dt, n, outputs):
        vr = [self.vr[o] for o in outputs]
        Y = np.empty((n, len(vr)))
        for i in range(n):
            self.fmu.doStep(t0 + i * dt, dt)
            Y[i] = self.fmu.getFloat64(vr)
        return Y

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


@pytest.mark.parametrize("config", ["baseline", "tmd", "tid"])
def test_fmi3_fmus_validate_and_declare_the_fmi2_interface(fmi3, native_dir, config):
    """fmpy's validation finds nothing; every variable has the FMI 2.0 FMU's name, value
    reference, causality, variability, unit, range and start; time is the independent
    variable; sources/buildDescription.xml lists every C file shipped."""
    from conftest import FMU_NAMES

    path = fmi3[config]
    assert validate_fmu(str(path)) == []
    md3 = read_model_description(str(path))
    md2 = read_model_description(str(native_dir / f"{FMU_NAMES[config]}.fmu"))
    assert md3.fmiVersion == "3.0" and md3.coSimulation.canGetAndSetFMUstate
    by_name = {v.name: v for v in md3.modelVariables}
    assert by_name.pop("time").causality == "independent"
    assert len(by_name) == len(md2.modelVariables)
    for v2 in md2.modelVariables:
        v3 = by_name[v2.name]
        assert (v3.valueReference, v3.causality, v3.variability, v3.unit) == \
               (v2.valueReference, v2.causality, v2.variability, v2.unit)
        assert v3.type == FMU3_TYPES[v2.type]
        for attr in ("min", "max", "start"):
            assert str(getattr(v3, attr)) == str(getattr(v2, attr)), (v2.name, attr)
    with zipfile.ZipFile(path) as z:
        listed = [e.get("name") for e in
                  ElementTree.fromstring(z.read("sources/buildDescription.xml")).iter("SourceFile")]
        shipped = sorted(n[len("sources/"):] for n in z.namelist()
                         if n.startswith("sources/") and n.endswith(".c"))
    assert sorted(listed) == shipped == sorted(f for f in c_files(3) if f.endswith(".c"))


@pytest.mark.parametrize("config, values, n, dt", [
    ("tmd", {"z1_0": 1.0}, 2500, 0.1),                                   # paper heave decay
    ("tid", {"theta1_0": math.radians(5.0), **OC4_CATENARY}, 2500, 0.1),  # oc4 pitch decay
    ("baseline", {"z1_0": 1.0, "nonlinear": True}, 500, 0.1),
    ("tmd", {"x1_0": 2.0, "radiation_model": 1, "viscous_drag": True, "mooring_model": 2},
     400, 0.025),                                                        # MoorDyn
    ("tmd", {"wave_model": 2, "wave_height": 2.5, "wave_period": 9.0, **OC4_CATENARY},
     2000, 0.05),                                                        # JONSWAP sea
])
def test_fmi3_decays_equal_the_fmi2_fmus(fmi3, native_dir, tmp_path, config, values, n, dt):
    """Every output of the FMI 3.0 FMU equals the FMI 2.0 FMU's to 1e-12 relative RMS (the
    same model and kernels behind another FMI layer: bit for bit in practice)."""
    from conftest import FMU_NAMES

    s = Session(fmi3[config], tmp_path)
    outs = [v.name for v in s.md.modelVariables if v.causality == "output"]
    s.start(values)
    y3 = s.steps(0.0, dt, n, outs)
    s.close()
    with FMURunner(native_dir / f"{FMU_NAMES[config]}.fmu") as r:
        y2 = r.run(values, n, dt, outputs=outs)
    assert np.all(np.isfinite(y3))
    scale = np.maximum(np.sqrt(np.mean(y2 ** 2, axis=0)), 1e-300)
    assert np.max(np.sqrt(np.mean((y3 - y2) ** 2, axis=0)) / scale) <= 1e-12


def test_fmi3_states_types_and_refusals(fmi3, tmp_path):
    """A serialised FMU state restores bit for bit; Int32 and Boolean values round-trip;
    time reads as the independent variable; an output, a wrong token and a step that does
    not continue are refused with a message; fmpy's own simulate_fmu runs the FMU."""
    s = Session(fmi3["tmd"], tmp_path)
    s.start({"z1_0": 1.0, "mooring_model": 3, "nonlinear": True})
    assert s.fmu.getInt32([s.vr["mooring_model"]]) == [3]
    assert s.fmu.getBoolean([s.vr["nonlinear"]]) == [True]
    s.steps(0.0, 0.1, 20, ["heave"])
    assert s.fmu.getFloat64([s.vr["time"]]) == [pytest.approx(2.0, abs=1e-12)]
    blob = s.fmu.serializeFMUState(s.fmu.getFMUState())
    first = s.steps(2.0, 0.1, 30, ["heave", "pitch"])
    s.fmu.setFMUState(s.fmu.deserializeFMUState(blob))
    assert np.array_equal(s.steps(2.0, 0.1, 30, ["heave", "pitch"]), first)
    s.messages.clear()
    with pytest.raises(Exception):
        s.fmu.setFloat64([s.vr["heave"]], [1.0])
    assert any("output" in m for m in s.messages)
    s.messages.clear()
    with pytest.raises(Exception):
        s.fmu.doStep(1.0, 0.1)  # the instance is at 5 s
    assert any("does not continue" in m for m in s.messages)
    s.close()
    bad = Session.__new__(Session)
    bad.md = read_model_description(str(fmi3["tmd"]))
    fmu = FMU3Slave(guid="{not-the-token}", unzipDirectory=str(s.dir),
                    modelIdentifier=bad.md.coSimulation.modelIdentifier, instanceName="bad")
    messages = []
    with pytest.raises(Exception, match="instantiate"):
        fmu.instantiate(logMessage=lambda env, st, cat, msg: messages.append(msg.decode()))
    assert any("wrong GUID" in m for m in messages)
    result = simulate_fmu(str(fmi3["tmd"]), start_values={"z1_0": 1.0}, stop_time=5.0,
                          step_size=0.01, output_interval=0.01, output=["heave"])
    assert len(result) == 501 and abs(result["heave"][0] - 1.0) < 1e-12


@pytest.mark.parametrize("fmi", [2, 3])
def test_fmpy_rebuilds_the_fmu_from_its_sources(fmi3, native_dir, fmi):
    """fmpy's source-FMU builder (fmpy.build.build_platform_binary, CMake) compiles the
    binary from the FMU's own sources/ (FMI 2.0: SourceFiles; FMI 3.0: buildDescription.xml)
    and the rebuilt FMU steps the same decay bit for bit."""
    import os

    from fmpy import extract
    from fmpy.build import build_platform_binary

    if shutil.which("cmake") is None:
        pytest.skip("cmake not available (pip install cmake)")
    path = fmi3["tmd"] if fmi == 3 else native_dir / "SemisubTMD.fmu"
    unzipped = extract(str(path))
    folder = "x86_64-linux" if fmi == 3 else "linux64"
    os.remove(f"{unzipped}/binaries/{folder}/SemisubTMD.so")
    build_platform_binary(unzipped)
    kwargs = dict(start_values={"z1_0": 1.0}, stop_time=20.0, step_size=0.01,
                  output_interval=0.01, output=["heave", "pitch"])
    a = simulate_fmu(str(path), **kwargs)
    b = simulate_fmu(unzipped, **kwargs)
    shutil.rmtree(unzipped, ignore_errors=True)
    assert np.array_equal(a["heave"], b["heave"]) and np.array_equal(a["pitch"], b["pitch"])
