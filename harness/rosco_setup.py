"""``floatdamp install-rosco``: unpack ROSCO's compiled controller and its NREL 5 MW inputs.

The turbine FMU (Rotor5MW) needs only three things of the ``rosco`` wheel: ``libdiscon.so``
(with the runtime libraries auditwheel bundled beside it) and the NREL 5 MW ``DISCON.IN`` and
Cp/Ct/Cq performance file. Installing the wheel as a package would make pip resolve its design
toolchain (WISDEM, OpenMDAO, JupyterLab, ... about 110 packages), and ``--no-deps`` leaves an
installed distribution with missing requirements that every later ``pip install`` reports as an
error. So the wheel is downloaded by pip (hash-checked, from the configured index) and only those
files are unpacked into :func:`floatdamp.aero.rotor.rosco_home`, atomically.
"""
from __future__ import annotations

import base64
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from floatdamp.aero.rotor import (DISCON_NAME, PERF_NAME, ROSCO_CASE, ROSCO_VERSION,
                                  installed_rosco_files, rosco_home)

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


def install(wheel: Path | None = None, quiet: bool = False) -> Path:
    home = rosco_home()
    with tempfile.TemporaryDirectory() as tmp:
        if wheel is None:
            if not quiet:
                print(f"downloading the rosco {ROSCO_VERSION} wheel (no dependencies) ...",
                      file=sys.stderr)
            wheel = download_wheel(Path(tmp))
        unpack_wheel(Path(wheel), home)
    installed_rosco_files()  # every file present, or FileNotFoundError naming it
    return home


def add_parser(subparsers) -> None:
    help_ = (f"unpack ROSCO {ROSCO_VERSION}'s compiled controller and NREL 5 MW inputs (needed by "
             "system, cosim and loadcase); installs no Python package")
    p = subparsers.add_parser("install-rosco", help=help_, description=help_)
    p.add_argument("--wheel", type=Path, default=None,
                   help="a rosco wheel already downloaded (default: pip downloads it)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=cmd_install_rosco)


def cmd_install_rosco(args) -> int:
    if args.wheel is not None and not zipfile.is_zipfile(args.wheel):
        print(f"floatdamp: error: --wheel = '{args.wheel}' is not allowed: expected a rosco "
              "wheel (.whl)", file=sys.stderr)
        return 2
    try:
        home = install(args.wheel, quiet=args.quiet)
    except (RuntimeError, OSError, zipfile.BadZipFile) as exc:
        print(f"floatdamp: error: {exc}", file=sys.stderr)
        return 1
    print(f"ROSCO {ROSCO_VERSION} controller in {home}")
    return 0
