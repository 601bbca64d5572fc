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
    builds each FMU once, whatever the user's cache holds; CLI subprocesses inherit it. A suite
    started in the background (shells start ``&`` jobs with SIGINT ignored, and children
    inherit that) gets Python's Ctrl-C back, so the tests that interrupt a command test it."""
    import signal
    import tempfile

    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)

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


def initialised(runner, values):
    """``runner.slave`` (an ``FMURunner``'s or a :class:`ReferenceRunner`'s) reset and
    initialised at t = 0 with ``values``."""
    s = runner.slave
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    runner.set_values(values)
    s.exitInitializationMode()
    return s


def stepped_outputs(runner, values, n, dt, names):
    """(n, len(names)) outputs after each of n steps of dt from t = 0 (:func:`initialised`),
    reset after."""
    import numpy as np

    s = initialised(runner, values)
    vrs = [runner.vr[o] for o in names]
    out = np.empty((n, len(names)))
    for i in range(n):
        s.doStep(i * dt, dt)
        out[i] = s.getReal(vrs)
    s.reset()
    return out


class ReferenceRunner:
    """The Python reference of the time-domain engine (:class:`python_reference.engine.
    PlatformStepper`) behind the calls the tests make of an ``FMURunner``: ``vr``, ``types``,
    ``messages``, ``set_values``, ``run``, ``close`` and a ``slave`` with fmpy's method names.
    Every FMU, Python and native, steps the compiled engine; this is the independent
    implementation their decays are checked against. A refusal raises FMICallException
    (status fmi2Error) with its message in ``messages``, as fmpy's slave does."""

    def __init__(self, config: str, instance_name: str = "reference"):
        from floatdamp.engine.variables import variables_for

        self.config = config
        self.variables = variables_for(config)
        self.vr = {v.name: i for i, v in enumerate(self.variables)}
        self.types = {v.name: v.type for v in self.variables}
        self.messages: list[str] = []
        self.slave = _ReferenceSlave(self)

    def set_values(self, values: dict) -> None:
        for name, value in values.items():
            self.slave.set(name, value)

    def run(self, parameters: dict, n_steps: int, dt: float, outputs=("heave",)):
        return stepped_outputs(self, parameters, n_steps, dt, outputs)

    def close(self) -> None:
        self.slave.engine.close_mooring()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class _ReferenceSlave:
    def __init__(self, runner):
        self.runner = runner
        self.reset()

    def _check(self, msg, function):
        if msg is not None:
            from fmpy.fmi1 import FMICallException

            self.runner.messages.append(msg)
            raise FMICallException(function=function, status=3)

    def reset(self):
        from python_reference.engine import PlatformStepper

        old = getattr(self, "engine", None)
        if old is not None:
            old.close_mooring()
        self.engine = PlatformStepper(self.runner.config)
        self.start = 0.0

    def setupExperiment(self, tolerance=None, startTime=0.0, stopTime=None):
        self.start = float(startTime)

    def enterInitializationMode(self):
        pass

    def exitInitializationMode(self):
        self._check(self.engine.initialize(self.start), "fmi2ExitInitializationMode")

    def set(self, name, value):
        self._check(self.engine.set(name, value), "fmi2Set")

    def _set_all(self, vrs, values):
        names = [v.name for v in self.runner.variables]
        for vr, value in zip(vrs, values):
            self.set(names[vr], value)

    setReal = setInteger = setBoolean = _set_all

    def doStep(self, currentCommunicationPoint, communicationStepSize,
               noSetFMUStatePriorToCurrentPoint=True):
        self._check(self.engine.step(currentCommunicationPoint, communicationStepSize),
                    "fmi2DoStep")

    def getReal(self, vrs):
        e, names = self.engine, [v.name for v in self.runner.variables]
        out = []
        for vr in vrs:
            name = names[vr]
            if name in e.output_names:
                out.append(float(e.outputs[e.output_names.index(name)]))
            else:
                out.append(float(e.values[name]))
        return out
