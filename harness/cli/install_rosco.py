"""``floatdamp install-rosco``: ROSCO's compiled controller and NREL 5 MW inputs, unpacked
from its wheel (and cross-built for Windows where mingw-w64's gfortran is installed)."""
from __future__ import annotations

import tarfile
import zipfile
from pathlib import Path

from floatdamp.harness.fmus.rosco_setup import MINGW_GFORTRAN, ROSCO_VERSION, install

from .options import fail


def add_parser(sub) -> None:
    help_ = (f"unpack ROSCO {ROSCO_VERSION}'s compiled controller and NREL 5 MW inputs (needed by "
             "system, cosim and loadcase); installs no Python package")
    p = sub.add_parser("install-rosco", help=help_, description=help_)
    p.add_argument("--wheel", type=Path, default=None,
                   help="a rosco wheel already downloaded (default: pip downloads it)")
    p.add_argument("--sdist", type=Path, default=None,
                   help="the rosco source distribution (.tar.gz) already downloaded, for the "
                        "Windows build (default: downloaded from the index when "
                        f"{MINGW_GFORTRAN} is installed)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.wheel is not None and not zipfile.is_zipfile(args.wheel):
        return fail(f"--wheel = '{args.wheel}' is not allowed: expected a rosco wheel (.whl)")
    if args.sdist is not None and not tarfile.is_tarfile(args.sdist):
        return fail(f"--sdist = '{args.sdist}' is not allowed: expected the rosco source "
                    "distribution (.tar.gz)")
    try:
        home = install(args.wheel, quiet=args.quiet, sdist=args.sdist)
    except (RuntimeError, OSError, zipfile.BadZipFile, tarfile.TarError) as exc:
        return fail(str(exc), 1)
    print(f"ROSCO {ROSCO_VERSION} controller in {home}")
    return 0
