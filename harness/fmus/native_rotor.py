"""Build the native Rotor5MW FMU: ``fmu_src/native/rotor_model.c`` behind the shared frame,
ROSCO's DISCON per instance in ``rosco_controller.c``, with ROSCO's compiled controller and its NREL 5 MW inputs in ``resources/rosco/`` (the layout
of the Python Rotor5MW FMU, :func:`floatdamp.aero.rotor.bundled_rosco_files`).

Everything the model needs that Python computes is written into the generated
``rotor_model.h``: the variable table (:data:`floatdamp.aero.rotor.ROTOR_VARIABLES`, one
table for both Rotor5MW FMUs), the turbine's constants, the Cp/Ct/Cq tables as
:class:`~floatdamp.aero.rotor.PerformanceTables` reads them, the DISCON.IN settings of the
operating point, and the parameter-free part of the pitch-loop tuning
(:func:`floatdamp.aero.tuning.tune_pitch_loop`: angles, fitted a and b, Fl_Kp). So the C file
ports no parser, linearisation or least-squares fit. The FMU carries ``binaries/win64`` (and
ROSCO's ``DISCON.dll`` in ``resources/rosco``) when ``floatdamp install-rosco`` has built
ROSCO for Windows and mingw-w64 is installed (:mod:`floatdamp.harness.fmus.rosco_setup`).
"""
from __future__ import annotations

import hashlib
import shutil
import tempfile
import uuid
from pathlib import Path

import floatdamp
from floatdamp.aero import rotor, tuning
from floatdamp.harness.fmus import win64
from floatdamp.harness.fmus.build import fmi_headers_dir
from floatdamp.harness.fmus.native import (BINARY_FOLDER, CFLAGS, FMI_HEADERS, FMI_LAYERS, LDLIBS,
                                           NATIVE_DIR, _c_double, _c_list, _c_string,
                                           compile_and_pack, header_prologue,
                                           included_by_every_module, table_header,
                                           table_model_description)

NAME = "Rotor5MW"
#: the folder of ROSCO's files in ``resources/``, and its Windows library's name there
ROSCO_FOLDER = "rosco"
LINUX_LIBRARY = "libdiscon.so"
WINDOWS_LIBRARY = "DISCON.dll"


def c_files(fmi: int = 2) -> tuple[str, ...]:
    """The files of the native Rotor5MW FMU copied into ``sources/`` (C files compiled)."""
    return ("frame.c", "frame.h", FMI_LAYERS[fmi], "values.c", "values.h", "rosco_controller.c",
            "rosco_controller.h", "rotor_model.c")


def model_header(guid: str, files: rotor.RoscoFiles) -> str:
    """The generated ``rotor_model.h``: variables, constants, tables, tuning data."""
    table = rotor.ROTOR_VARIABLES
    shipped = rotor.DisconFile.read(files.discon)
    settings = rotor.ControllerSettings.from_discon(shipped)
    tables = rotor.PerformanceTables.read(files.performance)
    turbine = rotor.Rotor(tables)
    # the schedule's parts that do not depend on omega_pc, zeta_pc (any positive pair)
    tuned = tuning.tune_pitch_loop(turbine, shipped, 1.0, 1.0)
    empty = sorted(rotor.empty_arrays(shipped))
    lines = header_prologue(NAME, guid, len(table), "harness/fmus/native_rotor.py")

    def const(name, value):
        lines.append(f"#define {name} {_c_double(value)}")

    for name, value in (("RHO_AIR", turbine.rho), ("ROTOR_RADIUS", turbine.radius),
                        ("ROTOR_AREA", turbine.area), ("GEARBOX_RATIO", rotor.GEARBOX_RATIO),
                        ("J_DRIVETRAIN", rotor.J_DRIVETRAIN),
                        ("GENERATOR_EFFICIENCY", rotor.GENERATOR_EFFICIENCY),
                        ("V_MIN", rotor.V_MIN), ("RPM", rotor.RPM),
                        ("ROTOR_MAX_STEP", rotor.MAX_STEP), ("FEATHERED", rotor.FEATHERED),
                        ("TSR_OPT", settings.tsr_opt), ("GEN_SPEED_MIN", settings.gen_speed_min),
                        ("GEN_SPEED_RATED", settings.gen_speed_rated),
                        ("RATED_TORQUE", settings.rated_torque),
                        ("FINE_PITCH", settings.fine_pitch), ("TUNE_FL_KP", tuned.fl_kp)):
        const(name, float(value))
    lines += [f"#define N_PS {len(settings.ps_wind)}",
              f"#define N_TSR {tables.tsr.size}", f"#define N_PITCH {tables.pitch.size}",
              f"#define N_SCHEDULE {len(tuned.angles)}",
              f"#define N_EMPTY_ARRAYS {max(len(empty), 1)}",
              f"#define ROSCO_FOLDER {_c_string(ROSCO_FOLDER)}",
              f"#define ROSCO_LINUX_LIBRARY {_c_string(LINUX_LIBRARY)}",
              f"#define ROSCO_WINDOWS_LIBRARY {_c_string(WINDOWS_LIBRARY)}",
              f"#define DISCON_NAME {_c_string(rotor.DISCON_NAME)}",
              f"#define PERF_NAME {_c_string(rotor.PERF_NAME)}",
              "static const char *const EMPTY_ARRAYS[N_EMPTY_ARRAYS] = {"
              + (", ".join(_c_string(a) for a in empty) or '"\\001"') + "};"]

    def arr(ctype, name, values, size):
        lines.append(f"static const {ctype} {name}[{size}] = {{{', '.join(values)}}};")

    arr("double", "PS_WIND", [_c_double(x) for x in settings.ps_wind], "N_PS")
    arr("double", "PS_PITCH", [_c_double(x) for x in settings.ps_pitch], "N_PS")
    arr("double", "PERF_TSR", [_c_double(x) for x in tables.tsr], "N_TSR")
    arr("double", "PERF_PITCH", [_c_double(x) for x in tables.pitch], "N_PITCH")
    arr("double", "TUNE_ANGLES", [_c_double(x) for x in tuned.angles], "N_SCHEDULE")
    arr("double", "TUNE_A", [_c_double(x) for x in tuned.a], "N_SCHEDULE")
    arr("double", "TUNE_B", [_c_double(x) for x in tuned.b], "N_SCHEDULE")
    rows = ["{" + ", ".join("{" + _c_list(cell) + "}" for cell in row) + "}"
            for row in tables.table.tolist()]
    lines.append("static const double PERF_TABLE[N_TSR][N_PITCH][3] = {\n    "
                 + ",\n    ".join(rows) + "};")
    lines += table_header(table)
    return "\n".join(included_by_every_module(lines)) + "\n"


def model_description(guid: str, fmi: int = 2) -> bytes:
    """The native Rotor5MW FMU's ``modelDescription.xml`` (FMI 2.0 or 3.0): no FMU states
    (ROSCO's are out of reach), one hour at ROSCO's sample time."""
    desc = ("NREL 5 MW quasi-steady rotor (ROSCO Cp/Ct/Cq), rigid drivetrain, ROSCO "
            f"{rotor.ROSCO_VERSION} controller (native C); floatdamp {floatdamp.__version__}")
    return table_model_description(NAME, rotor.ROTOR_VARIABLES, guid, fmi, description=desc,
                                   tool="floatdamp.harness.fmus.native_rotor", sources=c_files(fmi),
                                   can_state=False, step_size="0.0125")


def build_native_rotor_fmu(out_dir, fmi: int = 2) -> Path:
    """``out_dir/Rotor5MW.fmu``, native, ROSCO bundled (a copy from :mod:`floatdamp.harness.fmus.fmu_cache`
    when nothing it is built from changed)."""
    from floatdamp.harness.fmus.fmu_cache import cached_build, compiler_key

    files = rotor.installed_rosco_files()
    text = "".join((NATIVE_DIR / f).read_text() for f in c_files(fmi))
    h = hashlib.sha256((text + Path(__file__).read_text()).encode())
    for p in (rotor.__file__, tuning.__file__, files.library, files.discon, files.performance,
              *files.runtime, *([files.windows_library] if files.windows_library else [])):
        h.update(Path(p).read_bytes())
    key = ["native-rotor", str(fmi), h.hexdigest()[:16], *compiler_key(CFLAGS + LDLIBS),
           *win64.compiler_key()]
    return cached_build(NAME, key, out_dir, lambda folder: _build(folder, fmi, text, files))


def _build(out_dir, fmi: int, text: str, files: rotor.RoscoFiles) -> Path:
    guid = "{" + str(uuid.UUID(hashlib.md5((model_header("", files) + text).encode())
                               .hexdigest())) + "}"
    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="floatdamp_rotor_") as tmp:
        root = Path(tmp)
        sources, binaries = root / "sources", root / "binaries" / BINARY_FOLDER[fmi]
        rosco = root / "resources" / ROSCO_FOLDER
        sources.mkdir()
        binaries.mkdir(parents=True)
        (rosco / "runtime").mkdir(parents=True)
        for f in c_files(fmi):
            shutil.copy(NATIVE_DIR / f, sources / f)
        (sources / "rotor_model.h").write_text(model_header(guid, files))
        for h in FMI_HEADERS[fmi]:
            shutil.copy(fmi_headers_dir() / h, sources / h)
        shutil.copyfile(files.library, rosco / LINUX_LIBRARY)
        for lib in files.runtime:
            shutil.copyfile(lib, rosco / "runtime" / Path(lib).name)
        shutil.copyfile(files.discon, rosco / rotor.DISCON_NAME)
        shutil.copyfile(files.performance, rosco / rotor.PERF_NAME)
        windows = files.windows_library is not None
        if windows:  # ROSCO for Windows, its Fortran runtime inside (rosco_controller.c loads it)
            shutil.copyfile(files.windows_library, rosco / WINDOWS_LIBRARY)
        (root / "modelDescription.xml").write_bytes(model_description(guid, fmi))
        return compile_and_pack(root, NAME, c_files(fmi), fmi, out_dir, windows=windows)
