"""Build the native Wind FMU: ``fmu_src/native/wind_model.c`` behind the shared frame, with its
variable table generated from :data:`floatdamp.aero.wind.WIND_VARIABLES` (one table for the
Python and the native Wind FMU), compiled with gcc (and mingw-w64 for ``binaries/win64``
where installed, :mod:`floatdamp.harness.fmus.win64`).

The native FMU draws the same record as the Python one (PyConTurb's one-point Kaimal
turbulence, numpy's legacy generator, an inverse real DFT: see ``wind_model.c``), so one
needs no Python in the host. It also saves and restores FMU states (the Python one cannot).
"""
from __future__ import annotations

import hashlib
import shutil
import tempfile
import uuid
from pathlib import Path

import floatdamp
from floatdamp.aero import wind
from floatdamp.harness.fmus import win64
from floatdamp.harness.fmus.build import fmi_headers_dir
from floatdamp.harness.fmus.native import (BINARY_FOLDER, CFLAGS, FMI_HEADERS, FMI_LAYERS,
                                           KERNEL_FILES, LDLIBS, NATIVE_DIR, _c_double,
                                           compile_and_pack, header_prologue, table_header,
                                           table_model_description)

NAME = "Wind"


def c_files(fmi: int = 2) -> tuple[str, ...]:
    """The files of the native Wind FMU copied into ``sources/`` (C files compiled)."""
    return ("frame.c", "frame.h", FMI_LAYERS[fmi], *KERNEL_FILES, "values.c", "values.h",
            "wind_model.c")


def model_header(guid: str) -> str:
    """The generated ``wind_model.h``: the variable table and the record's constants."""
    table = wind.WIND_VARIABLES
    lines = [*header_prologue(NAME, guid, len(table), "harness/fmus/native_wind.py"),
             f"#define WIND_HUB_HEIGHT {_c_double(wind.HUB_HEIGHT)}",
             f"#define WIND_MAX_STEP {_c_double(wind.MAX_STEP)}",
             f"#define WIND_MAX_SAMPLES {_c_double(wind.MAX_SAMPLES)}", *table_header(table)]
    return "\n".join(lines) + "\n"


def model_description(guid: str, fmi: int = 2) -> bytes:
    """The native Wind FMU's ``modelDescription.xml`` (FMI 2.0 or 3.0)."""
    desc = ("hub-height wind: steady or IEC 61400-1 Kaimal turbulence (PyConTurb's record, "
            f"native C); floatdamp {floatdamp.__version__}")
    return table_model_description(NAME, wind.WIND_VARIABLES, guid, fmi, description=desc,
                                   tool="floatdamp.harness.fmus.native_wind", sources=c_files(fmi),
                                   can_state=True, step_size="0.025")


def build_native_wind_fmu(out_dir, fmi: int = 2) -> Path:
    """``out_dir/Wind.fmu``, native (a copy from :mod:`floatdamp.harness.fmus.fmu_cache` when nothing it is
    built from changed)."""
    from floatdamp.harness.fmus.fmu_cache import cached_build, compiler_key

    text = "".join((NATIVE_DIR / f).read_text() for f in c_files(fmi))
    key = ["native-wind", str(fmi), hashlib.sha256((text + Path(__file__).read_text()
                                               + Path(wind.__file__).read_text()).encode())
           .hexdigest()[:16], *compiler_key(CFLAGS + LDLIBS), *win64.compiler_key()]
    return cached_build(NAME, key, out_dir, lambda folder: _build(folder, fmi, text))


def _build(out_dir, fmi: int, text: str) -> Path:
    guid = "{" + str(uuid.UUID(hashlib.md5((model_header("") + text).encode()).hexdigest())) \
        + "}"
    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="floatdamp_wind_") as tmp:
        root = Path(tmp)
        sources, binaries = root / "sources", root / "binaries" / BINARY_FOLDER[fmi]
        sources.mkdir()
        binaries.mkdir(parents=True)
        for f in c_files(fmi):
            shutil.copy(NATIVE_DIR / f, sources / f)
        (sources / "wind_model.h").write_text(model_header(guid))
        for h in FMI_HEADERS[fmi]:
            shutil.copy(fmi_headers_dir() / h, sources / h)
        (root / "modelDescription.xml").write_bytes(model_description(guid, fmi))
        return compile_and_pack(root, NAME, c_files(fmi), fmi, out_dir)
