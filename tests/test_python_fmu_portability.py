"""The pythonfmu guard (fmu_src/native/pythonfmu_guard.c) in hosts unlike the build machine's
shell: a C host with the standard system PATH, a resources folder whose URI is
percent-encoded, a machine without the FMU's Python, and a host that frees an instance twice
or steps it after freeing it (issue 19, items 3 and 5c).

A one-variable slave (y = sin(t) at the end of every step, through ``math``, an extension
module of the Python that built it) keeps the builds to seconds; the guard is the same as in
every floatdamp Python FMU (floatdamp.harness.fmus.build.guard_fmu)."""
import math
import os
import shutil
import subprocess
import sys
import textwrap

import pytest
from fmpy import extract, read_model_description

from floatdamp.harness.fmus.build import guard_fmu
from floatdamp.harness.fmus.native import fmi_headers_dir

SLAVE = '''
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class Sine(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 0.0
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.y = math.sin(current_time + step_size)
        return True
'''

#: the environment of a fresh login shell on Debian: no venv, no pyenv, no PYTHONHOME
STANDARD_ENV = {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/root")}

C_HOST = r'''
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    va_list ap;
    (void)env; (void)name; (void)category;
    printf("LOG %d: ", (int)status);
    va_start(ap, message);
    vprintf(message, ap);
    va_end(ap);
    printf("\n");
}

/* host <so> <guid> <resource URI> <steps of 0.1 s>: prints "RESULT <status> <y>" */
int main(int argc, char **argv)
{
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2ValueReference vr = 0;
    double y = 0.0, t = 0.0, dt = 0.1;
    int i, n, st = 0;
    fmi2Component c;
    void *h;
    if (argc < 5) return 2;
    h = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (h == NULL) { printf("dlopen %s\n", dlerror()); return 3; }
    n = atoi(argv[4]);
    c = ((fmi2InstantiateTYPE *)dlsym(h, "fmi2Instantiate"))("host", fmi2CoSimulation, argv[2],
                                                            argv[3], &cb, fmi2False, fmi2False);
    if (c == NULL) { printf("NULL\n"); return 0; }
    st |= ((fmi2SetupExperimentTYPE *)dlsym(h, "fmi2SetupExperiment"))(c, fmi2False, 0.0, 0.0,
                                                                      fmi2False, 0.0);
    st |= ((fmi2EnterInitializationModeTYPE *)dlsym(h, "fmi2EnterInitializationMode"))(c);
    st |= ((fmi2ExitInitializationModeTYPE *)dlsym(h, "fmi2ExitInitializationMode"))(c);
    for (i = 0; i < n; i++, t += dt) {
        st |= ((fmi2DoStepTYPE *)dlsym(h, "fmi2DoStep"))(c, t, dt, fmi2True);
    }
    st |= ((fmi2GetRealTYPE *)dlsym(h, "fmi2GetReal"))(c, &vr, 1, &y);
    ((fmi2FreeInstanceTYPE *)dlsym(h, "fmi2FreeInstance"))(c);
    printf("RESULT %d %.17g\n", st, y);
    return 0;
}
'''


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """(raw pythonfmu FMU, guarded FMU, C host) in a temporary folder."""
    if shutil.which("gcc") is None:
        pytest.skip("gcc not available")
    tmp = tmp_path_factory.mktemp("portability")
    (tmp / "sine_slave.py").write_text(SLAVE)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", "sine_slave.py", "-d",
                    "raw"], cwd=tmp, check=True, capture_output=True)
    fmu = guard_fmu(tmp / "raw" / "Sine.fmu", tmp / "Sine.fmu")
    (tmp / "host.c").write_text(C_HOST)
    subprocess.run(["gcc", "-std=c99", f"-I{fmi_headers_dir()}", str(tmp / "host.c"), "-o",
                    str(tmp / "host"), "-ldl"], check=True)
    return tmp / "raw" / "Sine.fmu", fmu, tmp / "host"


def _run_c_host(host, fmu, unzip_dir, steps=10, env=None):
    guid = read_model_description(str(fmu)).guid
    unzip = extract(str(fmu), unzipdir=str(unzip_dir))
    return subprocess.run([str(host), f"{unzip}/binaries/linux64/Sine.so", guid,
                           f"file://{unzip}/resources", str(steps)], capture_output=True,
                          text=True, timeout=120, env=env)


def test_c_host_with_the_standard_path_starts_the_python_the_fmu_records(built, tmp_path):
    """fmusim-like: a C host run with PATH=/usr/bin:/bin (where python3 is Debian's, whose
    standard library does not fit the FMU's libpython) gets y(1 s) = sin(1) exactly; before,
    Python started on the system's standard library: "No module named 'math'"."""
    _, fmu, host = built
    proc = _run_c_host(host, fmu, tmp_path / "unzip", env=STANDARD_ENV)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "No module named" not in proc.stdout
    status, y = proc.stdout.split("RESULT")[1].split()
    assert status == "0"
    assert float(y) == pytest.approx(math.sin(1.0), rel=1e-15)


def test_c_host_refuses_an_fmu_whose_python_is_missing(built, tmp_path):
    """An FMU that records a Python not installed on this machine is refused at
    fmi2Instantiate (NULL) with one message naming that Python; the host goes on and exits
    normally (Python would have aborted it)."""
    raw, _, host = built
    gone = tmp_path / "gone"
    fmu = guard_fmu(raw, tmp_path / "Sine.fmu", python={
        "executable": str(gone / "bin" / "python3"), "stdlib": str(gone / "lib" / "python3"),
        "dynload": str(gone / "lib" / "python3" / "lib-dynload")})
    proc = _run_c_host(host, fmu, tmp_path / "unzip", env=STANDARD_ENV)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    lines = proc.stdout.splitlines()
    assert lines[-1] == "NULL"
    refusals = [ln for ln in lines if ln.startswith("LOG 3:")]
    assert len(refusals) == 1
    assert f"needs the Python it was built with, {gone / 'bin' / 'python3'}" in refusals[0]


_FMPY_IN_FOLDER = textwrap.dedent('''
    import math, sys
    from fmpy import extract, simulate_fmu
    unzip = extract(sys.argv[1], unzipdir=sys.argv[2])
    res = simulate_fmu(unzip, stop_time=1.0, output_interval=0.1)
    print("Y", repr(float(res["y"][-1])), repr(math.sin(1.0)))
''')


def test_resources_under_a_percent_hash_and_non_ascii_folder_run_in_fmpy(built, tmp_path):
    """fmpy percent-encodes the resources URI (``%25``, ``%23``, ``%C3%A9``); the guard
    decodes it for pythonfmu. Run by absolute path in a standard environment (no
    PYTHONHOME, PATH=/usr/bin:/bin), the FMU gives y(1 s) = sin(1); before, the host
    crashed (SIGSEGV)."""
    _, fmu, _ = built
    folder = tmp_path / "run 100%#1 é"
    proc = subprocess.run([sys.executable, "-c", _FMPY_IN_FOLDER, str(fmu), str(folder)],
                          capture_output=True, text=True, timeout=120, env=STANDARD_ENV)
    assert proc.returncode == 0, proc.stderr[-2000:]
    y, ref = proc.stdout.split("Y ")[1].split()
    assert float(y) == float(ref)


_STALE = textwrap.dedent('''
    import ctypes, sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(sys.argv[1])
    unzip = extract(sys.argv[1], unzipdir=sys.argv[2])

    def started(name):
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier="Sine",
                      instanceName=name)
        s.instantiate(); s.setupExperiment(startTime=0.0)
        s.enterInitializationMode(); s.exitInitializationMode()
        return s

    first = started("first")
    lib, stale = first.dll, first.component
    lib.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
    lib.fmi2FreeInstance.restype = None
    lib.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    lib.fmi2DoStep.restype = ctypes.c_int
    lib.fmi2GetReal.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t,
                                ctypes.c_void_p]
    lib.fmi2GetReal.restype = ctypes.c_int
    print("S", lib.fmi2DoStep(stale, 0.0, 0.5, 1))
    lib.fmi2FreeInstance(stale)
    out = [lib.fmi2DoStep(stale, 0.5, 0.5, 1)]
    lib.fmi2FreeInstance(stale)  # twice
    # many instances later, the stale pointer is still not taken for a live one
    for i in range(20):
        s = started(f"later{i}")
        out.append(lib.fmi2DoStep(stale, 0.5, 0.5, 1))
        out.append(lib.fmi2DoStep(s.component, 0.0, 0.25, 1))
        y = ctypes.c_double(); vr = ctypes.c_uint(0)
        lib.fmi2GetReal(s.component, ctypes.byref(vr), 1, ctypes.byref(y))
        out.append(y.value == __import__("math").sin(0.25))
        s.freeInstance()
    print("R", out[:4], set(out[1::3]), set(out[2::3]), set(out[3::3]))
''')


def test_freed_instance_is_refused_and_freeing_it_again_does_nothing(built, tmp_path):
    """fmi2DoStep on a freed instance returns fmi2Error (3), a second fmi2FreeInstance does
    nothing, and 20 instances created afterwards (which may reuse freed memory) work while
    the stale pointer stays refused; the process exits normally. Before: SIGSEGV."""
    _, fmu, _ = built
    proc = subprocess.run([sys.executable, "-c", _STALE, str(fmu), str(tmp_path / "unzip")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "S 0" in proc.stdout
    result = proc.stdout.split("R ")[1].strip()
    assert result.endswith("{3} {0} {True}"), result
    assert result.startswith("[3, 3, 0, True]"), result


_BROKEN = textwrap.dedent('''
    import sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(sys.argv[1])
    for i in range(3):  # a host retrying, each time from a fresh unpacked copy
        unzip = extract(sys.argv[1], unzipdir=f"{sys.argv[2]}/copy{i}")
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier="Sine",
                      instanceName=f"retry{i}")
        try:
            s.instantiate(loggingOn=True)  # fmpy prints the FMU's messages
            print("INSTANTIATED")
        except Exception:
            print("REFUSED", flush=True)
    print("ALIVE")
''')


def test_retrying_an_fmu_whose_slave_class_is_missing_never_crashes(built, tmp_path):
    """A Python FMU whose script has no slave class (pythonfmu: fatal "[ctor] findClass")
    is refused on each of three attempts in one process and the process goes on; before,
    the third attempt crashed it (pythonfmu releases Python references once too often on
    that path)."""
    import zipfile

    raw, _, _ = built
    broken_raw = tmp_path / "raw" / "Sine.fmu"
    broken_raw.parent.mkdir()
    with zipfile.ZipFile(raw) as src, zipfile.ZipFile(broken_raw, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            dst.writestr(item, b"x = 1\n" if item.filename == "resources/sine_slave.py" else data)
    fmu = guard_fmu(broken_raw, tmp_path / "Sine.fmu")
    proc = subprocess.run([sys.executable, "-c", _BROKEN, str(fmu), str(tmp_path / "unzip")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = proc.stdout.splitlines()
    assert [ln for ln in lines if ln in ("REFUSED", "INSTANTIATED", "ALIVE")] == \
        ["REFUSED"] * 3 + ["ALIVE"]
    assert sum("findClass" in ln for ln in lines) == 1
    assert sum("an earlier fmi2Instantiate of a Python FMU failed" in ln for ln in lines) == 2
