"""The floating turbine as an SSP 1.0 system: the archive checks against the SSP schemas,
libcosim runs it exactly as an fmpy master loop of the same FMUs does, and the coupled
system is physical (thrust pushes the platform downwind; its moment about the CG is the
lever arm times the thrust).

Every libcosim or fmpy run is a separate process (``python -m floatdamp.harness.cli``): Python
FMUs share the host's interpreter, and a crash in one run must not take the test run down.
"""
import json
import shutil
import math
import os
import subprocess
import sys
import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pytest

from conftest import FMU_NAMES
from floatdamp.dynamics.model import SemisubModel
from floatdamp.platform import OC4
from floatdamp.harness.system import ssp
from floatdamp.harness.system.cosim import read_csv

pytest.importorskip("lxml")

STEP = 0.025


@pytest.fixture(scope="session")
def turbine_fmus(tmp_path_factory):
    """Wind.fmu and Rotor5MW.fmu, built once per session."""
    from floatdamp.aero.rotor import installed_rosco_files

    try:
        installed_rosco_files()
    except FileNotFoundError as exc:  # names `floatdamp install-rosco`
        pytest.skip(str(exc))
    from floatdamp.harness.fmus.turbine_build import build_rotor_fmu, build_wind_fmu

    out = tmp_path_factory.mktemp("turbine")
    return {ssp.WIND: build_wind_fmu(out), ssp.ROTOR: build_rotor_fmu(out)}


def _fmus(turbine_fmus, fmu_dir, config):
    return {**turbine_fmus, ssp.PLATFORM: fmu_dir / f"{FMU_NAMES[config]}.fmu"}


def _cli(*args, timeout=600, cwd=None):
    return subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, cwd=cwd)


def _cosim(system, stop, transient, engine="libcosim", csv=None):
    args = ["cosim", "--system", system, "--stop-time", stop, "--step", STEP,
            "--transient", transient, "--engine", engine, "--json"]
    if csv is not None:
        args += ["--csv", csv]
    proc = _cli(*args)
    assert proc.returncode == 0, f"{engine} run failed ({proc.returncode}): {proc.stderr[-2000:]}"
    return json.loads(proc.stdout)


# ------------------------------------------------------------------ the archive
def test_archive_validates_against_the_ssp_1_0_schema(tmp_path, turbine_fmus, fmu_dir):
    spec = ssp.SystemSpec("tid", mass_ratio=0.03, k=2.5e4, c=1.9e4, b=1.5e5, kd=9e4,
                          wind=10.0, ti=0.1, wind_seed=7)
    files = ssp.write_system(spec, tmp_path / "a" / "FloatingTurbine_tid.ssp",
                             fmus=_fmus(turbine_fmus, fmu_dir, "tid"))
    assert ssp.check_ssp(files.ssp) == []
    parts = ssp.read_ssp(files.ssp)
    assert ssp.schema_errors(parts["ssd"], "SystemStructureDescription.xsd") == []
    # one parameter set per component, bound to it alone, naming only its own variables
    assert {c: sets for c, (_, sets) in parts["components"].items()} == {
        c: [ssp.SSV_FILES[c]] for c in ssp.COMPONENTS}
    for comp, (src, (set_file,)) in parts["components"].items():
        xml = parts["ssv"][set_file]
        assert ssp.schema_errors(xml, "SystemStructureParameterValues.xsd") == []
        with zipfile.ZipFile(files.ssp) as z:
            (tmp_path / f"{comp}.fmu").write_bytes(z.read(src))
        own = ssp.fmu_variables(tmp_path / f"{comp}.fmu")
        assert set(ssp.ssv_parameters(xml)) <= set(own), comp
    exp = ET.fromstring(parts["ssd"]).find(f"{{{ssp.NS['ssd']}}}DefaultExperiment")
    assert (exp.get("startTime"), float(exp.get("stopTime"))) == ("0.0", ssp.DEFAULT_STOP_TIME)
    # the three components, their FMUs inside resources/, the three connections
    assert {c: s for c, (s, _) in parts["components"].items()} == {
        "Wind": "resources/Wind.fmu", "Rotor5MW": "resources/Rotor5MW.fmu",
        "Platform": "resources/SemisubTID.fmu"}
    assert sorted(parts["connections"]) == sorted(ssp.CONNECTIONS)
    values = {n: p for sets in ssp.archive_parameters(files.ssp).values()
              for n, p in sets.items()}
    assert {n: float(values[n][1]) for n in ("mass_ratio", "k", "c", "b", "kd",
                                             "mean_wind_speed", "turbulence_intensity")} == {
        "mass_ratio": 0.03, "k": 2.5e4, "c": 1.9e4, "b": 1.5e5, "kd": 9e4,
        "mean_wind_speed": 10.0, "turbulence_intensity": 0.1}
    assert values["wind_seed"] == ("Integer", "7", None)
    assert values["mooring_model"] == ("Integer", "1", None)  # paper model: linear mooring
    # the OSP structure sits in the system's folder beside the archive, with its FMUs
    assert files.osp == files.fmu_dir / "OspSystemStructure.xml"  # the system's own folder
    for name in ("Wind.fmu", "Rotor5MW.fmu", "SemisubTID.fmu"):
        assert (files.fmu_dir / name).is_file()
        assert f'source="{name}"' in files.osp.read_text()
    # the same system gives the same bytes
    again = ssp.write_system(spec, tmp_path / "b" / "FloatingTurbine_tid.ssp",
                             fmus=_fmus(turbine_fmus, fmu_dir, "tid"))
    assert again.ssp.read_bytes() == files.ssp.read_bytes()


def test_the_check_finds_schema_and_consistency_errors(tmp_path, turbine_fmus, fmu_dir):
    files = ssp.write_system(ssp.SystemSpec("tmd"), tmp_path / "FloatingTurbine_tmd.ssp",
                             fmus=_fmus(turbine_fmus, fmu_dir, "tmd"))

    def broken(old: bytes, new: bytes):
        path = tmp_path / f"broken_{len(list(tmp_path.glob('broken_*')))}.ssp"
        with zipfile.ZipFile(files.ssp) as src, zipfile.ZipFile(path, "w") as dst:
            for item in src.infolist():
                data = src.read(item.filename)
                if item.filename == ssp.SSD_FILE:
                    assert old in data
                    data = data.replace(old, new, 1)
                dst.writestr(item, data)
        return ssp.check_ssp(path)

    errors = broken(b'kind="output"', b'kind="sideways"')   # not an SSP connector kind
    assert any("SystemStructureDescription.xsd" in e and "kind" in e for e in errors)
    errors = broken(b'endConnector="F_hub"', b'endConnector="F_sway"')  # no such connector
    assert any("Rotor5MW.thrust -> Platform.F_sway" in e for e in errors)
    errors = broken(b'name="F_hub" kind="input"', b'name="F_hub" kind="output"')
    assert any("Platform.F_hub" in e and "causality" in e for e in errors)


def test_oc4_model_sets_the_platform_options(tmp_path, turbine_fmus, fmu_dir):
    files = ssp.write_system(ssp.SystemSpec("tmd", model="oc4"),
                             tmp_path / "FloatingTurbine_tmd.ssp",
                             fmus=_fmus(turbine_fmus, fmu_dir, "tmd"))
    values = ssp.archive_parameters(files.ssp)[ssp.PLATFORM]
    assert {n: values[n][:2] for n in ("radiation_model", "viscous_drag", "mooring_model",
                                        "ballast_compensation")} == {
        "radiation_model": ("Integer", "1"), "viscous_drag": ("Boolean", "true"),
        "mooring_model": ("Integer", "2"), "ballast_compensation": ("Boolean", "true")}


# ------------------------------------------------------------------ engines agree
def test_libcosim_run_of_the_ssp_equals_the_fmpy_master_loop(tmp_path, turbine_fmus, fmu_dir):
    spec = ssp.SystemSpec("tmd", mass_ratio=0.03, k=3.0e4, c=2.5e4, wind=9.0)
    files = ssp.write_system(spec, tmp_path / "FloatingTurbine_tmd.ssp",
                             fmus=_fmus(turbine_fmus, fmu_dir, "tmd"))
    runs = {}
    for engine, system in (("libcosim", files.ssp), ("fmpy", files.ssp),
                           ("libcosim-osp", files.osp)):
        csv = tmp_path / f"{engine}.csv"
        res = _cosim(system, 30, 10, engine.split("-")[0], csv)
        runs[engine] = (res, *read_csv(csv))
    ref, t_ref, y_ref = runs["fmpy"]
    assert len(t_ref) == 1200 and t_ref[-1] == pytest.approx(30.0)
    assert np.ptp(y_ref["pitch"]) > 0.5 and np.mean(y_ref["thrust"]) > 3e5  # really coupled
    for engine in ("libcosim", "libcosim-osp"):
        res, t, y = runs[engine]
        np.testing.assert_array_equal(t, t_ref)
        for name in y_ref:
            scale = np.max(np.abs(y_ref[name])) or 1.0
            np.testing.assert_allclose(y[name], y_ref[name], rtol=0, atol=1e-9 * scale,
                                       err_msg=f"{engine}: {name}")
        for name, stats in ref["statistics"].items():
            for key, value in stats.items():
                assert res["statistics"][name][key] == pytest.approx(
                    value, rel=1e-9, abs=1e-9 * (abs(stats["max"]) + abs(stats["min"]))), \
                    (engine, name, key)


def test_native_platform_system_equals_the_python_one(tmp_path, turbine_fmus, fmu_dir):
    import shutil

    if shutil.which("gcc") is None:
        pytest.skip("gcc not available")
    from floatdamp.harness.fmus.native import build_native_fmu

    native = build_native_fmu("baseline", tmp_path / "native")
    names = ssp.fmu_variables(native)
    if "F_hub" not in names or "hub_velocity" not in names:
        pytest.skip("the native platform FMU has no F_hub/hub_velocity yet")
    stats = {}
    for kind, platform in (("python", fmu_dir / "SemisubBaseline.fmu"), ("native", native)):
        files = ssp.write_system(ssp.SystemSpec("baseline", native=kind == "native"),
                                 tmp_path / kind / "FloatingTurbine_baseline.ssp",
                                 fmus={**turbine_fmus, ssp.PLATFORM: platform})
        stats[kind] = _cosim(files.ssp, 20, 5)["statistics"]
    for name, s in stats["python"].items():
        for key, value in s.items():
            assert stats["native"][name][key] == pytest.approx(value, rel=1e-9, abs=1e-12), \
                (name, key)


def test_the_all_native_system_needs_no_python_and_equals_the_python_turbine(tmp_path,
                                                                            turbine_fmus):
    """`system --native`: Wind, Rotor5MW and the platform all native C (no pythonfmu
    resources, no Python file in any FMU); libcosim and the fmpy loop agree to 1e-9; in the
    steady rated case (11.4 m/s) every statistic equals that of the same system with the
    Python Wind and Rotor5MW to 1e-6 (the rotors give the same numbers: test_native_rotor)."""
    if shutil.which("gcc") is None:
        pytest.skip("gcc not available")
    spec = ssp.SystemSpec("tmd", native=True, wind=11.4)
    files = ssp.write_system(spec, tmp_path / "native" / "FT.ssp")
    assert ssp.check_ssp(files.ssp) == []
    fmus = sorted(files.fmu_dir.glob("*.fmu"))
    assert [f.name for f in fmus] == ["Rotor5MW.fmu", "SemisubTMD.fmu", "Wind.fmu"]
    for fmu in fmus:
        with zipfile.ZipFile(fmu) as z:
            names = z.namelist()
        assert not any("pythonfmu" in n.lower() or n.endswith(".py") for n in names), fmu
        assert any(n.startswith("sources/") and n.endswith("_model.c") for n in names), fmu
    runs = {engine: _cosim(files.ssp, 60, 20, engine)["statistics"]
            for engine in ("libcosim", "fmpy")}
    python = ssp.write_system(spec, tmp_path / "python" / "FT.ssp",
                              fmus={**turbine_fmus, ssp.PLATFORM: fmus[1]})
    runs["python"] = _cosim(python.ssp, 60, 20)["statistics"]
    assert abs(runs["python"]["rotor_speed"]["mean"] - 12.1) < 0.3  # rated, really coupled
    assert runs["python"]["thrust"]["mean"] > 5e5
    for other, tol in (("fmpy", 1e-9), ("python", 1e-6)):
        for name, stats in runs["libcosim"].items():
            scale = abs(stats["max"]) + abs(stats["min"]) or 1.0
            for key, value in stats.items():
                assert abs(runs[other][name][key] - value) <= tol * scale, (other, name, key)


_PINNED_COUNT = """
import ctypes, os, subprocess, sys, tempfile
from pathlib import Path
os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
from floatdamp.harness.system.cosim import _pinned_pool_env
with tempfile.TemporaryDirectory() as tmp:
    env = _pinned_pool_env(dict(os.environ))
    out = subprocess.run([sys.executable, "-c",
                          "import ctypes; print(ctypes.CDLL(None).get_nprocs())"],
                         env=env, capture_output=True, text=True).stdout
print(out.strip(), "LD_PRELOAD" in env)
"""


@pytest.mark.skipif(not hasattr(os, "sched_getaffinity") or (os.cpu_count() or 1) < 2
                    or shutil.which("gcc") is None, reason="needs 2 CPUs, Linux and gcc")
def test_a_pinned_run_gives_libcosim_the_cpus_it_has_and_the_same_numbers(tmp_path):
    """Pinned to one core, the libcosim child sees get_nprocs() = 1 (so libcosim keeps no
    worker thread that only shares the core); unpinned, its environment is unchanged; and a
    pinned run's statistics equal an unpinned run's exactly."""
    from floatdamp.harness.system.cosim import _pinned_pool_env

    proc = subprocess.run([sys.executable, "-c", _PINNED_COUNT], capture_output=True,
                          text=True, timeout=120)
    assert proc.stdout.split() == ["1", "True"], proc.stderr[-2000:]
    if len(os.sched_getaffinity(0)) == os.cpu_count():
        assert _pinned_pool_env({"A": "1"}) == {"A": "1"}
    files = ssp.write_system(ssp.SystemSpec("tmd", native=True, wind=13.0, ti=0.1),
                             tmp_path / "FT.ssp")
    args = [sys.executable, "-m", "floatdamp.harness.cli", "cosim", "--system", str(files.ssp),
            "--stop-time", "10", "--step", str(STEP), "--transient", "2", "--json"]
    one = min(os.sched_getaffinity(0))
    runs = [subprocess.run(args, capture_output=True, text=True, timeout=600, preexec_fn=pin)
            for pin in (None, lambda: os.sched_setaffinity(0, {one}))]
    assert all(r.returncode == 0 for r in runs), [r.stderr[-1000:] for r in runs]
    free, pinned = (json.loads(r.stdout)["statistics"] for r in runs)
    assert pinned == free and free["rotor_speed"]["std"] > 0


# ------------------------------------------------------------------ physics
def _steady_rotor_speed(wind):
    from floatdamp.aero import rotor as aero

    files = aero.installed_rosco_files()
    settings = aero.ControllerSettings.from_discon(aero.DisconFile.read(files.discon))
    r = aero.Rotor(aero.PerformanceTables.read(files.performance))
    return aero.operating_point(r, settings, wind, True)[0] * aero.RPM


def test_steady_wind_pushes_the_platform_downwind(tmp_path, turbine_fmus, fmu_dir):
    """8 m/s steady wind, platform starting at rest: the thrust comes on as a step, the
    platform surges and pitches downwind and oscillates about its static offset (a damped
    step response stays within twice the static value). The land tuning: ROSCO's floating
    feedback (the default controller) acts on the nacelle velocity in every region, so
    this start from rest would pitch the blades by up to 1.8 deg below rated."""
    files = ssp.write_system(ssp.SystemSpec("baseline", wind=8.0, controller="land"),
                             tmp_path / "FloatingTurbine_baseline.ssp",
                             fmus=_fmus(turbine_fmus, fmu_dir, "baseline"))
    s = _cosim(files.ssp, 60, 0)["statistics"]
    assert s["thrust"]["min"] > 2e5 and s["thrust"]["max"] < 6e5  # NREL 5 MW below rated
    assert s["surge"]["mean"] > 0.1 and s["surge"]["min"] > -1e-6
    static = ssp.static_response(SemisubModel("baseline", mooring="linear"),
                                 s["thrust"]["mean"])
    static_pitch = math.degrees(static[2])
    assert 0.5 * static_pitch < s["pitch"]["mean"] < 1.5 * static_pitch
    assert static_pitch < s["pitch"]["max"] < 2.0 * static_pitch
    assert s["pitch"]["min"] > -0.01 * static_pitch
    # the hub moving downwind sees less wind: the rotor runs below its 8 m/s speed, above
    # the speed for the lowest relative wind it met
    assert s["hub_velocity"]["mean"] > 0.0
    slowest = _steady_rotor_speed(8.0 - s["hub_velocity"]["max"])
    assert slowest < s["rotor_speed"]["mean"] < _steady_rotor_speed(8.0)
    assert s["blade_pitch"]["max"] == pytest.approx(0.0, abs=1e-6)  # below rated: fine pitch


def test_thrust_moment_about_the_cg_is_the_lever_arm(tmp_path, turbine_fmus, fmu_dir):
    """Started at the static response to the steady 8 m/s thrust, the platform stays there:
    its mean pitch and surge are K^-1 (T, 0, l T) with l = hub_height - zG = 99.89 m, and a
    lever about the still-water line (90 m) would be visibly wrong."""
    files = ssp.write_system(ssp.SystemSpec("baseline", wind=8.0, start="equilibrium"),
                             tmp_path / "FloatingTurbine_baseline.ssp",
                             fmus=_fmus(turbine_fmus, fmu_dir, "baseline"))
    s = _cosim(files.ssp, 60, 0)["statistics"]
    thrust = s["thrust"]["mean"]
    assert s["thrust"]["std"] < 1e-3 * thrust
    steady = _steady_rotor_speed(8.0)
    assert 9.0 < steady < 9.3  # Jonkman et al. 2009 Fig. 7-2 (read off the curve): about 9.2 rpm at 8 m/s
    assert s["rotor_speed"]["mean"] == pytest.approx(steady, rel=2e-3)
    lever = OC4.hub_height - OC4.zG
    assert lever == pytest.approx(99.89)
    lin = SemisubModel("baseline", mooring="linear").linear()
    x, _, theta = np.linalg.solve(lin.K, lin.F @ np.array([thrust, 0.0, lever * thrust]))
    assert s["pitch"]["mean"] == pytest.approx(math.degrees(theta), rel=1e-3)
    assert s["surge"]["mean"] == pytest.approx(x, rel=1e-3)
    assert s["pitch"]["std"] < 1e-3 * s["pitch"]["mean"]
    _, _, theta_swl = np.linalg.solve(lin.K, lin.F @ np.array([thrust, 0.0,
                                                               OC4.hub_height * thrust]))
    assert abs(math.degrees(theta_swl) - s["pitch"]["mean"]) > 0.05 * s["pitch"]["mean"]


# ------------------------------------------------------------------ the commands
def test_system_command_writes_a_system_that_libcosim_runs(tmp_path):
    out = tmp_path / "build" / "FloatingTurbine_tid.ssp"
    proc = _cli("system", "--config", "tid", "--mass-ratio", 0.03, "--wind", 10,
                "--out", out)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert ssp.check_ssp(out) == []
    osp = out.parent / out.stem / "OspSystemStructure.xml"
    res = _cosim(osp, 10, 5)
    assert set(res["statistics"]) >= {"surge", "heave", "pitch", "hub_velocity", "thrust",
                                      "rotor_speed", "blade_pitch", "generator_power",
                                      "stroke_2", "stroke_3", "stroke_4"}
    assert set(res["statistics"]["pitch"]) == {"mean", "std", "min", "max"}
    assert res["statistics"]["wind_speed"]["mean"] == pytest.approx(10.0)  # the .ssv applied
    assert res["steps"] == 400


SYSTEM_BAD = [
    (["--config", "tmd", "--wind", "0"], "--wind", "[0.5, 50]"),
    (["--config", "tmd", "--ti", "0.9"], "--ti", "[0, 0.5]"),
    (["--config", "tmd", "--mass-ratio", "0.7"], "--mass-ratio", ", 0.5]"),
    (["--config", "tid", "--b", "0"], "--b", "(0, inf)"),
    (["--config", "tid", "--b", "5e-5"], "--b", "[0.0001, inf)"),  # the FMU's bound
    (["--config", "tmd", "--k", "-1"], "--k", "[0, inf)"),
    (["--config", "baseline", "--c", "1e4"], "--c", "no --c with --config baseline"),
    (["--config", "tmd", "--kd", "1e4"], "--kd", "no --kd with --config tmd"),
    (["--config", "tmd", "--wind-seed", "1.5"], None, "invalid int"),
    (["--config", "tmd", "--hs", "-1"], "--hs", "[0, 30]"),
    (["--config", "tmd", "--hs", "2", "--tp", "0.5"], "--tp", "[7.14, 99.9] s"),
    (["--config", "tmd", "--hs", "2"], "--tp", "with --hs > 0"),
    (["--config", "tmd", "--hs", "0.5", "--tp", "3"], "--tp", "s for a JONSWAP sea"),
    (["--config", "tmd", "--hs", "8", "--tp", "8"], "--hs", "1/15"),
    (["--config", "tmd", "--out", "x.zip"], "--out", ".ssp"),
    (["--config", "tmd", "--model", "exact"], None, "invalid choice"),
]


@pytest.mark.parametrize("args,flag,allowed", SYSTEM_BAD)
def test_system_refuses_bad_input(tmp_path, args, flag, allowed):
    proc = _cli("system", *args, timeout=120, cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("floatdamp: error:")
    if flag is not None:
        assert f"{flag} = " in lines[0]
    assert allowed in lines[0]
    assert not list(tmp_path.iterdir())


@pytest.fixture(scope="module")
def some_system(tmp_path_factory, turbine_fmus, fmu_dir):
    out = tmp_path_factory.mktemp("bad") / "FloatingTurbine_baseline.ssp"
    return ssp.write_system(ssp.SystemSpec("baseline"), out,
                            fmus=_fmus(turbine_fmus, fmu_dir, "baseline")).ssp


COSIM_BAD = [
    (["--stop-time", "60", "--step", "0.025"], "--transient", "[0, 60)"),  # default 600 s
    (["--stop-time", "60", "--step", "0.025", "--transient", "60"], "--transient", "[0, 60)"),
    (["--stop-time", "60.01", "--step", "0.025", "--transient", "1"], "--stop-time",
     "whole number of steps"),
    (["--stop-time", "60", "--step", "0", "--transient", "1"], "--step", "(0, 0.05]"),
    (["--stop-time", "-5", "--step", "0.025", "--transient", "1"], "--stop-time", "(0,"),
    (["--stop-time", "60", "--step", "0.025", "--transient", "-1"], "--transient", "[0, 60)"),
]


@pytest.mark.parametrize("args,flag,allowed", COSIM_BAD)
def test_cosim_refuses_bad_input(some_system, args, flag, allowed):
    proc = _cli("cosim", "--system", some_system, *args, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and f"{flag} = " in lines[0] and allowed in lines[0]


def test_cosim_refuses_a_file_that_is_not_a_system(tmp_path):
    for path, allowed in ((tmp_path / "none.ssp", "an existing"),
                          (tmp_path / "x.txt", "a .ssp archive")):
        if path.suffix == ".txt":
            path.write_text("x")
        proc = _cli("cosim", "--system", path, "--stop-time", 10, "--step", STEP,
                    "--transient", 1, timeout=120)
        assert proc.returncode == 2 and "--system = " in proc.stderr and allowed in proc.stderr
    bad = tmp_path / "bad.ssp"
    bad.write_bytes(b"not a zip")
    proc = _cli("cosim", "--system", bad, "--stop-time", 10, "--step", STEP,
                "--transient", 1, timeout=120)
    assert proc.returncode == 2 and "an SSP archive" in proc.stderr


def test_algebraic_loops_are_found_through_direct_dependencies_only():
    """The coupling Rotor5MW.thrust -> Platform.F_hub -> Platform.hub_velocity ->
    Rotor5MW.hub_velocity is a loop only if both outputs depend directly on the inputs (an
    undeclared ModelStructure counts as all); the FMUs declare the rotor's thrust and the
    platform's hub velocity independent of their inputs, which breaks it."""
    rotor_direct = {"thrust": {"wind_speed", "hub_velocity"}}
    assert ssp.algebraic_loops(ssp.CONNECTIONS, {"Rotor5MW": rotor_direct,
                                                 "Platform": {"hub_velocity": None}}) == [
        ["Rotor5MW.thrust", "Platform.hub_velocity"]]
    for deps in ({"Rotor5MW": {"thrust": set()}, "Platform": {"hub_velocity": None}},
                 {"Rotor5MW": rotor_direct, "Platform": {"hub_velocity": set()}}):
        assert ssp.algebraic_loops(ssp.CONNECTIONS, deps) == []


def test_every_fmu_of_the_system_declares_its_experiment_and_dependencies(turbine_fmus,
                                                                         native_dir):
    """DefaultExperiment with a stop time in every FMU of the system; the rotor's and the
    native platform's coupled outputs depend on none of their inputs."""
    from fmpy import read_model_description

    paths = {**turbine_fmus, ssp.PLATFORM: native_dir / "SemisubTMD.fmu"}
    for comp, path in paths.items():
        md = read_model_description(str(path))
        assert md.defaultExperiment is not None and md.defaultExperiment.stopTime, comp
    assert ssp.direct_dependencies(paths["Rotor5MW"])["thrust"] == set()
    assert ssp.direct_dependencies(paths["Wind"])["wind_speed"] == set()
    assert ssp.direct_dependencies(paths["Platform"])["hub_velocity"] == set()


def test_fmi3_systems_are_refused_and_the_reason_holds(tmp_path, native_dir):
    """`system --fmi 3` is refused (exit 2, nothing written) because libcosim 0.0.6 cannot
    load an FMI 3.0 FMU: checked here, in a child process, on the FMI 3.0 platform FMU (when
    libcosim learns FMI 3.0 this test fails, and the refusal can go)."""
    proc = _cli("system", "--config", "tmd", "--fmi", "3", "--out", tmp_path / "x.ssp")
    assert proc.returncode == 2 and "--fmi = 3" in proc.stderr and "libcosim" in proc.stderr
    assert list(tmp_path.iterdir()) == []
    from floatdamp.harness.fmus.native import build_native_fmu

    fmu3 = build_native_fmu("tmd", tmp_path / "fmi3", fmi=3)
    child = ("from libcosimpy.CosimExecution import CosimExecution\n"
             "from libcosimpy.CosimSlave import CosimLocalSlave\n"
             "ex = CosimExecution.from_step_size(step_size=10**7)\n"
             f"ex.add_local_slave(local_slave=CosimLocalSlave(fmu_path={str(fmu3)!r}, "
             "instance_name='p'))\nprint('loaded')\n")
    run = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode != 0 and "loaded" not in run.stdout


@pytest.mark.parametrize("controller", ["land", "floating"])
def test_a_normal_rotor_initialisation_returns_ok(turbine_fmus, controller):
    """Rotor5MW's fmi2ExitInitializationMode returns fmi2OK (not fmi2Warning, which
    OMSimulator and fmusim take for failure) with the system's parameters, below, at and
    above rated: ROSCO's informational output is logged at fmi2OK."""
    import fmpy.fmi2 as f2
    from fmpy import extract, read_model_description

    path = turbine_fmus[ssp.ROTOR]
    md = read_model_description(str(path))
    unzipped = extract(str(path))
    var = {v.name: v for v in md.modelVariables}
    for wind in (5.0, 11.4, 20.0):
        s = f2.FMU2Slave(guid=md.guid, unzipDirectory=unzipped, instanceName="rotor",
                         modelIdentifier=md.coSimulation.modelIdentifier)
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        values = ssp.rotor_parameters(ssp.SystemSpec("tmd", controller=controller, wind=wind))
        for name, value in {**values, "wind_speed": wind}.items():
            v = var[name]
            setter = {"Real": s.setReal, "Integer": s.setInteger, "Boolean": s.setBoolean}
            setter[v.type]([v.valueReference], [value])
        assert s.fmi2ExitInitializationMode(s.component) == 0, (controller, wind)
        s.terminate()
        s.freeInstance()
    shutil.rmtree(unzipped, ignore_errors=True)
