"""``floatdamp install-rosco``: unpack ROSCO's compiled controller and its NREL 5 MW inputs.

The turbine FMU (Rotor5MW) needs only three things of the ``rosco`` wheel: ``libdiscon.so``
(with the runtime libraries auditwheel bundled beside it) and the NREL 5 MW ``DISCON.IN`` and
Cp/Ct/Cq performance file. Installing the wheel as a package would make pip resolve its design
toolchain (WISDEM, OpenMDAO, JupyterLab, ... about 110 packages), and ``--no-deps`` leaves an
installed distribution with missing requirements that every later ``pip install`` reports as an
error. So the wheel is downloaded by pip (hash-checked, from the configured index) and only those
files are unpacked into :func:`floatdamp.aero.rotor.rosco_home`, atomically.

The wheel holds ROSCO for Linux only. Where mingw-w64's Fortran cross compiler is installed
(Debian: ``gfortran-mingw-w64-x86-64``), ``install-rosco`` also builds ROSCO's Windows DLL from
the same release's source distribution (downloaded from the package index, hash-checked): the
controller's Fortran sources compiled with the flags of ROSCO's own CMakeLists for GNU on
Windows (Fortran runtime linked statically), into ``rosco_home()/win64/DISCON.dll``, which the
native Rotor5MW FMU carries for its ``binaries/win64`` build.
"""
from __future__ import annotations

import base64
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
import urllib.request
import zipfile
from pathlib import Path

from floatdamp.aero.rotor import (DISCON_NAME, PERF_NAME, ROSCO_CASE, ROSCO_VERSION,
                                  WINDOWS_LIBRARY, installed_rosco_files, rosco_home)

_CASE = "/".join(ROSCO_CASE)


def _wanted(member: str) -> bool:
    return (member == "rosco/lib/libdiscon.so"
            or (member.startswith("rosco.libs/") and not member.endswith("/"))
            or member in (f"{_CASE}/{DISCON_NAME}", f"{_CASE}/{PERF_NAME}"))


MANIFEST = "floatdamp-rosco.json"   # version, wheel and sha256 of every unpacked file


def wheel_hash(data: bytes) -> str:
    """A file's hash as a wheel's RECORD writes it (PEP 376/427: urlsafe base64, no padding)."""
    return "sha256=" + base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()


def _record(zf: zipfile.ZipFile) -> dict[str, str]:
    name = next((n for n in zf.namelist() if n.endswith(".dist-info/RECORD")), None)
    if name is None:
        raise RuntimeError("the wheel has no RECORD: not a rosco wheel")
    rows = (line.split(",") for line in zf.read(name).decode().splitlines() if line)
    return {r[0]: r[1] for r in rows if len(r) >= 2 and r[1]}


def unpack_wheel(wheel: Path, home: Path) -> list[str]:
    """Unpack the controller's files of ``wheel`` into ``home`` (replaced whole, atomically),
    each checked against the wheel's RECORD hash."""
    home.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{home.name}.", dir=home.parent))
    try:
        with zipfile.ZipFile(wheel) as zf:
            record = _record(zf)
            names = [n for n in zf.namelist() if _wanted(n)]
            if "rosco/lib/libdiscon.so" not in names:
                raise RuntimeError(f"{Path(wheel).name} has no rosco/lib/libdiscon.so")
            for name in names:
                data = zf.read(name)
                if record.get(name) != wheel_hash(data):
                    raise RuntimeError(f"{name} in {Path(wheel).name} does not match its RECORD hash")
                target = staging / name
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(data)
        (staging / "rosco" / "lib" / "libdiscon.so").chmod(0o755)
        (staging / MANIFEST).write_text(json.dumps(
            {"rosco": ROSCO_VERSION, "wheel": Path(wheel).name,
             "files": {n: record[n] for n in names}}, indent=1))
        old = None
        if home.exists():
            old = home.with_name(f".{home.name}.old.{os.getpid()}")
            os.replace(home, old)
        os.replace(staging, home)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return names
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def download_wheel(folder: Path, version: str = ROSCO_VERSION) -> Path:
    """The ``rosco`` wheel of this platform, downloaded by pip without its dependencies."""
    cmd = [sys.executable, "-m", "pip", "download", "--quiet", "--no-deps",
           "--only-binary=:all:", "--dest", str(folder), f"rosco=={version}"]
    run = subprocess.run(cmd, capture_output=True, text=True)
    wheels = sorted(folder.glob("rosco-*.whl"))
    if run.returncode != 0 or not wheels:
        tail = (run.stderr or run.stdout).strip().splitlines()[-1:] or ["no wheel"]
        raise RuntimeError(f"pip could not download rosco=={version}: {tail[0]}")
    return wheels[0]


# --------------------------------------------------------------------------- Windows DLL
MINGW_GFORTRAN = "x86_64-w64-mingw32-gfortran"
#: ROSCO's controller sources (its CMakeLists' list with the GNU Windows system file), in the
#: order gfortran needs: each module before the files that use it
WINDOWS_SOURCES = ("Constants.f90", "ROSCO_Types.f90", "SysFiles/SysGnuWin.f90",
                   "ROSCO_Helpers.f90", "Functions.f90", "Filters.f90", "ExtControl.f90",
                   "ZeroMQInterface.f90", "ReadSetParameters.f90", "ROSCO_IO.f90",
                   "ControllerBlocks.f90", "Controllers.f90", "DISCON.F90")
#: ROSCO's CMakeLists flags for GNU on WIN32 (static runtime), at CMake's -O2
WINDOWS_FFLAGS = ("-O2", "-ffree-line-length-0", "-fdefault-real-8", "-fdefault-double-8",
                  "-cpp", "-shared", "-static-libgcc", "-static-libgfortran", "-static")
_SIMPLE_JSON = "application/vnd.pypi.simple.v1+json"  # PEP 691


def sdist_link(version: str = ROSCO_VERSION) -> tuple[str, str]:
    """(url, sha256) of the ``rosco`` source distribution on the package index
    ($PIP_INDEX_URL, else PyPI), from the index's JSON page (PEP 691)."""
    import re
    from urllib.parse import urljoin

    index = os.environ.get("PIP_INDEX_URL", "https://pypi.org/simple").rstrip("/")
    page_url = f"{index}/rosco/"
    request = urllib.request.Request(page_url, headers={"Accept": f"{_SIMPLE_JSON}, text/html"})
    with urllib.request.urlopen(request, timeout=120) as page:
        kind, body = page.headers.get("Content-Type", ""), page.read()
    name = f"rosco-{version}.tar.gz"
    if "json" in kind:
        for f in json.loads(body).get("files", []):
            if f.get("filename") == name and f.get("hashes", {}).get("sha256"):
                return urljoin(page_url, f["url"]), f["hashes"]["sha256"]
    else:  # the HTML page (PEP 503): the link's #sha256= fragment
        for href in re.findall(r'href="([^"]+)"', body.decode(errors="replace")):
            url, _, fragment = href.partition("#")
            if url.split("/")[-1] == name and fragment.startswith("sha256="):
                return urljoin(page_url, url), fragment[len("sha256="):]
    raise RuntimeError(f"the package index {index} has no {name} with a sha256")


def download_sdist(folder: Path, version: str = ROSCO_VERSION) -> Path:
    """The ``rosco`` source distribution, downloaded and checked against the index's hash."""
    url, sha256 = sdist_link(version)
    out = Path(folder) / f"rosco-{version}.tar.gz"
    with urllib.request.urlopen(url, timeout=600) as src:
        data = src.read()
    if hashlib.sha256(data).hexdigest() != sha256:
        raise RuntimeError(f"{out.name} does not match the index's sha256")
    out.write_bytes(data)
    return out


def build_windows_library(sdist: Path, home: Path) -> Path:
    """Cross-build ROSCO's ``DISCON.dll`` from ``sdist`` into ``home`` (WINDOWS_LIBRARY)."""
    from floatdamp.harness.fmus.win64 import MACHINE_AMD64, pe_exports

    compiler = shutil.which(MINGW_GFORTRAN)
    if compiler is None:
        raise RuntimeError(f"{MINGW_GFORTRAN} not found (Debian: apt-get install "
                           "gfortran-mingw-w64-x86-64)")
    prefix = f"rosco-{ROSCO_VERSION}/rosco/controller/src/"
    with tempfile.TemporaryDirectory() as tmp, tarfile.open(sdist) as tar:
        tmp = Path(tmp)
        for name in WINDOWS_SOURCES:
            try:
                member = tar.extractfile(prefix + name)
            except KeyError:
                member = None
            if member is None:
                raise RuntimeError(f"{Path(sdist).name} has no {prefix + name}")
            target = tmp / "src" / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(member.read())
        dll = tmp / "DISCON.dll"
        cmd = [compiler, *WINDOWS_FFLAGS, "-o", str(dll),
               *[str(tmp / "src" / n) for n in WINDOWS_SOURCES]]
        proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"{MINGW_GFORTRAN} failed for ROSCO:\n{proc.stderr[-3000:]}")
        machine, exports = pe_exports(dll)
        if machine != MACHINE_AMD64 or "DISCON" not in exports:
            raise RuntimeError("the Windows build of ROSCO exports no DISCON")
        target = home / WINDOWS_LIBRARY
        target.parent.mkdir(parents=True, exist_ok=True)
        part = target.with_name(target.name + f".{os.getpid()}.part")
        shutil.copyfile(dll, part)
        os.replace(part, target)
    return target


def install(wheel: Path | None = None, quiet: bool = False, sdist: Path | None = None) -> Path:
    home = rosco_home()
    say = (lambda m: None) if quiet else (lambda m: print(m, file=sys.stderr))
    with tempfile.TemporaryDirectory() as tmp:
        if wheel is None:
            say(f"downloading the rosco {ROSCO_VERSION} wheel (no dependencies) ...")
            wheel = download_wheel(Path(tmp))
        unpack_wheel(Path(wheel), home)
        if shutil.which(MINGW_GFORTRAN) is None:
            say(f"no {MINGW_GFORTRAN}: ROSCO is not built for Windows (the native Rotor5MW "
                "FMU then carries no binaries/win64)")
        elif sdist is not None:  # asked for: its failure is the command's
            say(f"built {build_windows_library(Path(sdist), home)}")
        else:
            try:  # optional: Linux needs none of it
                say(f"downloading the rosco {ROSCO_VERSION} sources for the Windows build ...")
                say(f"built {build_windows_library(download_sdist(Path(tmp)), home)}")
            except (RuntimeError, OSError, ValueError, tarfile.TarError) as exc:
                print(f"floatdamp: warning: ROSCO is not built for Windows ({exc}); the native "
                      "Rotor5MW FMU carries no binaries/win64", file=sys.stderr)
    installed_rosco_files()  # every file present, or FileNotFoundError naming it
    return home

