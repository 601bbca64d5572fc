"""Windows binaries of the native FMUs (FMI 2.0: binaries/win64/<model>.dll, FMI 3.0:
binaries/x86_64-windows/<model>.dll, cross-built with mingw-w64): a PE32+ DLL exporting the
FMI co-simulation functions, importing Windows system DLLs only, whose decays under wine64
are the Linux binary's; MoorDyn (mooring_model = 2) refused with a clear message.

Both binaries of one SemisubTMD FMU are driven by the same small C host
(tests/data/fmi2_host.c, tests/data/fmi3_host.c), cross-built for Windows and built for
Linux; the FMI 2.0 Linux host is itself checked against fmpy (floatdamp.harness.evaluation.fmu_runner), and the
FMI 3.0 decays against the FMI 2.0 ones.
"""
import math
import os
import re
import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

from floatdamp.harness.fmus.build import fmi_headers_dir
from floatdamp.harness.fmus.native import BINARY_FOLDER, WIN64_FOLDER
from floatdamp.harness.evaluation.fmu_runner import RUN_ENTRY  # exported beside the FMI functions
from floatdamp.harness.fmus.win64 import MACHINE_AMD64, build_win64_binary, mingw_compiler, pe_exports

HOST_C = {fmi: Path(__file__).parent / "data" / f"fmi{fmi}_host.c" for fmi in (2, 3)}
DT, STOP = 0.01, 250.0
TOL = 1e-12
#: first wine run in a new prefix (wineboot) and each host run, with room for a slow CI
BOOT_TIMEOUT_S, RUN_TIMEOUT_S = 300, 300
#: FMI 2.0 standard, section 2.1 (common to both kinds) and 4.2 (co-simulation)
FMI2_COMMON = ("fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging",
               "fmi2Instantiate", "fmi2FreeInstance", "fmi2SetupExperiment",
               "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
               "fmi2Reset", "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString",
               "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString",
               "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
               "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
               "fmi2GetDirectionalDerivative")
FMI2_COSIMULATION = ("fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives",
                     "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus",
                     "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus")
MOORDYN_REFUSED = "MoorDyn (mooring_model = 2) is not available in the win64 binary"


def wine64_program():
    """Debian's wine64 loader (the package puts it in /usr/lib/wine, not on PATH)."""
    found = shutil.which("wine64")
    if found is None and os.access("/usr/lib/wine/wine64", os.X_OK):
        found = "/usr/lib/wine/wine64"
    return found


WINE64 = wine64_program()
WINESERVER = shutil.which("wineserver") or "/usr/lib/wine/wineserver"
pytestmark = [
    pytest.mark.skipif(mingw_compiler() is None,
                       reason="mingw-w64 not installed (apt-get install gcc-mingw-w64-x86-64)"),
    pytest.mark.skipif(WINE64 is None, reason="wine64 not installed (apt-get install wine64)"),
    pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not available"),
]


def windows_path(path: Path) -> str:
    """The path as a Windows program under wine sees it (wine maps Z: to /)."""
    return "Z:" + str(path).replace("/", "\\")


class Win64:
    """One native FMU of FMI ``fmi`` (``fmu``; default a SemisubTMD built here) unzipped with
    its cross-built DLL, and the host of that version built both ways; run() drives either
    binary. ``env``: the wine environment of another instance (its prefix, booted once), else
    a new prefix."""

    def __init__(self, root: Path, fmi: int = 2, env: dict | None = None, fmu=None):
        from floatdamp.harness.fmus.native import build_native_fmu

        if fmu is None:
            fmu = build_native_fmu("tmd", root / "fmu", fmi=fmi)
        self.fmi = fmi
        self.unzip = root / Path(fmu).stem
        with zipfile.ZipFile(fmu) as z:
            z.extractall(self.unzip)
        md = ElementTree.parse(self.unzip / "modelDescription.xml").getroot()
        self.guid = md.get("guid" if fmi == 2 else "instantiationToken")
        self.name = md.find("CoSimulation").get("modelIdentifier")
        variables = list(md.iter("ScalarVariable") if fmi == 2 else md.find("ModelVariables"))
        self.vr = {v.get("name"): int(v.get("valueReference")) for v in variables}
        # the host's type letter of each variable (FMI 2.0: the type element's tag)
        kind = {"Integer": "i", "Int32": "i", "Boolean": "b"}
        self.types = {v.get("name"): kind.get(v[0].tag if fmi == 2 else v.tag, "r")
                      for v in variables}
        sources = self.unzip / "sources"
        self.dll = self.unzip / "binaries" / WIN64_FOLDER[fmi] / f"{self.name}.dll"
        self.so = self.unzip / "binaries" / BINARY_FOLDER[fmi] / f"{self.name}.so"
        if fmi == 2:  # rebuilt from the FMU's own sources/; FMI 3.0: the DLL as shipped
            build_win64_binary(sources, self.name, self.dll)
        host_c = HOST_C[fmi]
        self.host_exe, self.host = root / f"{host_c.stem}.exe", root / host_c.stem
        headers = f"-I{fmi_headers_dir()}"  # fmpy's FMI headers (sources/ has a copy)
        for cmd in ([mingw_compiler(), "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror",
                     headers, str(host_c), "-o", str(self.host_exe), "-static-libgcc"],
                    ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", headers,
                     str(host_c), "-o", str(self.host), "-lm", "-ldl"]):
            proc = subprocess.run(cmd, capture_output=True, text=True)
            assert proc.returncode == 0, proc.stderr
        self.owns_prefix = env is None
        if env is None:
            # a private prefix, no desktop, no Mono/Gecko installers: wineboot only
            env = {**os.environ, "WINEPREFIX": str(root / "wineprefix"), "WINEDEBUG": "-all",
                   "WINEDLLOVERRIDES": "mscoree,mshtml=", "DISPLAY": ""}
            subprocess.run([WINE64, "wineboot", "--init"], env=env, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL, timeout=BOOT_TIMEOUT_S)
        self.env = env

    def run(self, windows: bool, values: dict, stop=STOP, output="heave"):
        """(return code, ``output`` after every step, the host's RMS, log lines) of one run."""
        args = []
        for name, value in values.items():
            kind = self.types[name]
            args += [kind, str(self.vr[name]), repr(float(value)) if kind == "r"
                     else str(int(value))]
        tail = [self.guid, "", repr(stop), repr(DT), str(self.vr[output]), *args]
        resources = self.unzip / "resources"
        if windows:
            if self.fmi == 2:  # fmuResourceLocation as a Windows host passes it: file:///Z:/...
                tail[1] = "file:///" + windows_path(resources).replace("\\", "/")
            else:  # FMI 3.0 resourcePath: the local folder with a trailing separator
                tail[1] = windows_path(resources) + "\\"
            cmd = [WINE64, str(self.host_exe), windows_path(self.dll), *tail]
        else:
            tail[1] = resources.as_uri() if self.fmi == 2 else f"{resources}/"
            cmd = [str(self.host), str(self.so), *tail]
        # into a file, not a pipe: wine's services inherit the host's output and hold a pipe
        # open until the wineserver's idle exit (3 s a run)
        with tempfile.TemporaryFile("w+") as out:
            proc = subprocess.run(cmd, env=self.env, stdout=out, stderr=subprocess.DEVNULL,
                                  timeout=RUN_TIMEOUT_S)
            out.seek(0)
            lines = out.read().splitlines()
        self.last_output = lines
        y = np.array([float(s.split()[1]) for s in lines if s.startswith("y ")])
        rms = [float(s.split()[1]) for s in lines if s.startswith("rms ")]
        logs = [s for s in lines if s.startswith(("log ", "error "))]
        return proc.returncode, y, (rms[0] if rms else math.nan), logs

    def close(self):
        if self.owns_prefix and os.access(WINESERVER, os.X_OK):  # this prefix's server only
            subprocess.run([WINESERVER, "-k"], env=self.env, capture_output=True, timeout=60)


@pytest.fixture(scope="module")
def win64(tmp_path_factory):
    w = Win64(tmp_path_factory.mktemp("win64"))
    yield w
    w.close()


@pytest.fixture(scope="module")
def win64_fmi3(tmp_path_factory, win64):
    """The FMI 3.0 FMU, run in the FMI 2.0 fixture's wine prefix (one wineboot)."""
    return Win64(tmp_path_factory.mktemp("win64_fmi3"), fmi=3, env=win64.env)


def assert_imports_windows_system_dlls_only(dll):
    """KERNEL32.dll and msvcrt.dll only (when mingw's objdump is there to list them)."""
    objdump = shutil.which("x86_64-w64-mingw32-objdump")
    if objdump is not None:
        text = subprocess.run([objdump, "-p", str(dll)], capture_output=True,
                              text=True).stdout
        imports = {s.split(":", 1)[1].strip().lower() for s in text.splitlines()
                   if "DLL Name:" in s}
        assert imports == {"kernel32.dll", "msvcrt.dll"}


def test_dll_is_pe32plus_exporting_the_fmi2_cosimulation_functions(win64):
    """x86-64 PE32+, exactly the FMI 2.0 common and co-simulation functions and the run
    entry exported (the linux64 binary's set), and only Windows system DLLs imported."""
    machine, names = pe_exports(win64.dll)
    assert machine == MACHINE_AMD64
    assert names == set(FMI2_COMMON + FMI2_COSIMULATION + RUN_ENTRY)
    assert_imports_windows_system_dlls_only(win64.dll)


def test_pe_exports_refuses_what_is_not_pe32plus(win64):
    with pytest.raises(ValueError, match="no MZ header"):
        pe_exports(win64.so)


def assert_same_decay(win64, values):
    """The win64 binary under wine and the linux64 binary, same host, same calls: heave
    after every step within TOL of its largest magnitude, RMS within TOL relative."""
    rc_w, y_w, rms_w, logs_w = win64.run(True, values)
    rc_l, y_l, rms_l, logs_l = win64.run(False, values)
    assert rc_w == 0 and rc_l == 0, (logs_w, logs_l)
    n = int(round(STOP / DT))
    assert len(y_w) == len(y_l) == n
    # a decay from the 1 m release, not a platform at rest
    assert 0.05 < rms_l < 1.0 and np.abs(y_l[-1000:]).max() < 0.5 * np.abs(y_l[:1000]).max()
    assert abs(rms_w / rms_l - 1.0) <= TOL
    np.testing.assert_allclose(y_w, y_l, rtol=0, atol=TOL * np.abs(y_l).max())
    return y_l, rms_l


def test_heave_decay_under_wine_equals_linux64(win64):
    """250 s heave decay from z1_0 = 1 m at 0.01 s; the Linux host is fmpy's run too."""
    from floatdamp.harness.evaluation.fmu_runner import FMURunner

    y_l, rms_l = assert_same_decay(win64, {"z1_0": 1.0})
    fmu = next((win64.unzip.parent / "fmu").glob("*.fmu"))
    with FMURunner(fmu, "win64_reference") as r:
        y_f = r.run({"z1_0": 1.0}, len(y_l), DT)[:, 0]
    np.testing.assert_allclose(y_l, y_f, rtol=0, atol=TOL * np.abs(y_f).max())


def test_native_wind_under_wine_equals_linux64(win64, tmp_path):
    """The native Wind FMU's DLL (built from its sources/) under wine and its linux64
    binary, same host and calls: ten minutes of Kaimal turbulence (U 11 m/s, TI 0.1, seed
    7) at 0.01 s, equal to 1e-12 of the speed, and turbulent indeed (std within 15 % of
    TI U)."""
    from floatdamp.harness.fmus.native_wind import build_native_wind_fmu

    wind = Win64(tmp_path, env=win64.env, fmu=build_native_wind_fmu(tmp_path / "fmu"))
    values = {"mean_wind_speed": 11.0, "turbulence_intensity": 0.1, "wind_seed": 7}
    rc_w, y_w, _, logs_w = wind.run(True, values, stop=600.0, output="wind_speed")
    rc_l, y_l, _, logs_l = wind.run(False, values, stop=600.0, output="wind_speed")
    assert rc_w == 0 and rc_l == 0, (logs_w, logs_l)
    assert len(y_w) == len(y_l) == 60000
    np.testing.assert_allclose(y_w, y_l, rtol=0, atol=TOL * np.abs(y_l).max())
    assert abs(y_l.std() / 1.1 - 1.0) < 0.15 and abs(y_l.mean() / 11.0 - 1.0) < 0.02


def test_native_rotor_under_wine_equals_linux64(win64, tmp_path):
    """The native Rotor5MW's DLL with ROSCO cross-built from its sources (install-rosco):
    PE32+ DLLs importing only Windows system DLLs; under wine, two minutes at 16 m/s with
    the floating tuning and at 7 m/s equal the linux64 binary (its own ROSCO, the wheel's) to
    1e-12 in blade pitch, rotor speed and thrust; ROSCO's text stays off the host's output,
    and its temporary files are gone."""
    from floatdamp.aero.rotor import installed_rosco_files
    from floatdamp.harness.fmus.native_rotor import build_native_rotor_fmu

    if installed_rosco_files().windows_library is None:
        pytest.skip("ROSCO is not built for Windows: apt-get install gfortran-mingw-w64-x86-64, "
                    "then floatdamp install-rosco")
    rotor = Win64(tmp_path, env=win64.env, fmu=build_native_rotor_fmu(tmp_path / "fmu"))
    for dll in (rotor.dll, rotor.unzip / "resources" / "rosco" / "DISCON.dll"):
        assert pe_exports(dll)[0] == MACHINE_AMD64
        assert_imports_windows_system_dlls_only(dll)
    assert set(pe_exports(rotor.dll)[1]) == set(FMI2_COMMON + FMI2_COSIMULATION + RUN_ENTRY)
    floating = {"pitch_loop_frequency": 0.232, "floating_feedback_gain": -0.07}
    for values in ({"wind_speed": 16.0, **floating}, {"wind_speed": 7.0}):
        for output in ("blade_pitch", "rotor_speed", "thrust"):
            rc_w, y_w, _, logs_w = rotor.run(True, values, stop=120.0, output=output)
            printed = [s for s in rotor.last_output if not s.startswith(("y ", "rms ", "log "))]
            rc_l, y_l, _, logs_l = rotor.run(False, values, stop=120.0, output=output)
            assert rc_w == 0 and rc_l == 0, (logs_w, logs_l)
            assert printed == [] and len(y_w) == len(y_l) == 12000
            np.testing.assert_allclose(y_w, y_l, rtol=0, atol=TOL * np.abs(y_l).max())
    # the rotor ran its controller: rated speed at 16 m/s, region 2 at 7 m/s
    rc, speed, _, _ = rotor.run(True, {"wind_speed": 16.0, **floating}, stop=120.0,
                                output="rotor_speed")
    assert abs(speed[-1] - 12.1) < 0.2
    temp = Path(rotor.env["WINEPREFIX"]) / "drive_c"
    assert not list(temp.rglob("floatdamp_rosco_*"))


def test_catenary_cummins_drag_decay_under_wine_equals_linux64(win64):
    """mooring_model = 3 (quasi-static catenary), Cummins radiation and Morison drag."""
    assert_same_decay(win64, {"z1_0": 1.0, "mooring_model": 3, "radiation_model": 1,
                              "viscous_drag": True})


def test_moordyn_is_refused_under_wine_with_its_reason(win64):
    """mooring_model = 2 fails at fmi2ExitInitializationMode with fmi2Error and the reason,
    under wine; the same call works on linux64."""
    rc, y, _, logs = win64.run(True, {"z1_0": 1.0, "mooring_model": 2}, stop=1.0)
    assert rc == 1 and len(y) == 0
    assert "error fmi2ExitInitializationMode 3" in logs  # fmi2Error, not fatal
    assert any(s.startswith("log 3 ") and MOORDYN_REFUSED in s for s in logs), logs
    rc, y, _, logs = win64.run(False, {"z1_0": 1.0, "mooring_model": 2}, stop=1.0)
    assert rc == 0 and len(y) == 100, logs


def fmi3_functions() -> set[str]:
    """Every function fmpy's fmi3Functions.h declares (FMI 3.0, section 2.3)."""
    text = (fmi_headers_dir() / "fmi3Functions.h").read_text()
    return set(re.findall(r"^FMI3_Export\s+fmi3\w+TYPE\s+(fmi3\w+)\s*;", text, re.M))


def test_fmi3_dll_is_pe32plus_exporting_every_fmi3_function(win64_fmi3):
    """binaries/x86_64-windows: x86-64 PE32+, exporting exactly the functions of
    fmi3Functions.h, the set the x86_64-linux binary exports, and only Windows system DLLs
    imported."""
    declared = fmi3_functions()
    assert len(declared) > 60 and "fmi3InstantiateCoSimulation" in declared  # header parsed
    machine, names = pe_exports(win64_fmi3.dll)
    assert machine == MACHINE_AMD64
    assert names == declared | set(RUN_ENTRY)
    nm = shutil.which("nm")
    if nm is not None:
        text = subprocess.run([nm, "-D", "--defined-only", str(win64_fmi3.so)],
                              capture_output=True, text=True).stdout
        assert {s.split()[-1] for s in text.splitlines() if " T fmi3" in s} == declared
    assert_imports_windows_system_dlls_only(win64_fmi3.dll)


def test_fmi3_heave_decay_under_wine_equals_x86_64_linux_and_fmi2(win64_fmi3, win64):
    """250 s heave decay from z1_0 = 1 m at 0.01 s: the FMI 3.0 DLL under wine is the
    x86_64-linux binary's (same host), which is the FMI 2.0 linux64 binary's."""
    y3, rms3 = assert_same_decay(win64_fmi3, {"z1_0": 1.0})
    rc, y2, rms2, logs = win64.run(False, {"z1_0": 1.0})
    assert rc == 0, logs
    assert abs(rms3 / rms2 - 1.0) <= TOL
    np.testing.assert_allclose(y3, y2, rtol=0, atol=TOL * np.abs(y2).max())


def test_fmi3_catenary_cummins_drag_decay_under_wine_equals_x86_64_linux(win64_fmi3, win64):
    """mooring_model = 3 (quasi-static catenary), Cummins radiation and Morison drag, FMI 3.0
    Int32 and Boolean setters: under wine as on x86_64-linux, as in FMI 2.0."""
    values = {"z1_0": 1.0, "mooring_model": 3, "radiation_model": 1, "viscous_drag": True}
    y3, rms3 = assert_same_decay(win64_fmi3, values)
    rc, y2, rms2, logs = win64.run(False, values)
    assert rc == 0, logs
    assert abs(rms3 / rms2 - 1.0) <= TOL
    np.testing.assert_allclose(y3, y2, rtol=0, atol=TOL * np.abs(y2).max())


def test_fmi3_moordyn_is_refused_under_wine_with_its_reason(win64_fmi3):
    """mooring_model = 2 fails at fmi3ExitInitializationMode with fmi3Error and the reason,
    under wine; the same call works on x86_64-linux."""
    rc, y, _, logs = win64_fmi3.run(True, {"z1_0": 1.0, "mooring_model": 2}, stop=1.0)
    assert rc == 1 and len(y) == 0
    assert "error fmi3ExitInitializationMode 3" in logs  # fmi3Error, not fatal
    assert any(s.startswith("log 3 ") and MOORDYN_REFUSED in s for s in logs), logs
    rc, y, _, logs = win64_fmi3.run(False, {"z1_0": 1.0, "mooring_model": 2}, stop=1.0)
    assert rc == 0 and len(y) == 100, logs
