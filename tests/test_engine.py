"""The one time-domain engine in C (floatdamp.harness.evaluation.engine): the run entry of the
native FMUs (frame.h's floatdamp_run) and the core backend that steps through it.

The engine is checked against the independent Python reference (tests/python_reference):
the two share the generated equations and the data, not a line of stepping code.
"""
import ctypes as ct
import math

import numpy as np
import pytest

from conftest import FMU_NAMES
from floatdamp.dynamics.protocol import DT, DURATION, decay_rms
from python_reference.simulate import damper_outputs, free_decay
from floatdamp.harness.evaluation import engine
from floatdamp.harness.evaluation.backends import CoreBackend, ExactBackend
from floatdamp.harness.evaluation.fmu_runner import RUN_ENTRY, FMURunner
from test_native import simulate_with

pytestmark = pytest.mark.skipif(engine.compiler() is None, reason="no gcc: no engine to build")

OC4_CATENARY = {"radiation": "cummins", "drag": True, "mooring": "catenary"}


@pytest.fixture(scope="module")
def tmd(native_dir):
    with FMURunner(native_dir / f"{FMU_NAMES['tmd']}.fmu") as r:
        yield r


@pytest.mark.parametrize("values", [
    {"z1_0": 1.0},
    {"theta1_0": math.radians(5.0), "radiation_model": 1, "viscous_drag": True,
     "mooring_model": 3, "wave_model": 1, "wave_height": 2.0, "wave_period": 9.0},
], ids=["linear", "catenary-drag-waves"])
def test_run_entry_equals_fmpy_stepping_bit_for_bit(tmd, values):
    """One floatdamp_run call takes the steps fmi2DoStep takes one by one from fmpy: the
    outputs are the same doubles."""
    outputs = ("surge", "heave", "pitch", "stroke_2", "damper_force_3", "fairlead_tension_1",
               "wave_elevation")
    assert tmd.has_run_entry
    n = 1600
    by_entry = tmd.run(values, n, 0.0125, outputs)
    by_steps = simulate_with(tmd, values, n, 0.0125, outputs)
    assert np.array_equal(by_entry, by_steps)
    assert np.abs(by_entry[:, 1]).max() > 0.1 or np.abs(by_entry[:, 2]).max() > 0.01


def _entry(runner):
    run, length = (getattr(runner.slave.dll, name) for name in RUN_ENTRY)
    run.restype, length.restype = ct.c_long, ct.c_size_t
    return run, length


def test_run_entry_refuses_what_fmi2DoStep_refuses(tmd):
    """Outside stepping, with a state of the wrong length, or n < 0: -1 and a message; a
    failed step stops the run at it (the steps taken are returned)."""
    run, length = _entry(tmd)
    s = tmd.slave
    comp = ct.c_void_p(s.component)
    out = np.zeros(8)
    vr = (ct.c_uint * 1)(tmd.vr["heave"])
    dbl = ct.POINTER(ct.c_double)
    s.reset()
    tmd.messages.clear()
    assert run(comp, ct.c_double(0.0), ct.c_double(0.01), ct.c_long(2), vr, ct.c_size_t(1),
               out.ctypes.data_as(dbl), None, ct.c_size_t(0)) == 0  # instantiated: no step
    assert any("fmi2DoStep" in m for m in tmd.messages)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    n_state = length(comp)
    cummins = CoreBackend(None, {"radiation": "cummins"}).model("tmd", 0.05, 0.4)
    assert n_state == cummins.n_state  # (q, q') of the TMD's 6 DOF and the data's memory
    states = np.zeros((2, n_state + 1))
    tmd.messages.clear()
    assert run(comp, ct.c_double(0.0), ct.c_double(0.01), ct.c_long(2), vr, ct.c_size_t(1),
               out.ctypes.data_as(dbl), states.ctypes.data_as(dbl),
               ct.c_size_t(n_state + 1)) == -1
    assert any("state of" in m for m in tmd.messages)
    assert run(comp, ct.c_double(0.0), ct.c_double(0.01), ct.c_long(-1), vr, ct.c_size_t(1),
               out.ctypes.data_as(dbl), None, ct.c_size_t(0)) == -1
    # a communication point that does not continue the last one: the first step fails
    assert run(comp, ct.c_double(5.0), ct.c_double(0.01), ct.c_long(2), vr, ct.c_size_t(1),
               out.ctypes.data_as(dbl), None, ct.c_size_t(0)) == 0
    assert run(comp, ct.c_double(0.0), ct.c_double(0.01), ct.c_long(2), vr, ct.c_size_t(1),
               out.ctypes.data_as(dbl), None, ct.c_size_t(0)) == 2
    s.reset()


@pytest.mark.parametrize("config, test, options", [
    ("tmd", "heave", {}),
    ("tid", "pitch", {"radiation": "cummins"}),
    ("tmd", "pitch", {**OC4_CATENARY, "ballast_compensation": True}),
    ("baseline", "heave", {"mooring": "catenary", "drag": True}),
])
def test_core_backend_steps_the_engine_and_equals_the_python_reference(config, test,
                                                                       options, capsys):
    """The core backend's decay is the engine's (no fallback notice), and equals the Python
    reference's full state (q, q', xr) over the 250 s decay to 1e-9 of its largest value,
    its RMS to 1e-10."""
    backend = CoreBackend(None, options)
    traj = backend.trajectory(config, test, 0.05, 0.4)
    assert "Python reference" not in capsys.readouterr().err
    ref = free_decay(backend.model(config, 0.05, 0.4), test, DURATION, DT)
    assert traj.y.shape == ref.y.shape and traj.names == ref.names
    np.testing.assert_array_equal(traj.t, ref.t)
    assert np.abs(traj.y - ref.y).max() <= 1e-9 * np.abs(ref.y).max()
    assert decay_rms(traj, test) == pytest.approx(decay_rms(ref, test), rel=1e-10)


def test_core_damper_signals_are_the_engine_outputs():
    """Strokes are the damper coordinates, forces the FMU's damper_force outputs: at the
    sampled times (every 0.1 s) the Python model's force of the same state."""
    backend = CoreBackend()
    sig = backend.damper_signals("tmd", "heave", 0.05, 0.4)
    traj = backend.trajectory("tmd", "heave", 0.05, 0.4)
    model = backend.model("tmd", 0.05, 0.4)
    np.testing.assert_array_equal(sig["strokes"], traj.strokes())
    ref = np.array([damper_outputs(model, y, np.zeros(3))[1] for y in traj.y[::10]])
    assert np.abs(sig["damper_forces"][::10] - ref).max() <= 1e-9 * np.abs(ref).max()
    base = backend.damper_signals("baseline", "heave", 0.05, 0.4)
    assert not base["strokes"].any() and not base["damper_forces"].any()


def test_core_backend_refuses_what_its_engine_cannot_step_in_one_line():
    """What the FMU cannot take (a model option it has no parameter for; a value beyond its
    range, the inerter's massless limit) is refused, naming the option or the value and
    what is allowed; the exact backend takes the value, and its own linear step of the decay
    sums to its closed form."""
    from floatdamp.dynamics.exact import linear_decay
    from floatdamp.errors import FloatdampInputError
    from floatdamp.harness.evaluation.backends import FMU_OPTIONS

    with pytest.raises(FloatdampInputError, match=r"^drag_coupling = 'continuous' is not "
                       r"allowed: expected an option the engine's FMU takes "
                       r"\(ballast_compensation, drag, mooring, radiation\)$"):
        engine.check_runnable({"drag": True, "drag_coupling": "continuous"}, FMU_OPTIONS)
    with pytest.raises(FloatdampInputError, match="radiation_damping = False"):
        CoreBackend(None, {"radiation_damping": False}).trajectory("baseline", "heave", None,
                                                                   0.4)
    tiny = CoreBackend()  # the FMU takes b >= 1e-4 kg (a matrix-exponential step)
    with pytest.raises(engine.EngineRefusal) as refused:
        tiny.rms("tid", "heave", 0.05, 0.4, {"b": 5e-5})
    assert refused.value.field == "b" and refused.value.value == 5e-5
    assert str(refused.value).startswith("b = 5e-05 is not allowed: expected [0.0001, ")
    assert "the range of the engine's FMU" in str(refused.value)
    assert "\n" not in str(refused.value)
    exact = ExactBackend()
    rms = exact.rms("tid", "heave", 0.05, 0.4, {"b": 5e-5})
    traj = exact.trajectory("tid", "heave", 0.05, 0.4, {"b": 5e-5})
    assert decay_rms(traj, "heave") == pytest.approx(rms, rel=1e-6)
    model = tiny.model("tid", 0.05, 0.4)
    steps = linear_decay(model, "heave")
    ref = free_decay(model, "heave", DURATION, DT)  # the reference's linear path
    np.testing.assert_allclose(steps.y, ref.y, rtol=0, atol=1e-12 * np.abs(ref.y).max())
    assert decay_rms(steps, "heave") == pytest.approx(ExactBackend().rms("tid", "heave", 0.05,
                                                                         0.4), rel=1e-10)


def test_core_decays_in_threads_equal_the_same_decays_in_turn():
    """Threaded Dask workers run several cells in one process: each thread steps its own
    instance of the engine, so concurrent decays equal the same decays run one by one."""
    import threading

    backend = CoreBackend(None, {"mooring": "catenary", "drag": True})
    cases = [("tmd", "heave", {"k": 2.0e4}), ("tmd", "pitch", {"k": 3.5e4}),
             ("tmd", "heave", {"c": 5.0e4}), ("tmd", "pitch", {"c": 1.0e4})]
    alone = [backend.rms(c, t, 0.05, 0.4, p) for c, t, p in cases]
    together = [None] * len(cases)

    def run(i):
        c, t, p = cases[i]
        together[i] = CoreBackend(None, backend.options).rms(c, t, 0.05, 0.4, p)

    threads = [threading.Thread(target=run, args=(i,)) for i in range(len(cases))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert together == alone
    assert len(set(alone)) == len(alone)  # four different decays
