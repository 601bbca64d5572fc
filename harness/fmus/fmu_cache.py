"""Built FMUs kept by the content of what they are built from: an unchanged build is a copy.

Every build (native C platform FMUs, Python platform FMUs, Rotor5MW, Wind, HarmonicForce) is
named by a key of its inputs: the builder's own tag of its sources and data, plus what the
binary depends on beyond them (the interpreter and pythonfmu's version for Python FMUs, which
start that interpreter; gcc's version and flags for compiled code). The first build of a key
is copied into the cache, later ones copy it out, so ``loadcase``, ``dlc`` and ``system`` do
not spend a minute recompiling the same five FMUs per run.

Folder: ``$FLOATDAMP_FMU_CACHE``, else ``$XDG_CACHE_HOME/floatdamp/fmus``, else
``~/.cache/floatdamp/fmus``; ``FLOATDAMP_FMU_CACHE=off`` builds every time, as does a folder
that cannot be written. Entries and outputs are written by rename
(:func:`floatdamp.harness.files.atomic_path`): a killed build leaves no entry, and concurrent builds of
one key both succeed. Delete the folder to clear it.
"""
from __future__ import annotations

import functools
import hashlib
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

from floatdamp.harness import files

ENV = "FLOATDAMP_FMU_CACHE"


def cache_dir() -> Path | None:
    """The cache folder, or None when caching is off."""
    given = os.environ.get(ENV)
    if given is not None:
        return None if given.strip().lower() in ("", "off", "0", "no") else Path(given)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "floatdamp" / "fmus"


@functools.lru_cache(maxsize=1)
def _gcc_version() -> str:
    try:
        return subprocess.run(["gcc", "--version"], capture_output=True, text=True,
                              timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        return "no gcc"


def python_key() -> list[str]:
    """What a pythonfmu FMU's binary depends on beyond its sources."""
    from importlib import metadata

    return [repr(sorted(python_record().items())), sys.version,
            metadata.version("pythonfmu"), _gcc_version()]


def compiler_key(flags=()) -> list[str]:
    """What a compiled binary depends on beyond its sources."""
    return [_gcc_version(), " ".join(flags)]


def cached_build(name: str, key_parts, out_dir, build) -> Path:
    """``out_dir/<name>.fmu``: a copy of the cache entry of ``key_parts`` (strings), made by
    ``build(folder) -> path`` into a private folder when there is none."""
    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    folder = cache_dir()
    if folder is None:
        return Path(build(out_dir))
    key = hashlib.sha256("\0".join([name, *key_parts]).encode()).hexdigest()[:20]
    entry = folder / f"{name}-{key}.fmu"
    if not entry.is_file():
        with tempfile.TemporaryDirectory(prefix="floatdamp_fmu_") as tmp:
            built = Path(build(Path(tmp)))
            try:
                folder.mkdir(parents=True, exist_ok=True)
                with files.atomic_path(entry) as part:
                    shutil.copyfile(built, part)
            except OSError:  # a cache that cannot be written: the build itself
                with files.atomic_path(out_dir / f"{name}.fmu") as part:
                    shutil.copyfile(built, part)
                return out_dir / f"{name}.fmu"
    with files.atomic_path(out_dir / f"{name}.fmu") as part:
        shutil.copyfile(entry, part)
    return out_dir / f"{name}.fmu"


def python_record() -> dict:
    """The building interpreter as the guard records it: its executable (a C host starts
    Python under that name, so Python finds its own prefix, standard library and venv
    without the host's PATH), its standard library and its extension-module folder (both
    checked before Python starts: a Python without them aborts its host)."""
    paths = sysconfig.get_paths()
    dynload = sysconfig.get_config_var("DESTSHARED") or str(Path(paths["platstdlib"]) /
                                                             "lib-dynload")
    return {"executable": sys.executable, "stdlib": paths["stdlib"], "dynload": dynload}
