"""What the FMU builds are made from, and the tags that name it: the physics core's sources,
the FMU template, the C sources of fmu_src/native (the engine every platform FMU steps
through, the frame and the Python FMUs' guard), the hydro data, and fmpy's FMI headers."""
from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

import floatdamp
from floatdamp.engine.kernels import NATIVE_DIR
from floatdamp.hydrodynamics.hydro import as_table
from floatdamp.mechanics.networks import CONFIGS

CORE_DIR = Path(floatdamp.__file__).resolve().parent
TEMPLATE = CORE_DIR.parent / "semisub_fmu.py"
#: the guard's sources: the FMI 2.0 frame every floatdamp FMU shares, and the guard's model
GUARD_SOURCES = tuple(NATIVE_DIR / f
                      for f in ("frame.c", "frame.h", "fmi2_frame.c", "pythonfmu_guard.c"))


def _template_path() -> Path:
    if not TEMPLATE.exists():
        raise RuntimeError(f"FMU source {TEMPLATE} not found: build FMUs from a source "
                           "checkout installed with `pip install -e .`")
    return TEMPLATE


def core_tag(hydro=None) -> str:
    """Hash of the core sources, the FMU template, the C sources (the engine the Python
    FMUs carry, the frame, the guard) and the hydro data (8 hex digits)."""
    h = hashlib.sha256()
    for path in sorted(CORE_DIR.rglob("*.py")):
        if "__pycache__" not in path.parts:
            h.update(path.relative_to(CORE_DIR).as_posix().encode())
            h.update(path.read_bytes())
    h.update(_template_path().read_bytes())
    for path in sorted(NATIVE_DIR.glob("*.[ch]")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    table = as_table(hydro)
    for arr in (table.omega, table.A, table.B, table.K):
        h.update(arr.tobytes())
    # the parts a model may use beyond A, B, K: a build from older data is stale
    for arr in (table.A_inf, table.X):
        h.update(b"-" if arr is None else np.ascontiguousarray(arr).tobytes())
    if table.radiation is not None:
        for arr in table.radiation.to_arrays().values():
            h.update(np.ascontiguousarray(arr).tobytes())
    return h.hexdigest()[:8]


def _guard_sources_bytes() -> bytes:
    return b"".join(path.read_bytes() for path in GUARD_SOURCES)


def fmi_headers_dir() -> Path:
    """fmpy's copy of the FMI 2.0 headers, which the guard and the native FMUs compile with."""
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def build_each(builder, out_dir, configs=CONFIGS, hydro=None, progress=print) -> list[Path]:
    """Run ``builder(config, out_dir, hydro)`` for every configuration, reporting each FMU."""
    paths = []
    for config in configs:
        path = builder(config, out_dir, hydro)
        if progress:
            progress(f"built {path}")
        paths.append(path)
    return paths
