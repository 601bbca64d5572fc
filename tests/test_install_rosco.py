"""ROSCO's controller comes from its wheel without installing the ``rosco`` distribution
(issue 19 item 15): the unpacked files are the wheel's (RECORD hashes), they load, the
commands find them, a missing controller names the command that adds it, and pip sees no
distribution with missing requirements."""
import ctypes
import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from floatdamp.aero import rotor
from floatdamp.harness.fmus import rosco_setup


def _wheel(tmp_path: Path) -> Path:
    """The real rosco wheel, through pip (its cache, else the package index)."""
    try:
        return rosco_setup.download_wheel(tmp_path)
    except RuntimeError as exc:  # no index reachable: nothing here can be checked
        pytest.skip(str(exc))


def test_unpacked_files_are_the_wheels_and_the_controller_loads(tmp_path, monkeypatch):
    wheel = _wheel(tmp_path / "dl")
    home = tmp_path / "home"
    monkeypatch.setenv("FLOATDAMP_ROSCO_HOME", str(home))
    names = rosco_setup.unpack_wheel(wheel, home)
    files = rotor.installed_rosco_files()
    assert files.library == home / "rosco" / "lib" / "libdiscon.so"
    manifest = json.loads((home / rosco_setup.MANIFEST).read_text())
    assert manifest["rosco"] == rotor.ROSCO_VERSION
    assert sorted(manifest["files"]) == sorted(names)
    for name, digest in manifest["files"].items():
        assert rosco_setup.wheel_hash((home / name).read_bytes()) == digest, name
    assert len(files.runtime) >= 1  # libgfortran and friends, found by the library's rpath
    lib = ctypes.CDLL(str(files.library))
    assert hasattr(lib, "DISCON")
    # only the controller's files: no Python package that pip would count as installed
    assert not (home / "rosco" / "__init__.py").exists()
    assert not list(home.glob("*.dist-info"))


def test_a_tampered_wheel_is_refused_and_leaves_the_old_install(tmp_path, monkeypatch):
    wheel = _wheel(tmp_path / "dl")
    home = tmp_path / "home"
    rosco_setup.unpack_wheel(wheel, home)
    before = (home / "rosco" / "lib" / "libdiscon.so").read_bytes()
    bad = tmp_path / "bad.whl"
    with zipfile.ZipFile(wheel) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename.endswith("NREL-5MW/DISCON.IN"):
                data = data.replace(b"PC_GS_KP", b"PC_GS_KX", 1)
            dst.writestr(item, data)
    with pytest.raises(RuntimeError, match="DISCON.IN .* RECORD hash"):
        rosco_setup.unpack_wheel(bad, home)
    assert (home / "rosco" / "lib" / "libdiscon.so").read_bytes() == before
    assert [p.name for p in home.parent.iterdir() if p.name.startswith(".")] == []


def test_missing_controller_names_the_command(tmp_path, monkeypatch):
    """Without the unpacked controller and without an installed rosco package the error
    names the command, also when a bare ``rosco`` folder (a ROSCO source checkout, say) is
    importable as a namespace package: it has no controller to use."""
    import importlib
    import importlib.util

    spec = importlib.util.find_spec("rosco")
    if spec is not None and spec.origin is not None:
        pytest.skip(f"a rosco package is installed here ({spec.origin}); it would be used")
    monkeypatch.setenv("FLOATDAMP_ROSCO_HOME", str(tmp_path / "absent"))
    with pytest.raises(FileNotFoundError, match="floatdamp install-rosco"):
        rotor.installed_rosco_files()
    (tmp_path / "checkout" / "rosco" / "controller").mkdir(parents=True)
    monkeypatch.syspath_prepend(str(tmp_path / "checkout"))
    importlib.invalidate_caches()
    assert importlib.util.find_spec("rosco").origin is None  # the namespace package
    with pytest.raises(FileNotFoundError, match="floatdamp install-rosco"):
        rotor.installed_rosco_files()


def test_cli_refuses_a_file_that_is_not_a_wheel(tmp_path):
    env = dict(os.environ, FLOATDAMP_ROSCO_HOME=str(tmp_path / "home"))
    run = subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", "install-rosco", "--wheel",
                          __file__], capture_output=True, text=True, env=env)
    assert run.returncode == 2
    assert run.stderr.strip().splitlines() == [
        f"floatdamp: error: --wheel = '{__file__}' is not allowed: expected a rosco wheel (.whl)"]
    assert not (tmp_path / "home").exists()


def test_cli_refuses_a_file_that_is_not_an_sdist(tmp_path):
    env = dict(os.environ, FLOATDAMP_ROSCO_HOME=str(tmp_path / "home"))
    run = subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", "install-rosco", "--sdist",
                          __file__], capture_output=True, text=True, env=env)
    assert run.returncode == 2
    assert run.stderr.strip().splitlines() == [
        f"floatdamp: error: --sdist = '{__file__}' is not allowed: expected the rosco source "
        "distribution (.tar.gz)"]
    assert not (tmp_path / "home").exists()


def test_a_sources_archive_without_rosco_is_refused(tmp_path):
    """build_windows_library names the missing controller source and leaves no DLL."""
    import tarfile

    if shutil.which(rosco_setup.MINGW_GFORTRAN) is None:
        pytest.skip(f"{rosco_setup.MINGW_GFORTRAN} not installed")
    (tmp_path / "x.txt").write_text("not ROSCO")
    bad = tmp_path / "rosco-2.10.6.tar.gz"
    with tarfile.open(bad, "w:gz") as tar:
        tar.add(tmp_path / "x.txt", arcname="rosco-2.10.6/x.txt")
    with pytest.raises(RuntimeError, match="has no rosco-2.10.6/rosco/controller/src/Constants"):
        rosco_setup.build_windows_library(bad, tmp_path / "home")
    assert not (tmp_path / "home").exists()


def test_an_index_without_the_sources_leaves_a_working_linux_install(tmp_path):
    """The Windows build is optional: with mingw's gfortran installed but the sources not
    downloadable, install-rosco warns, exits 0 and the Linux controller is in place."""
    if shutil.which(rosco_setup.MINGW_GFORTRAN) is None:
        pytest.skip(f"{rosco_setup.MINGW_GFORTRAN} not installed")
    wheel = _wheel(tmp_path / "dl")
    env = dict(os.environ, FLOATDAMP_ROSCO_HOME=str(tmp_path / "home"),
               PIP_INDEX_URL="http://127.0.0.1:9/simple")  # nothing listens on port 9
    run = subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", "install-rosco", "--wheel",
                          str(wheel)], capture_output=True, text=True, env=env, timeout=300)
    assert run.returncode == 0, run.stderr
    assert "warning: ROSCO is not built for Windows" in run.stderr
    assert (tmp_path / "home" / "rosco" / "lib" / "libdiscon.so").is_file()
    assert not (tmp_path / "home" / "win64").exists()


def test_pip_reports_no_broken_requirement_of_rosco():
    run = subprocess.run([sys.executable, "-m", "pip", "check"], capture_output=True, text=True)
    assert "rosco" not in (run.stdout + run.stderr).lower()
