"""Build the Python FMUs (pythonfmu, FMI 2.0 co-simulation) into ``build/``.

Each FMU bundles a private package under a unique name and a script with a unique module
name (both carry a hash of the core's sources): the native FMU of its network and data,
unpacked (:func:`_carry_engine`), the compiled engine the FMU steps through
(``fmu_src/semisub_fmu.py``), and the core's ctypes binding of it (:func:`_engine_package`).
Its variables are the engine's, read from the carried modelDescription, so the FMU needs only
the standard library and pythonfmu. pythonfmu imports the script while building, so the build
runs in a subprocess.

The FMU's Linux binary is then replaced by a guard library compiled here with gcc
(``fmu_src/native/pythonfmu_guard.c``, see its header) that validates every FMI call, turns
the slave's logged errors into ``fmi2Error`` and never lets a recoverable error become
``fmi2Fatal``; pythonfmu's own wrapper stays in the FMU, unchanged, as
``binaries/linux64/<id>_pythonfmu.so`` behind it. The Windows binary is pythonfmu's, unguarded.
The guard records the Python that built the FMU (:func:`python_record`): a C host starts
that interpreter, whatever its PATH, and is refused with a message where it is missing.

Every FMU is written to a unique temporary name in its folder and renamed into place
(:mod:`floatdamp.harness.files`), so builds into one folder can run at once and a killed build never
leaves a truncated FMU.
"""
from __future__ import annotations

import hashlib
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path

from xml.etree import ElementTree

import floatdamp
from floatdamp.engine.variables import model_name
from floatdamp.mechanics.networks import CONFIGS, fingerprint, tag_suffix
from floatdamp.harness import files
from floatdamp.harness.fmus.fmu_cache import python_record
from floatdamp.harness.fmus.sources import (  # noqa: F401 (re-exported)
    CORE_DIR, GUARD_SOURCES, _guard_sources_bytes, _template_path, build_each, core_tag,
    fmi_headers_dir)

GUARD_CFLAGS = ["-std=c99", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-pthread",
                "-Wall", "-Wextra", "-Werror"]
DEFAULT_OUT = Path("build")


def fmu_script(config: str, core_package: str) -> str:
    """Source of one FMU's script: the template with its core and its concrete class."""
    src = _template_path().read_text()
    marker = 'CORE_PACKAGE = "floatdamp"'
    if marker not in src:
        raise RuntimeError(f"{_template_path()} lost its CORE_PACKAGE line")
    src = src.replace(marker, f'CORE_PACKAGE = "{core_package}"', 1)
    name = model_name(config)
    tag_line = 'STATE_TAG = "floatdamp-dev"'
    if tag_line not in src:
        raise RuntimeError(f"{_template_path()} lost its STATE_TAG line")
    src = src.replace(tag_line, f'STATE_TAG = "{core_package}"', 1)
    src += (f"\n\nclass {name}(SemisubSlave):\n"
            f'    """{name}: FMI 2.0 co-simulation unit built by floatdamp build."""\n\n'
            f'    config = "{config}"\n')
    return src


def build_fmu(config: str, out_dir=DEFAULT_OUT, hydro=None) -> Path:
    """Build ``out_dir/<ModelName>.fmu`` for one configuration; returns its path (a copy
    from :mod:`floatdamp.harness.fmus.fmu_cache` when nothing it is built from changed)."""
    from floatdamp.harness.fmus.fmu_cache import cached_build, python_key

    return cached_build(model_name(config), ["python", config, fingerprint(config),
                                             core_tag(hydro), *python_key()],
                        out_dir, lambda folder: _build_fmu(config, folder, hydro))


def _build_fmu(config: str, out_dir, hydro=None) -> Path:
    name = model_name(config)
    tag = core_tag(hydro) + tag_suffix(config)
    core_package = f"{name.lower()}_core_{tag}"
    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="floatdamp_build_") as tmp:
        tmp = Path(tmp)
        pkg = tmp / core_package
        _engine_package(pkg)
        _carry_engine(config, hydro, pkg, tmp)
        script = tmp / f"{name.lower()}_fmu_{tag}.py"
        script.write_text(fmu_script(config, core_package))
        raw = tmp / "raw"
        cmd = [sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d",
               str(raw), "--handle-state", "--serialize-state", str(pkg)]
        proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"pythonfmu build failed for {name}:\n{proc.stderr[-2000:]}")
        guard_fmu(raw / f"{name}.fmu", out_dir / f"{name}.fmu")
    return out_dir / f"{name}.fmu"


def _engine_package(pkg: Path) -> None:
    """The FMU's private package: the core's version and its ctypes binding of the compiled
    engine (:mod:`floatdamp.engine.compiled`, standard library only), nothing else of it."""
    (pkg / "engine").mkdir(parents=True)
    version = f"__version__ = {floatdamp.__version__!r}\n"
    (pkg / "__init__.py").write_text('"""A floatdamp Python FMU\'s compiled engine."""\n' + version)
    (pkg / "engine" / "__init__.py").write_text("")
    shutil.copy(CORE_DIR / "engine" / "compiled.py", pkg / "engine" / "compiled.py")


def _carry_engine(config: str, hydro, pkg: Path, tmp: Path) -> None:
    """The native FMU of ``config`` and ``hydro``, unpacked into the core copy ``pkg``
    (:func:`floatdamp.engine.compiled.engine_folder`): the engine the Python FMU steps
    through. Its binaries for this system, its resources and its modelDescription only."""
    from floatdamp.engine.compiled import binary_folder, engine_folder
    from floatdamp.harness.fmus.native import build_native_fmu

    fmu = build_native_fmu(config, tmp / "engine", hydro)
    dest = engine_folder(pkg)
    with zipfile.ZipFile(fmu) as z:
        for name in z.namelist():
            if name == "modelDescription.xml" or name.startswith(
                    (f"binaries/{binary_folder()}/", "resources/")):
                z.extract(name, dest)


def build_force_source(out_dir=DEFAULT_OUT) -> Path:
    """Build ``out_dir/HarmonicForce.fmu``, a small load source for two-FMU systems."""
    from floatdamp.harness.fmus.fmu_cache import cached_build, python_key

    src = CORE_DIR.parent / "harmonic_force_fmu.py"
    key = ["force", hashlib.sha256(src.read_bytes() + _guard_sources_bytes()).hexdigest(),
           *python_key()]
    return cached_build("HarmonicForce", key, out_dir, _build_force_source)


def _build_force_source(out_dir) -> Path:
    src = CORE_DIR.parent / "harmonic_force_fmu.py"
    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="floatdamp_build_") as tmp:
        script = Path(tmp) / "floatdamp_harmonic_force_fmu.py"
        script.write_text(src.read_text())
        raw = Path(tmp) / "raw"
        proc = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script),
                               "-d", str(raw)], cwd=tmp, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"pythonfmu build failed for HarmonicForce:\n{proc.stderr[-2000:]}")
        guard_fmu(raw / "HarmonicForce.fmu", out_dir / "HarmonicForce.fmu")
    return out_dir / "HarmonicForce.fmu"


# ---------------------------------------------------------------------- guard library
_TYPES = {"Real": "TYPE_REAL", "Integer": "TYPE_INTEGER", "Boolean": "TYPE_BOOLEAN",
          "String": "TYPE_STRING"}  # frame.h
#: pythonfmu's log categories, for a modelDescription that lists none
_PYTHONFMU_CATEGORIES = ("logStatusWarning", "logStatusDiscard", "logStatusError",
                         "logStatusFatal", "logAll")


def _libpython() -> tuple[str, str]:
    """(path, soname) of the shared libpython of the building interpreter."""
    version = sysconfig.get_config_var("VERSION") or f"{sys.version_info[0]}.{sys.version_info[1]}"
    soname = sysconfig.get_config_var("INSTSONAME") or ""
    if ".so" not in soname:
        soname = f"libpython{version}.so.1.0"
    path = Path(sysconfig.get_config_var("LIBDIR") or "") / soname
    return (str(path) if path.exists() else soname), soname


def guard_header(model_description: bytes, inner_file: str, lib_python=None,
                 python=None) -> str:
    """``guard_model.h``: the tables the guard needs, read from the FMU's modelDescription,
    and the Python that built it (``python``: :func:`python_record` by default)."""
    root = ElementTree.fromstring(model_description)
    cs = root.find("CoSimulation")
    ident = cs.get("modelIdentifier")
    rows = []
    for sv in root.find("ModelVariables"):
        kind = next(iter(sv)).tag
        caus, var = sv.get("causality", "local"), sv.get("variability", "continuous")
        code = {"input": "CAUSALITY_INPUT", "output": "CAUSALITY_OUTPUT"}.get(caus)
        if caus == "parameter":
            code = "CAUSALITY_FIXED" if var == "fixed" else "CAUSALITY_TUNABLE"
        rows.append((int(sv.get("valueReference")), sv.get("name"), _TYPES[kind],
                     code or "CAUSALITY_OTHER"))
    rows.sort()
    if [r[0] for r in rows] != list(range(len(rows))):
        raise RuntimeError(f"{ident}: value references are not 0..n-1")
    categories = [c.get("name") for c in root.iter("Category")] or list(_PYTHONFMU_CATEGORIES)
    if "logAll" not in categories:
        categories.append("logAll")
    lib_path, soname = lib_python or _libpython()
    python = python or python_record()
    in_venv = sys.prefix != sys.base_prefix
    paths = sysconfig.get_paths()
    site = ":".join(dict.fromkeys([paths["purelib"], paths["platlib"]])) if in_venv else ""

    def c_string(x: str) -> str:
        return '"' + x.replace("\\", "\\\\").replace('"', '\\"') + '"'

    lines = [f"/* {ident}: GENERATED by floatdamp build (harness/fmus/build.py), do not edit. */",
             f"#define GUARD_IDENTIFIER {c_string(ident)}",
             f"#define GUARD_GUID {c_string(root.get('guid'))}",
             f"#define GUARD_INNER_FILE {c_string(inner_file)}",
             f"#define GUARD_LIBPYTHON {c_string(lib_path)}",
             f"#define GUARD_LIBPYTHON_SONAME {c_string(soname)}",
             f"#define GUARD_PYTHONPATH {c_string(site)}",
             f"#define GUARD_PYTHON_EXECUTABLE {c_string(python['executable'])}",
             f"#define GUARD_PYTHON_STDLIB {c_string(python['stdlib'])}",
             f"#define GUARD_PYTHON_DYNLOAD {c_string(python['dynload'])}",
             f"#define GUARD_CAN_STATE {int(cs.get('canGetAndSetFMUstate') == 'true')}",
             f"#define G_N_VARS {len(rows)}",
             "static const int G_TYPE[G_N_VARS] = {" + ", ".join(r[2] for r in rows) + "};",
             "static const int G_CAUS[G_N_VARS] = {" + ", ".join(r[3] for r in rows) + "};",
             f"#define G_N_CATEGORIES {len(categories)}",
             "static const char *const G_CATEGORIES[G_N_CATEGORIES] = {"
             + ", ".join(c_string(c) for c in categories) + "};",
             "static const char *const G_NAME[G_N_VARS] = {"
             + ", ".join(c_string(r[1]) for r in rows) + "};"]
    return "\n".join(lines) + "\n"


def compile_guard(header: str, out_so: Path, extra_flags=()) -> None:
    """Compile the guard library with ``header`` as its ``guard_model.h``."""
    with tempfile.TemporaryDirectory(prefix="floatdamp_guard_") as tmp:
        (Path(tmp) / "guard_model.h").write_text(header)
        cmd = ["gcc", *GUARD_CFLAGS, *extra_flags, f"-I{tmp}", f"-I{GUARD_SOURCES[0].parent}",
               f"-I{fmi_headers_dir()}", *[str(p) for p in GUARD_SOURCES if p.suffix == ".c"],
               "-o", str(out_so), "-ldl", "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"gcc failed for the pythonfmu guard:\n{proc.stderr[-4000:]}")


def guard_fmu(raw_fmu: Path, out_fmu: Path, extra_flags=(), python=None) -> Path:
    """Copy a pythonfmu FMU to ``out_fmu`` (atomically) with the guard as its Linux binary
    and pythonfmu's wrapper behind it (``<id>_pythonfmu.so``); the guard's sources go to
    ``documentation/pythonfmu_guard/``. ``python``: the interpreter record
    (:func:`python_record` by default)."""
    if shutil.which("gcc") is None:
        raise RuntimeError("gcc is needed to build the Python FMUs' guard library "
                           "(Debian: apt-get install gcc)")
    with zipfile.ZipFile(raw_fmu) as z:
        md = z.read("modelDescription.xml")
        ident = ElementTree.fromstring(md).find("CoSimulation").get("modelIdentifier")
        so = f"binaries/linux64/{ident}.so"
        inner = f"{ident}_pythonfmu.so"
        header = guard_header(md, inner, python=python)
        with tempfile.TemporaryDirectory(prefix="floatdamp_guard_") as tmp:
            guard_so = Path(tmp) / f"{ident}.so"
            compile_guard(header, guard_so, extra_flags)
            with files.atomic_path(out_fmu) as part, \
                    zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as out:
                for item in z.infolist():
                    data = z.read(item.filename)
                    if item.filename == so:
                        out.writestr(f"binaries/linux64/{inner}", data)
                        out.write(guard_so, so)
                    else:
                        out.writestr(item, data)
                for path in GUARD_SOURCES:
                    out.writestr(f"documentation/pythonfmu_guard/{path.name}", path.read_text())
                out.writestr("documentation/pythonfmu_guard/guard_model.h", header)
    return out_fmu


def build_all(out_dir=DEFAULT_OUT, configs=CONFIGS, hydro=None, progress=print) -> list[Path]:
    """The three Python FMUs in ``out_dir``."""
    return build_each(build_fmu, out_dir, configs, hydro, progress)
