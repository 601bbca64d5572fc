"""Shared fixtures: reference data (skipped cleanly when absent) and the shipped dataset."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = Path(os.environ.get("FLOATDAMP_REFERENCE",
                                ROOT.parent / "shared" / "reference" / "oc4-wamit"))
#: OC4 displaced volume (HydroDyn PtfmVol0), which WAMIT output does not carry.
OC4_VOLUME = 13917.0


def pytest_configure(config):
    """One FMU cache per test session (floatdamp.harness.fmus.fmu_cache), not the user's: the session
    builds each FMU once, whatever the user's cache holds; CLI subprocesses inherit it."""
    import tempfile

    if "FLOATDAMP_FMU_CACHE" not in os.environ:
        config._fmu_cache = tempfile.TemporaryDirectory(prefix="floatdamp_test_fmus_")
        os.environ["FLOATDAMP_FMU_CACHE"] = config._fmu_cache.name
    if "FLOATDAMP_EOM_CACHE" not in os.environ:  # networks' equations derived in the run
        config._eom_cache = tempfile.TemporaryDirectory(prefix="floatdamp_test_eom_")
        os.environ["FLOATDAMP_EOM_CACHE"] = config._eom_cache.name


def pytest_unconfigure(config):
    for attr, var in (("_fmu_cache", "FLOATDAMP_FMU_CACHE"), ("_eom_cache", "FLOATDAMP_EOM_CACHE")):
        cache = getattr(config, attr, None)
        if cache is not None:
            os.environ.pop(var, None)
            cache.cleanup()


def state_payload(blob: bytes, guid: str) -> bytes:
    """The model's payload of a serialised FMU state (frame.c's frame: tag[16], GUID and
    its NUL, uint64 length, double time, int32 phase, int32 0, payload, uint64 FNV-1a)."""
    return blob[_frame_head(guid):-8]


def reframe_state(blob: bytes, guid: str, payload: bytes) -> bytes:
    """``blob`` with its payload replaced and the frame's length and checksum made valid: the
    bytes then reach the model's own validation."""
    import struct

    head = bytearray(blob[:_frame_head(guid)])
    head[16 + len(guid) + 1:16 + len(guid) + 9] = struct.pack("<Q", len(payload))
    framed = bytes(head) + payload
    h = 1469598103934665603
    for b in framed:
        h = ((h ^ b) * 1099511628211) % 2 ** 64
    return framed + struct.pack("<Q", h)


def _frame_head(guid: str) -> int:
    return 16 + len(guid) + 1 + 24


def need_rosco() -> None:
    """Skip the calling test module without ROSCO's files (the message names
    ``floatdamp install-rosco``)."""
    from floatdamp.aero.rotor import installed_rosco_files

    try:
        installed_rosco_files()
    except FileNotFoundError as exc:
        pytest.skip(str(exc), allow_module_level=True)


def wamit_prefix():
    prefix = REFERENCE / "marin_semi"
    if not prefix.with_suffix(".1").exists():
        pytest.skip(f"OC4 WAMIT reference not found under {REFERENCE}")
    return prefix


@pytest.fixture(scope="session")
def wamit_ds():
    from floatdamp.hydrodynamics.wamit import read_wamit

    return read_wamit(wamit_prefix(), water_depth=200.0, displaced_volume=OC4_VOLUME)


@pytest.fixture(scope="session")
def shipped_ds():
    from floatdamp.hydrodynamics.hydro import load_dataset

    return load_dataset()


@pytest.fixture(scope="session", params=["wamit", "capytaine"])
def any_ds(request):
    return request.getfixturevalue("wamit_ds" if request.param == "wamit" else "shipped_ds")


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """The three platform FMUs and the load source, built once per test session."""
    from floatdamp.harness.fmus.build import build_all, build_force_source

    out = tmp_path_factory.mktemp("fmus")
    build_all(out, progress=None)
    build_force_source(out)
    return out


FMU_NAMES = {"baseline": "SemisubBaseline", "tmd": "SemisubTMD", "tid": "SemisubTID"}


@pytest.fixture(scope="session")
def native_dir(tmp_path_factory):
    """The three native C FMUs, built (gcc -Wall -Wextra -Werror) once per session."""
    import shutil

    if shutil.which("gcc") is None:
        pytest.skip("gcc not available")
    from floatdamp.harness.fmus.native import build_native_all

    out = tmp_path_factory.mktemp("native")
    build_native_all(out, progress=None)
    return out
