"""``system``, ``cosim`` and ``loadcase`` against hostile input and a bare install: values the
FMUs refuse are refused by name before anything is built, an engine that aborts is one line
and leaves no temporary folder, coarse steps are refused, each system keeps its own OSP
file, help and check state the same ranges, a refused run leaves no folder, long runs show
progress, CSV columns carry their units, and concurrent writers of one archive both succeed.

Real FMUs, real libcosim, real processes (the commands run as users run them).
"""
import csv
import math
import os
import re
import socket
import subprocess
import sys
import threading
import time
import zipfile
from xml.etree import ElementTree as ET

import pytest

from floatdamp.engine.variables import variables_for
from floatdamp.harness.system import ssp
from floatdamp.harness.system.cosim import CSV_COLUMNS, MAX_STEP

pytest.importorskip("lxml")


def _rosco():
    from floatdamp.aero.rotor import installed_rosco_files

    try:
        installed_rosco_files()
    except FileNotFoundError as exc:
        pytest.skip(str(exc))


def _cli(*args, timeout=300, cwd=None, env=None):
    return subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, cwd=cwd, env=env)


def _one_line(proc, status):
    assert proc.returncode == status, (proc.returncode, proc.stderr[-2000:])
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("floatdamp: error:"), proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    return lines[0]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """Wind, Rotor5MW and the Python TMD and TID platform FMUs."""
    _rosco()
    from floatdamp.harness.fmus.build import build_fmu
    from floatdamp.harness.fmus.turbine_build import build_rotor_fmu, build_wind_fmu

    out = tmp_path_factory.mktemp("fmus")
    return {ssp.WIND: build_wind_fmu(out), ssp.ROTOR: build_rotor_fmu(out),
            "tmd": build_fmu("tmd", out), "tid": build_fmu("tid", out)}


def _system(fmus, config, out, **kw):
    return ssp.write_system(ssp.SystemSpec(config, **kw), out,
                            fmus={ssp.WIND: fmus[ssp.WIND], ssp.ROTOR: fmus[ssp.ROTOR],
                                  ssp.PLATFORM: fmus[config]})


# ------------------------------------------------------------------ item 9
@pytest.mark.parametrize("args, flag, allowed", [
    (["--config", "tmd", "--native", "--c", "1e30"], "--c", "[0, 1e+12]"),
    (["--config", "tid", "--b", "1e-300"], "--b", "[0.0001, inf)"),
    (["--config", "tid", "--native", "--kd", "inf"], "--kd", "[0, inf)"),
])
def test_system_refuses_what_the_fmu_would_refuse_before_building(tmp_path, args, flag,
                                                                   allowed):
    t0 = time.monotonic()
    proc = _cli("system", *args, "--out", "s.ssp", cwd=tmp_path, timeout=120)
    line = _one_line(proc, 2)
    assert f"{flag} = " in line and allowed in line
    assert time.monotonic() - t0 < 30  # no FMU was built (a native build takes ~20 s)
    assert not list(tmp_path.iterdir())


def test_the_declared_ranges_are_the_tables(fmus):
    """One source: the damper ranges the check enforces are those the FMU's modelDescription
    declares."""
    for config in ("tmd", "tid"):
        declared = ssp.fmu_variables(fmus[config])
        for v in variables_for(config):
            if v.name not in ("mass_ratio", "k", "c", "b", "kd", "wave_height"):
                continue
            d = declared[v.name]
            assert d.min == (None if math.isinf(v.min) else v.min), v.name
            assert d.max == (None if math.isinf(v.max) else v.max), v.name


def _hostile_copy(src, dst, name, value):
    """The archive ``src`` with one parameter of its .ssv set to ``value``."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename in ssp.SSV_FILES.values():
                root = ET.fromstring(data)
                for p in root.iter(f"{{{ssp.NS['ssv']}}}Parameter"):
                    if p.get("name") == name:
                        next(iter(p)).set("value", value)
                data = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
            zout.writestr(item, data)


@pytest.mark.parametrize("engine", ["libcosim", "fmpy"])
def test_an_engine_failure_is_one_line_status_1_and_leaves_no_temporary(fmus, tmp_path, engine):
    good = _system(fmus, "tmd", tmp_path / "good.ssp").ssp
    bad = tmp_path / "bad.ssp"
    _hostile_copy(good, bad, "c", "1e30")  # a file edited by hand: the FMU refuses it
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = dict(os.environ, TMPDIR=str(tmp))
    proc = _cli("cosim", "--system", bad, "--stop-time", 1, "--step", 0.025, "--transient", 0,
                "--engine", engine, env=env)
    line = _one_line(proc, 1)  # libcosim used to abort the process: status 134
    assert "c = 1e+30 is not allowed" in line and engine in line
    assert list(tmp.iterdir()) == []  # the engine's unpacked FMUs are gone too


# ------------------------------------------------------------------ items 17, 21, 23
def test_cosim_refuses_a_step_the_coupling_does_not_resolve(fmus, tmp_path):
    system = _system(fmus, "tmd", tmp_path / "s.ssp").ssp
    for step in (0.1, 10):
        line = _one_line(_cli("cosim", "--system", system, "--stop-time", 100, "--step", step,
                              "--transient", 0), 2)
        assert "--step = " in line and f"(0, {MAX_STEP:g}] s" in line


def test_the_step_bound_keeps_the_statistics_within_two_percent(fmus, tmp_path):
    """At the largest step allowed the turbulent, wavy case is within 2 % of one controller
    sample per step (the bound's claim; at 10 s pitch std was 3.26 deg against 1.19)."""
    system = _system(fmus, "tmd", tmp_path / "s.ssp", wind=12, ti=0.1, hs=2, tp=10).ssp
    import json

    stats = {}
    for step in (0.0125, MAX_STEP):
        proc = _cli("cosim", "--system", system, "--stop-time", 300, "--step", step,
                    "--transient", 60, "--json", "--quiet")
        assert proc.returncode == 0, proc.stderr[-2000:]
        stats[step] = json.loads(proc.stdout)["statistics"]
    for sig in ("pitch", "thrust", "rotor_speed", "surge"):
        fine, coarse = stats[0.0125][sig]["std"], stats[MAX_STEP][sig]["std"]
        assert abs(coarse / fine - 1) < 0.02, (sig, fine, coarse)


def test_cosim_shows_progress_unless_quiet_and_names_csv_units(fmus, tmp_path):
    system = _system(fmus, "tmd", tmp_path / "s.ssp").ssp
    args = ["cosim", "--system", system, "--stop-time", 20, "--step", 0.025, "--transient", 0,
            "--csv", tmp_path / "ts.csv"]
    proc = _cli(*args)
    assert proc.returncode == 0, proc.stderr[-2000:]
    progress = [ln for ln in proc.stderr.splitlines() if "s simulated" in ln]
    assert len(progress) == 10 and "20 of 20 s simulated (100 %)" in progress[-1]
    quiet = _cli(*args, "--quiet")
    assert quiet.returncode == 0 and quiet.stderr == ""
    with open(tmp_path / "ts.csv", newline="") as f:
        head = next(csv.reader(f))
    assert head[:5] == ["time_s", "surge_m", "heave_m", "pitch_deg", "hub_velocity_m_per_s"]
    assert {"thrust_N", "rotor_speed_rpm", "blade_pitch_deg", "generator_power_W",
            "stroke_2_m"} <= set(head)
    assert set(head) <= set(CSV_COLUMNS.values())


# ------------------------------------------------------------------ item 19
def test_two_systems_in_one_folder_keep_their_own_osp_files(fmus, tmp_path):
    a = _system(fmus, "tmd", tmp_path / "a.ssp", k=3.0e4)
    b = _system(fmus, "tid", tmp_path / "b.ssp", k=2.0e4)
    assert a.osp != b.osp and a.osp.exists() and b.osp.exists()
    q = f"{{{ssp.OSP_NS}}}"
    for files, k, platform in ((a, 3.0e4, "SemisubTMD.fmu"), (b, 2.0e4, "SemisubTID.fmu")):
        root = ET.parse(files.osp).getroot()
        sims = {s.get("name"): s for s in root.iter(q + "Simulator")}
        assert sims["Platform"].get("source") == platform
        assert (files.osp.parent / platform).exists()  # sources relative to the OSP file
        vals = {iv.get("variable"): float(next(iter(iv)).get("value"))
                for iv in sims["Platform"].iter(q + "InitialValue") if iv.get("variable") == "k"}
        assert vals == {"k": k}
    import json

    proc = _cli("cosim", "--system", a.osp, "--stop-time", 2, "--step", 0.025,
                "--transient", 0, "--json", "--quiet")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "stroke_2" in json.loads(proc.stdout)["statistics"]


# ------------------------------------------------------------------ item 12
_WRITER = r"""
import sys
from floatdamp.harness.system import ssp
fmus = {ssp.WIND: sys.argv[1], ssp.ROTOR: sys.argv[2], ssp.PLATFORM: sys.argv[3]}
for _ in range(8):
    ssp.write_system(ssp.SystemSpec("tmd"), sys.argv[4], fmus=fmus)
"""


def test_two_writers_of_one_system_both_succeed(fmus, tmp_path):
    out = tmp_path / "s.ssp"
    args = [sys.executable, "-c", _WRITER, fmus[ssp.WIND], fmus[ssp.ROTOR], fmus["tmd"], out]
    procs = [subprocess.Popen(list(map(str, args)), stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    errs = [p.communicate(timeout=300)[1] for p in procs]
    assert [p.returncode for p in procs] == [0, 0], errs
    assert ssp.check_ssp(out) == []
    assert not [p for p in tmp_path.rglob("*") if p.name.endswith(".part")]


# ------------------------------------------------------------------ items 15, 20
def test_tp_range_of_help_and_check_are_one(tmp_path):
    lo, hi = ssp.tp_range()
    for command in ("system", "loadcase"):
        text = " ".join(_cli(command, "--help").stdout.split())
        m = re.search(r"--tp TP JONSWAP peak period \(s\), in \[([\d.]+), ([\d.]+)\]", text)
        assert m, text
        assert (float(m.group(1)), float(m.group(2))) == (float(f"{lo:.3g}"),
                                                          float(f"{hi:.3g}"))
    ssp.SystemSpec("tmd", hs=2, tp=lo * 1.001).checked()
    for tp in (lo * 0.999, hi * 1.001):
        with pytest.raises(ssp.FloatdampInputError, match=r"--tp"):
            ssp.SystemSpec("tmd", hs=2, tp=tp).checked()
    line = _one_line(_cli("system", "--config", "tmd", "--tp", 10, cwd=tmp_path), 2)
    assert "--tp = " in line and "--hs 0" in line  # a period of still water means nothing


@pytest.mark.parametrize("flag, value", [("--tmd-k", "-5"), ("--tid-b", "1e-300"),
                                         ("--tmd-c", "1e30")])
def test_loadcase_names_the_damper_flag_as_typed(tmp_path, flag, value):
    proc = _cli("loadcase", "--wind", 9, "--duration", 60, "--seeds", 1, flag, value,
                "--out", tmp_path / "lc", timeout=120)
    line = _one_line(proc, 2)
    assert f"{flag} = " in line
    assert not (tmp_path / "lc").exists()


def test_refused_without_rosco_leaves_nothing(tmp_path):
    env = dict(os.environ, FLOATDAMP_ROSCO_HOME=str(tmp_path / "absent"))
    for args in (["loadcase", "--wind", 9, "--duration", 60, "--seeds", 1, "--out",
                  tmp_path / "lc"],
                 ["system", "--config", "tmd", "--out", tmp_path / "sys" / "s.ssp"]):
        line = _one_line(_cli(*args, env=env, timeout=120), 2)
        assert "floatdamp install-rosco" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.fixture()
def silent_server():
    """A TCP port that accepts connections and never says a word (a scheduler that hangs)."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(16)
    conns = []
    stop = threading.Event()

    def accept():
        srv.settimeout(0.2)
        while not stop.is_set():
            try:
                conns.append(srv.accept()[0])
            except OSError:
                pass

    t = threading.Thread(target=accept, daemon=True)
    t.start()
    yield f"tcp://127.0.0.1:{srv.getsockname()[1]}"
    stop.set()
    t.join()
    for c in conns:
        c.close()
    srv.close()


@pytest.mark.parametrize("command", ["loadcase", "study"])
def test_an_unanswering_scheduler_fails_fast_and_leaves_nothing(tmp_path, silent_server,
                                                                command):
    _rosco()
    args = (["--wind", 9, "--duration", 60, "--seeds", 1] if command == "loadcase" else
            ["--backend", "exact", "--no-verify", "--mass-ratios", 0.03])
    t0 = time.monotonic()
    proc = _cli(command, *args, "--scheduler", silent_server, "--out", tmp_path / "out",
                timeout=120)
    elapsed = time.monotonic() - t0
    line = _one_line(proc, 2)
    assert "--scheduler = " in line
    assert elapsed < 8.0, elapsed  # was 12 s
    assert not (tmp_path / "out").exists()
