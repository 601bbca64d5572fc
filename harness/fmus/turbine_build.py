"""Build the turbine-side pythonfmu FMUs: ``Rotor5MW.fmu`` and ``Wind.fmu``.

As :mod:`floatdamp.harness.fmus.build` does for the platform FMUs: each FMU bundles a private copy of the
core under a unique package name and a script with a unique module name (both carry a hash of
the sources and bundled files), because all Python FMUs in a process share one
``sys.modules``; pythonfmu imports the script while building, so the build runs in a
subprocess. The copy holds only what these FMUs use (``floatdamp/__init__.py``,
``errors.py``, ``platform.py`` with its platform file and generated output forms, and
``aero/``), so they are independent of the platform FMUs.

``Rotor5MW.fmu`` also carries ROSCO (``rosco`` wheel 2.10.6): ``resources/rosco/libdiscon.so``,
the runtime libraries it links against (``runtime/libgfortran*``, ``libquadmath*``,
``libmvec*``), ``DISCON.IN`` and ``Cp_Ct_Cq.NREL5MW.txt`` for the NREL 5 MW; the FMU needs
no ROSCO installation (linux64 only, like the wheel's library). ``Wind.fmu`` needs PyConTurb
in the Python that runs it for turbulent wind.
"""
from __future__ import annotations

import hashlib
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import floatdamp
from floatdamp.harness.fmus.build import guard_fmu
from floatdamp.aero.rotor import DISCON_NAME, PERF_NAME, installed_rosco_files

CORE_DIR = Path(floatdamp.__file__).resolve().parent
FMU_SRC = CORE_DIR.parent
DEFAULT_OUT = Path("build")
#: The part of the core the Rotor5MW and Wind FMUs carry: the rotor reads the turbine's
#: numbers from the platform file (platform.py, with its generated output forms).
_CORE_FILES = ("__init__.py", "console.py", "errors.py", "platform.py",
               "mechanics/__init__.py", "mechanics/_generated/__init__.py",
               "mechanics/_generated/outputs.py", "data/platforms/oc4_nrel5mw.toml")


def _core_sources() -> list[Path]:
    files = [CORE_DIR / f for f in _CORE_FILES]
    files += sorted(p for p in (CORE_DIR / "aero").glob("*.py"))
    return files


def _tag(template: Path, extra=()) -> str:
    """Hash of the core copy, the FMU template and the bundled files (8 hex digits)."""
    h = hashlib.sha256()
    for path in [*_core_sources(), template, *extra]:
        h.update(path.name.encode())
        h.update(Path(path).read_bytes())
    return h.hexdigest()[:8]


def _copy_core(dst: Path) -> None:
    (dst / "aero").mkdir(parents=True)
    for f in _CORE_FILES:
        (dst / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(CORE_DIR / f, dst / f)
    for f in (CORE_DIR / "aero").glob("*.py"):
        shutil.copyfile(f, dst / "aero" / f.name)


def _script(template: Path, core_package: str) -> str:
    src = template.read_text()
    marker = 'CORE_PACKAGE = "floatdamp"'
    if marker not in src:
        raise RuntimeError(f"{template} lost its CORE_PACKAGE line")
    return src.replace(marker, f'CORE_PACKAGE = "{core_package}"', 1)


def _build(name: str, template: Path, out_dir, extra_files=(), add_resources=None) -> Path:
    """``out_dir/<name>.fmu`` (a copy from :mod:`floatdamp.harness.fmus.fmu_cache` when nothing it is built
    from changed)."""
    from floatdamp.harness.fmus.build import GUARD_SOURCES
    from floatdamp.harness.fmus.fmu_cache import cached_build, python_key

    key = ["turbine", _tag(template, [*extra_files, *GUARD_SOURCES]), *python_key()]
    return cached_build(name, key, out_dir, lambda folder: _build_uncached(
        name, template, folder, extra_files, add_resources))


def _build_uncached(name: str, template: Path, out_dir, extra_files, add_resources) -> Path:
    tag = _tag(template, extra_files)
    core_package = f"{name.lower()}_core_{tag}"
    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="floatdamp_build_") as tmp:
        tmp = Path(tmp)
        pkg = tmp / core_package
        _copy_core(pkg)
        project = [str(pkg)]
        if add_resources is not None:
            project += [str(p) for p in add_resources(tmp)]
        script = tmp / f"{name.lower()}_fmu_{tag}.py"
        script.write_text(_script(template, core_package))
        raw = tmp / "raw"
        cmd = [sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d",
               str(raw), *project]
        proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"pythonfmu build failed for {name}:\n{proc.stderr[-2000:]}")
        # the same guard as the platform FMUs: without it, pythonfmu's wrapper destroys its
        # interpreter handle twice at process exit (valgrind: invalid read in
        # finalizePythonInterpreter), which aborted libcosim runs after their output
        guard_fmu(raw / f"{name}.fmu", out_dir / f"{name}.fmu")
    return out_dir / f"{name}.fmu"


def build_rotor_fmu(out_dir=DEFAULT_OUT) -> Path:
    """Build ``out_dir/Rotor5MW.fmu`` with ROSCO bundled; returns its path."""
    files = installed_rosco_files()

    def rosco_folder(tmp: Path):
        folder = tmp / "rosco"
        (folder / "runtime").mkdir(parents=True)
        shutil.copyfile(files.library, folder / "libdiscon.so")
        for lib in files.runtime:
            shutil.copyfile(lib, folder / "runtime" / Path(lib).name)
        shutil.copyfile(files.discon, folder / DISCON_NAME)
        shutil.copyfile(files.performance, folder / PERF_NAME)
        return [folder]

    extra = [files.library, files.discon, files.performance, *files.runtime]
    return _build("Rotor5MW", FMU_SRC / "rotor_fmu.py", out_dir, extra, rosco_folder)


def build_wind_fmu(out_dir=DEFAULT_OUT) -> Path:
    """Build ``out_dir/Wind.fmu``; returns its path."""
    return _build("Wind", FMU_SRC / "wind_fmu.py", out_dir)
