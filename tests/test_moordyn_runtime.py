"""MoorDyn in the native FMUs (fmu_src/native/moordyn_runtime.c) and in the Python reference
(python_reference.mooring.MoorDynMooring): the host's console survives instances
built in threads, and the lines do not depend on how a host rounds its step (issue 19,
items 5a and 5b)."""
import math
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from floatdamp.hydrodynamics.mooring import MOORDYN_GRID_TOL, default_moordyn_dt
from python_reference.mooring import _internal_steps, moordyn_grid_step

#: the double right above 0.01 s: what a host that sums or subtracts its times may hand over
DT_ULP = math.nextafter(0.01, 1.0)


@pytest.fixture(scope="module")
def native_fmu(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("gcc not available")
    from floatdamp.harness.fmus.native import build_native_fmu

    return build_native_fmu("baseline", tmp_path_factory.mktemp("native_md"))


# ---------------------------------------------------------------- 5b: MoorDyn's grid
def test_a_step_near_k_internal_steps_is_handed_over_as_exactly_k():
    """MoorDyn splits a step into min(dtM, what is left) pieces: the double above 0.01 s
    took 5 steps (the last about 1e-18 s) with dtM = 2.5 ms; handed over on the grid it takes
    4, the same step as 0.01 s itself. A step off the grid is handed over unchanged."""
    dtm = default_moordyn_dt()
    assert dtm == 0.0025
    assert _internal_steps(DT_ULP, dtm, 10) == 5  # what MoorDyn did with it
    assert moordyn_grid_step(DT_ULP, dtm) == moordyn_grid_step(0.01, dtm)
    for k in (1, 4, 5, 7, 40, 400, 4000):
        for dt in (k * dtm, math.nextafter(k * dtm, 1.0), math.nextafter(k * dtm, 0.0),
                   k * dtm * (1 + 0.5 * MOORDYN_GRID_TOL)):
            d = moordyn_grid_step(dt, dtm)
            assert _internal_steps(d, dtm, k) == k
            assert abs(d - k * dtm) <= 1e-12 * k * dtm  # the rounding of k subtractions
    for dt in (0.003, 0.01 * (1 + 10 * MOORDYN_GRID_TOL)):
        assert moordyn_grid_step(dt, dtm) == dt


def test_python_core_gives_the_same_lines_for_a_step_one_rounding_unit_above_10_ms():
    """Heave over 20 s with MoorDyn at 0.01 s and at the next double: 3e-5 m apart before,
    now within 1e-12 m (the platform's own step differs by one rounding unit)."""
    from floatdamp.dynamics.model import SemisubModel
    from python_reference.simulate import simulate

    model = SemisubModel("baseline", mooring="moordyn")
    y0 = model.initial_state(z1_0=1.0)
    a = simulate(model, y0, 2000, 0.01)
    b = simulate(model, y0, 2000, DT_ULP)
    assert np.max(np.abs(a.heave)) > 0.1  # the decay moves
    assert np.max(np.abs(a.heave - b.heave)) < 1e-12


def test_native_fmu_gives_the_same_lines_for_a_step_one_rounding_unit_above_10_ms(native_fmu):
    """The native FMU over 50 s (fmpy): 9.7e-5 m of heave apart before, now within 1e-12."""
    from floatdamp.harness.evaluation.fmu_runner import FMURunner

    with FMURunner(native_fmu) as r:
        p = {"z1_0": 1.0, "mooring_model": 2}
        a = r.run(p, 5000, 0.01, outputs=("heave", "pitch"))
        b = r.run(p, 5000, DT_ULP, outputs=("heave", "pitch"))
    assert np.max(np.abs(a[:, 0])) > 0.1
    assert np.max(np.abs(a - b)) < 1e-12


def test_python_fmu_gives_the_same_lines_for_a_step_one_rounding_unit_above_10_ms(tmp_path):
    """The Python platform FMU (its private copy of the core) over 20 s through fmpy."""
    from floatdamp.harness.fmus.build import build_fmu
    from floatdamp.harness.evaluation.fmu_runner import FMURunner

    with FMURunner(build_fmu("baseline", tmp_path)) as r:
        p = {"z1_0": 1.0, "mooring_model": 2}
        a = r.run(p, 2000, 0.01, outputs=("heave", "pitch"))
        b = r.run(p, 2000, DT_ULP, outputs=("heave", "pitch"))
    assert np.max(np.abs(a[:, 0])) > 0.1
    assert np.max(np.abs(a - b)) < 1e-12


# ---------------------------------------------------------------- 5a: the host's console
_THREADS = textwrap.dedent('''
    import os, sys, threading, time
    kind, target = sys.argv[1], sys.argv[2]
    fds = [os.fstat(i)[1:3] for i in (1, 2)]
    done = threading.Event()
    written = [0]

    def writer():  # another part of the host, printing all the time
        while not done.is_set():
            written[0] += 1
            os.write(1, b"host line\\n")
            time.sleep(0.0005)

    def builds(k):
        if kind == "native":
            from floatdamp.harness.evaluation.fmu_runner import FMURunner
            with FMURunner(target, instance_name=f"t{k}") as r:
                for _ in range(3):  # every run builds MoorDyn's lines at its initial pose
                    r.run({"z1_0": 1.0, "mooring_model": 2}, 5, 0.01)
        else:
            from python_reference.mooring import MoorDynMooring
            for _ in range(3):
                with MoorDynMooring() as m:
                    m.initialize([0.0, 1.0, 0.0], [0.0, 0.0, 0.0])

    w = threading.Thread(target=writer)
    w.start()
    time.sleep(0.05)
    workers = [threading.Thread(target=builds, args=(k,)) for k in range(3)]
    for t in workers:
        t.start()
    for t in workers:
        t.join()
    done.set()
    w.join()
    same = [os.fstat(i)[1:3] for i in (1, 2)] == fds
    os.write(1, f"SUMMARY {written[0]} {same}\\n".encode())
    os.write(2, b"STDERR ALIVE\\n")
''')


def _console_after_threads(kind, target):
    import os

    tests = str(Path(__file__).resolve().parent)  # the Python reference's folder
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [tests, *filter(None, [os.environ.get("PYTHONPATH")])]))
    proc = subprocess.run([sys.executable, "-c", _THREADS, kind, str(target)],
                          capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "STDERR ALIVE" in proc.stderr
    summary = [ln for ln in proc.stdout.splitlines() if ln.startswith("SUMMARY")]
    assert len(summary) == 1, proc.stdout[-500:]
    _, written, same = summary[0].split()
    arrived = proc.stdout.count("host line\n")
    return int(written), arrived, same == "True", proc.stdout


def test_native_instances_built_in_threads_keep_the_hosts_console(native_fmu):
    """Three native instances building MoorDyn's lines in threads (nine builds) while the
    host prints a line every 0.5 ms: the host's stdout and stderr are its own afterwards and
    at least 90 % of its lines arrive; MoorDyn's banner never does. Before, the host lost
    its console for good (or most of its lines while an instance initialised)."""
    written, arrived, same, out = _console_after_threads("native", native_fmu)
    assert same
    assert written > 100
    assert arrived >= 0.9 * written, (arrived, written)
    assert "MoorDyn" not in out


def test_python_cores_built_in_threads_keep_the_hosts_console():
    """The same with the Python reference's MoorDynMooring in three threads (its MoorDyn
    build quiets the console as the native build's measurement does)."""
    written, arrived, same, out = _console_after_threads("core", "-")
    assert same
    assert written > 100
    assert arrived >= 0.9 * written, (arrived, written)
    assert "MoorDyn" not in out
