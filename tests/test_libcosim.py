"""An external co-simulation engine (OSP libcosim via libcosimpy) runs the FMUs.

Each run is a separate process (``python -m floatdamp.harness.system.osp``): Python FMUs share the host's
interpreter, and isolating the runs keeps a crash in one from turning another test flaky.
"""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from conftest import FMU_NAMES
from floatdamp.dynamics.model import SemisubModel
from python_reference.simulate import simulate

pytest.importorskip("libcosimpy")


def _osp(*args, timeout=300):
    proc = subprocess.run([sys.executable, "-m", "floatdamp.harness.system.osp", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"libcosimpy run failed ({proc.returncode}): {proc.stderr[-2000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("config", FMU_NAMES)
def test_heave_decay_in_libcosim_equals_fmpy(fmu_dir, config):
    from floatdamp.harness.evaluation.fmu_runner import FMURunner, rms

    path = fmu_dir / f"{FMU_NAMES[config]}.fmu"
    res = _osp("decay", path, "--set", "z1_0=1.0", "--steps", 25000, "--dt", 0.01)
    with FMURunner(path) as r:
        ref = rms(r.run({"z1_0": 1.0}, 25000, 0.01)[:, 0])
    assert res["n"] == 25000
    assert res["rms"] == pytest.approx(ref, rel=1e-9)


@pytest.mark.parametrize("config", ["baseline", "tid"])
def test_two_fmu_system_platform_driven_by_a_harmonic_heave_force(fmu_dir, config):
    """HarmonicForce.force -> F_heave: libcosim transfers the source's value at each
    communication point, so step i sees F(t_i) held over the step (zero-order hold)."""
    A, w, n, dt = 2.0e6, 0.4, 6000, 0.01
    res = _osp("forced", fmu_dir / f"{FMU_NAMES[config]}.fmu", fmu_dir / "HarmonicForce.fmu",
               "--set", f"amplitude={A}", "--set", f"omega={w}", "--steps", n, "--dt", dt)
    model = SemisubModel(config)
    t = dt * np.arange(n)
    U = np.zeros((n, 3))
    U[:, 1] = A * np.sin(w * t)
    ref = simulate(model, model.initial_state(), n, dt, inputs=U).heave
    y = np.array(res["values"])
    assert np.max(np.abs(y)) > 0.05  # the force really drives the platform
    np.testing.assert_allclose(y, ref, rtol=1e-9, atol=1e-9 * np.max(np.abs(ref)))


_REFUSED_START = r"""
import sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimSlave import CosimLocalSlave
from libcosimpy.CosimLogging import log_output_level, CosimLogLevel
log_output_level(CosimLogLevel.ERROR)
ex = CosimExecution.from_step_size(step_size=10_000_000)
i = ex.add_local_slave(CosimLocalSlave(fmu_path=sys.argv[1], instance_name="platform"))
refs = {v.name.decode(): v.reference for v in ex.slave_variables(i)}
ex.real_initial_value(i, refs["mass_ratio"], 0.9)
print("stepped", ex.step(100), flush=True)
"""


@pytest.mark.parametrize("kind", ["python", "native"])
def test_refused_start_value_stops_libcosim_with_the_message(fmu_dir, native_dir, kind, tmp_path):
    """A start value the FMU refuses is an fmi2Error that libcosim sees: libcosim 0.0.6 ends
    the process (uncaught cosim::error in initialisation) with the FMU's message, instead
    of simulating with the old value (pythonfmu without the guard: exit 0)."""
    script = tmp_path / "refused.py"
    script.write_text(_REFUSED_START)
    path = (fmu_dir if kind == "python" else native_dir) / "SemisubTMD.fmu"
    proc = subprocess.run([sys.executable, str(script), str(path)], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode != 0
    assert "stepped" not in proc.stdout
    assert "mass_ratio = 0.9" in proc.stderr and ", 0.5]" in proc.stderr


def test_the_stepping_loop_reads_each_group_after_every_step_and_names_a_failure():
    """``data/cosim_recorder.c``, driven by stand-ins of libcosimc's two functions: after
    each step one row of the signals, each slave's references read in one call, in order;
    a failing step stops it with the number of steps done, a failing read with -(1 + step
    index), and nothing after it is written."""
    import ctypes as ct

    from floatdamp.harness.system.cosim import _recorder

    record = _recorder()
    state = {"steps": 0, "fail_step": None, "fail_read": None, "calls": []}

    @ct.CFUNCTYPE(ct.c_int, ct.c_void_p, ct.c_size_t)
    def step(_ex, n):
        if state["steps"] + 1 == state["fail_step"]:
            return -1
        state["steps"] += n
        return 0

    @ct.CFUNCTYPE(ct.c_int, ct.c_void_p, ct.c_int, ct.POINTER(ct.c_uint32), ct.c_size_t,
                  ct.POINTER(ct.c_double))
    def get_real(_obs, slave, refs, n, values):
        state["calls"].append((slave, n))
        if state["steps"] == state["fail_read"]:
            return -1
        for j in range(n):  # value = step + slave / 10 + reference / 1000
            values[j] = state["steps"] + slave / 10 + refs[j] / 1000
        return 0

    slaves = np.array([2, 0], np.int32)
    counts = np.array([3, 1], np.int32)
    refs = np.array([7, 8, 9, 5], np.uint32)

    def run(k, **fail):
        state.update({"steps": 0, "fail_step": None, "fail_read": None, "calls": [],
                      **fail})
        out = np.full((k, 4), np.nan)
        got = record(None, None, ct.cast(step, ct.c_void_p), ct.cast(get_real, ct.c_void_p),
                     2, slaves, counts, refs, 4, k, out.ctypes.data)
        return got, out

    got, out = run(5)
    assert got == 5
    expected = np.array([[i + 0.2 + 0.007, i + 0.2 + 0.008, i + 0.2 + 0.009, i + 0.005]
                         for i in range(1, 6)])
    assert np.array_equal(out, expected)
    assert state["calls"] == [(2, 3), (0, 1)] * 5
    got, out = run(5, fail_step=4)  # steps 1-3 done
    assert got == 3 and np.array_equal(out[:3], expected[:3]) and np.isnan(out[3:]).all()
    got, out = run(5, fail_read=2)  # the read after step 2 (index 1)
    assert got == -2 and np.array_equal(out[:1], expected[:1]) and np.isnan(out[1:]).all()
