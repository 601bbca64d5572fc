"""The native Wind FMU (fmu_src/native/wind_model.c, harness/fmus/native_wind.py): the Python Wind
FMU's interface and, from the same parameters and seed, the same turbulence series (PyConTurb's
one-point Kaimal record) to 1e-12; refusals, FMU states, FMI 3.0; 1,000 fuzzed sessions."""
import shutil
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from test_fmu_fuzz import _assert_clean, _run_batches

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not available")


@pytest.fixture(scope="module")
def winds(tmp_path_factory):
    from floatdamp.harness.fmus.native_wind import build_native_wind_fmu
    from floatdamp.harness.fmus.turbine_build import build_wind_fmu

    out = tmp_path_factory.mktemp("wind")
    return {"native": build_native_wind_fmu(out / "native"),
            "fmi3": build_native_wind_fmu(out / "fmi3", fmi=3),
            "python": build_wind_fmu(out / "python")}


def _series(path, values, stop=3600.0, step=0.025):
    return simulate_fmu(str(path), start_values=values, stop_time=stop, step_size=step,
                        output_interval=step, output=["wind_speed"])["wind_speed"]


def test_the_interface_is_the_python_wind_fmus(winds):
    """Validated by fmpy (FMI 2.0 and 3.0); the same names, value references, causalities,
    variabilities, units, ranges and starts as the Python Wind FMU; no Python resources."""
    assert validate_fmu(str(winds["native"])) == []
    assert validate_fmu(str(winds["fmi3"])) == []
    from floatdamp.aero.wind import WIND_VARIABLES

    key = lambda v: (v.name, v.valueReference, v.causality, v.variability, v.unit,  # noqa
                     None if v.start is None else float(v.start))
    nat = read_model_description(str(winds["native"]))
    py = read_model_description(str(winds["python"]))
    assert [key(v) for v in nat.modelVariables] == [key(v) for v in py.modelVariables]
    # the native one also declares the ranges the table checks
    for v, t in zip(nat.modelVariables, WIND_VARIABLES):
        assert (v.min, v.max) == ((None, None) if t.causality == "output"
                                  else (str(float(t.min)) if t.type == "Real" else str(t.min),
                                        str(float(t.max)) if t.type == "Real" else str(t.max)))
    assert nat.coSimulation.canGetAndSetFMUstate
    assert [u.dependencies for u in nat.outputs] == [[]]
    with zipfile.ZipFile(winds["native"]) as z:
        assert not any("python" in n.lower() for n in z.namelist())


@pytest.mark.parametrize("values", [
    {"mean_wind_speed": 11.0, "turbulence_intensity": 0.1, "wind_seed": 7},  # even record
    {"mean_wind_speed": 25.0, "turbulence_intensity": 0.05, "wind_seed": 123456,
     "record_length": 600.3, "time_step": 0.1},                           # odd, repeats
    {"mean_wind_speed": 8.0, "turbulence_intensity": 0.2, "wind_seed": 1,
     "record_length": 1000.0, "time_step": 0.07},                         # between samples
])
def test_the_turbulence_equals_the_python_fmus_for_an_hour(winds, values):
    """One hour at 0.025 s: the native series equals the Python FMU's (PyConTurb) to 1e-12
    relative; its standard deviation is within 15 % of TI U (one record) and its mean U."""
    nat, py = _series(winds["native"], values), _series(winds["python"], values)
    assert np.max(np.abs(nat - py)) <= 1e-12 * np.max(np.abs(py))
    u, ti = values["mean_wind_speed"], values["turbulence_intensity"]
    assert abs(nat.std() / (ti * u) - 1.0) < 0.15
    assert abs(nat.mean() / u - 1.0) < 0.02
    ts = values.get("time_step", 0.05)
    period = round(values.get("record_length", 8192.0) / ts) * ts  # whole samples
    n = period / 0.025
    if period < 3600.0 and abs(n - round(n)) < 1e-9:  # periodic: the record repeats
        n = int(round(n))
        assert np.allclose(nat[: len(nat) - n], nat[n:], rtol=0, atol=1e-9)


def test_fmi3_and_steady_wind(winds):
    values = {"mean_wind_speed": 9.0, "turbulence_intensity": 0.15, "wind_seed": 3}
    assert np.array_equal(_series(winds["fmi3"], values, 300.0),
                          _series(winds["native"], values, 300.0))
    steady = _series(winds["native"], {"mean_wind_speed": 13.5}, 100.0)
    assert np.all(steady == 13.5)


def test_refusals_and_fmu_states(winds, tmp_path):
    """A value out of range is refused by name and initialisation fails; a parameter cannot
    change after initialisation; a step beyond 100 s is refused; a serialised state restores
    the same series."""
    md = read_model_description(str(winds["native"]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    with zipfile.ZipFile(winds["native"]) as z:
        z.extractall(tmp_path)
    from floatdamp.harness.evaluation.fmu_runner import _callbacks, register_logger

    class Messages(list):
        def log_message(self, status, text):
            self.append(text)

    messages = Messages()
    register_logger("native-wind", messages)
    s = FMU2Slave(guid=md.guid, unzipDirectory=str(tmp_path), instanceName="native-wind",
                  modelIdentifier="Wind")
    s.instantiate(callbacks=_callbacks())
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    with pytest.raises(FMICallException):
        s.setReal([vr["turbulence_intensity"]], [0.9])
    assert any("turbulence_intensity" in m and "0.5" in m for m in messages)
    with pytest.raises(FMICallException):
        s.exitInitializationMode()
    s.setReal([vr["turbulence_intensity"]], [0.1])
    s.setReal([vr["mean_wind_speed"]], [12.0])
    s.exitInitializationMode()
    with pytest.raises(FMICallException):
        s.setReal([vr["mean_wind_speed"]], [10.0])
    with pytest.raises(FMICallException):
        s.doStep(0.0, 150.0)
    for i in range(40):
        s.doStep(i * 0.05, 0.05)
    blob = s.serializeFMUstate(s.getFMUstate())
    first = []
    for i in range(40, 80):
        s.doStep(i * 0.05, 0.05)
        first.append(s.getReal([vr["wind_speed"]])[0])
    s.setFMUstate(s.deSerializeFMUstate(blob))
    again = []
    for i in range(40, 80):
        s.doStep(i * 0.05, 0.05)
        again.append(s.getReal([vr["wind_speed"]])[0])
    assert again == first and len(set(first)) > 30
    s.terminate()
    s.freeInstance()


def test_native_wind_survives_random_sessions(winds):
    _assert_clean(_run_batches([winds["native"]], 1000, timeout=300), 1000)
