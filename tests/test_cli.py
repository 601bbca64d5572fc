"""The command line: every refusal is exit 2 with one line naming the option typed and
nothing written; accepted values give right numbers; outputs carry their units."""
import csv
import json
import math
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from floatdamp.dynamics.exact import FreeDecayRMS
from floatdamp.harness.cli import build_parser, main


def cli(argv, capsys):
    """Run the CLI in this process; returns (status, stdout, stderr)."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def _files(path):
    return sorted(str(p.relative_to(path)) for p in path.rglob("*"))


def assert_refused(code, err, flag):
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"floatdamp: error: {flag}"), err


def _closed_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


# ---------------------------------------------------------------- usage
def test_bare_command_prints_usage_and_version_prints_the_version(capsys):
    import floatdamp

    code, out, err = cli([], capsys)
    assert code == 2 and out.startswith("usage: floatdamp") and "decay" in out
    code, out, _ = cli(["--version"], capsys)
    assert code == 0 and out.strip() == f"floatdamp {floatdamp.__version__}"


def _subparsers(parser):
    import argparse

    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield name, sub
                yield from _subparsers(sub)


def test_every_option_has_help_and_its_default_shown():
    commands = dict(_subparsers(build_parser()))
    assert {"build", "modes", "decay", "optimize", "study", "compute"} <= set(commands)
    for name, sub in commands.items():
        text = sub.format_help()
        for action in sub._actions:
            if not action.option_strings or action.dest == "help":
                continue
            flag = action.option_strings[0]
            assert action.help, (name, flag)
            if action.default not in (None, False):
                assert "default" in action.help or "(default: " in text, (name, flag)
        assert "(default: None)" not in text, name


def test_the_default_backend_follows_the_model_and_the_command():
    """One rule: exact for linear models; with drag or MoorDyn (no closed form) the core's
    time simulation for one decay or optimum, and for the study's many decays the native
    FMUs (which equal the core to 1e-12) when gcc can build them."""
    import shutil

    from floatdamp.harness.cli.options import backend_name

    parser = build_parser()
    base = {"decay": ["decay", "--config", "tmd", "--test", "heave"],
            "optimize": ["optimize", "--config", "tmd", "--test", "heave", "--mass-ratio",
                         "0.05"],
            "study": ["study"]}
    nonlinear_study = "native" if shutil.which("gcc") else "core"
    for extra, expected in (([], "exact"), (["--model", "oc4"], "core"),
                            (["--model", "oc4", "--no-drag", "--mooring", "linear"], "exact"),
                            (["--drag"], "core")):
        got = {n: backend_name(parser.parse_args(argv + extra)) for n, argv in base.items()}
        study = nonlinear_study if expected == "core" else expected
        assert got == {"decay": expected, "optimize": expected, "study": study}, (extra, got)
    assert backend_name(parser.parse_args(["study", "--model", "oc4", "--backend",
                                            "core"])) == "core"


# ---------------------------------------------------------------- refusals
@pytest.mark.parametrize("argv, flag", [
    (["decay", "--config", "baseline", "--test", "heave", "--k", "1e4"], "--k"),
    (["decay", "--config", "baseline", "--test", "heave", "--mass-ratio", "0.05"],
     "--mass-ratio"),
    (["decay", "--config", "tmd", "--test", "heave", "--b", "1e3"], "--b"),
    (["modes", "--config", "tmd", "--kd", "1e3"], "--kd"),
    (["decay", "--config", "tmd", "--test", "pitch", "--mass-ratio", "0.7"], "--mass-ratio"),
    (["optimize", "--config", "tmd", "--test", "heave", "--mass-ratio", "0"], "--mass-ratio"),
    (["decay", "--config", "tid", "--test", "heave", "--b", "0"], "--b"),
    (["decay", "--config", "tid", "--test", "heave", "--b", "-1e-300"], "--b"),
    (["decay", "--config", "tid", "--test", "pitch", "--kd", "1e16"], "--kd"),
    (["decay", "--config", "tmd", "--test", "heave", "--c", "inf"], "--c"),
    (["decay", "--config", "tmd", "--test", "heave", "--omega", "9"], "--omega"),
    (["study", "--omega-pitch", "9", "--out", "s"], "--omega-pitch"),
    (["study", "--omega-heave", "0.01", "--out", "s"], "--omega-heave"),
    (["study", "--mass-ratios", "0.9", "--out", "s"], "--mass-ratios"),
    (["study", "--mass-ratios", "--out", "s"], "--mass-ratios"),
    (["study", "--mass-ratios", "0.05", "0.05", "--out", "s"], "--mass-ratios"),
    (["study", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1", "--out", "s"],
     "--workers"),
    (["study", "--workers", "0", "--out", "s"], "--workers"),
    (["study", "--build-dir", "b", "--no-verify", "--out", "s"], "--build-dir"),
    (["decay", "--config", "tmd", "--test", "heave", "--build-dir", "b"], "--build-dir"),
    (["optimize", "--config", "tmd", "--test", "heave", "--mass-ratio", "0.05", "--build-dir",
      "b"], "--build-dir"),
    (["build", "--out", "/proc/floatdamp_x"], "--out"),
    (["hydro", "compute", "--out", "/proc/floatdamp_x.nc"], "--out"),
    (["hydro", "compute", "--out", "missing/x.nc"], "--out"),
    (["decay", "--config", "tmd", "--test", "heave", "--k", "x"], "argument --k"),
])
def test_refused_with_one_line_naming_the_flag_and_nothing_written(tmp_path, monkeypatch,
                                                                   capsys, argv, flag):
    monkeypatch.chdir(tmp_path)
    code, out, err = cli(argv, capsys)
    assert_refused(code, err, flag)
    assert out == "" and _files(tmp_path) == []


def test_refused_paths_name_the_flag(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.txt").write_text("not a dataset\n")
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "study.csv").write_text("test,config,mass_ratio,omega,rms\n")
    before = _files(tmp_path)
    for argv, flag in [
        (["decay", "--config", "tmd", "--test", "heave", "--hydro", "notes.txt"], "--hydro"),
        (["modes", "--config", "baseline", "--hydro", "missing.nc"], "--hydro"),
        (["decay", "--config", "tmd", "--test", "heave", "--backend", "fmu", "--build-dir",
          "notes.txt"], "--build-dir"),
        (["study", "--out", "notes.txt", "--no-verify"], "--out"),
        (["build", "--out", "notes.txt"], "--out"),
        (["study", "--out", "old", "--no-verify"], "--out"),  # a study.csv of another format
    ]:
        code, out, err = cli(argv, capsys)
        assert_refused(code, err, flag)
        assert _files(tmp_path) == before, argv


def test_unreachable_scheduler_fails_fast_and_leaves_no_folder(tmp_path, capsys):
    out = tmp_path / "results"
    t0 = time.perf_counter()
    code, _, err = cli(["study", "--scheduler", f"tcp://127.0.0.1:{_closed_port()}",
                        "--out", str(out), "--no-verify", "--quiet"], capsys)
    assert time.perf_counter() - t0 < 15
    assert_refused(code, err, "--scheduler")
    assert "reachable Dask scheduler" in err
    assert not out.exists()


# ---------------------------------------------------------------- accepted values are right
def test_extreme_accepted_values_give_their_limits(capsys):
    """--b 1e-300 is the massless-node limit and --c 1e30 the locked mass (0.6857 m at the
    resonance of the shipped data), not 2.7e99 m or 1 m."""
    def rms(argv):
        code, out, err = cli(argv + ["--json"], capsys)
        assert code == 0, err
        return json.loads(out)

    tid = rms(["decay", "--config", "tid", "--test", "heave", "--b", "1e-300"])
    f = FreeDecayRMS("tid", "heave", mass_ratio=0.05, omega=tid["omega_rad_s"])
    assert tid["rms"] == pytest.approx(f({"b": 1e-6}), rel=1e-6)
    tmd = rms(["decay", "--config", "tmd", "--test", "heave", "--c", "1e30"])
    assert tmd["rms"] == pytest.approx(0.686, abs=2e-3) and tmd["rms"] < 1.0
    assert tmd["parameters"] == {"k_N_per_m": 2.8e4, "c_N_s_per_m": 1e30}


def test_mass_ratio_zero_is_accepted_by_modes_and_decay_alike(capsys):
    """mu = 0 freezes the dampers in both commands: the platform's two modes and decays.
    Heave equals the baseline; pitch keeps the dampers' own pitch inertia 3 J_damper
    (4.5e6 kg m^2, the model still counts it at mu = 0), i.e. within 3 J_damper / J1."""
    from floatdamp.platform import OC4

    def run(argv):
        code, out, err = cli(argv + ["--json"], capsys)
        assert code == 0, err
        return json.loads(out)

    base = run(["modes", "--config", "baseline"])
    tmd0 = run(["modes", "--config", "tmd", "--mass-ratio", "0"])
    assert len(tmd0["periods_s"]) == len(base["periods_s"]) == 2
    assert tmd0["periods_s"][0] == pytest.approx(base["periods_s"][0], rel=1e-9)  # heave
    assert tmd0["periods_s"][1] == pytest.approx(base["periods_s"][1],
                                                 rel=3 * OC4.J_damper / OC4.J1)
    d_base = run(["decay", "--config", "baseline", "--test", "heave"])
    d_tid0 = run(["decay", "--config", "tid", "--test", "heave", "--mass-ratio", "0"])
    assert d_tid0["rms"] == pytest.approx(d_base["rms"], rel=1e-9)
    assert d_base["rms_unit"] == "m" and d_base["mass_ratio"] is None


def test_json_keys_carry_units_and_one_frequency_key(capsys):
    outs = {}
    for name, argv in {
        "modes": ["modes", "--config", "tmd"],
        "decay": ["decay", "--config", "tid", "--test", "pitch"],
        "optimize": ["optimize", "--config", "tmd", "--test", "pitch", "--mass-ratio", "0.03"],
    }.items():
        code, out, err = cli(argv + ["--json"], capsys)
        assert code == 0, err
        outs[name] = json.loads(out)
    for name, res in outs.items():
        assert "omega_rad_s" in res and "omega" not in res, name
    assert set(outs["decay"]["parameters"]) == {"k_N_per_m", "c_N_s_per_m", "b_kg",
                                                "kd_N_per_m"}
    opt = outs["optimize"]
    assert opt["rms_unit"] == "deg" and 0 < opt["rms"] < opt["baseline_rms"] < 5.0
    assert opt["bounds"]["c_N_s_per_m"] == [10.0, 1e7]
    # pitch in degrees: the same cell through the exact objective, in rad
    f = FreeDecayRMS("tmd", "pitch", mass_ratio=0.03, omega=opt["omega_rad_s"])
    p = {"k": opt["parameters"]["k_N_per_m"], "c": opt["parameters"]["c_N_s_per_m"]}
    assert math.radians(opt["rms"]) == pytest.approx(f(p), rel=1e-12)


def test_modes_are_named_and_small_damping_ratios_legible(capsys):
    code, out, err = cli(["modes", "--config", "tmd", "--mooring", "linear"], capsys)
    assert code == 0, err
    lines = out.strip().splitlines()[1:]
    names = [line.split()[0] for line in lines]
    assert set(names) <= {"surge", "heave", "pitch", "damper"}
    assert {"surge", "heave", "pitch"} <= set(names) and "damper" in names
    surge = next(line for line in lines if line.split()[0] == "surge")
    zeta = float(surge.split("zeta =")[1].split()[0])
    assert 0 < zeta < 1e-3  # printed with its digits, not as 0.00000
    code, out, err = cli(["modes", "--config", "baseline", "--json"], capsys)
    res = json.loads(out)
    assert res["mode_names"] == ["heave", "pitch"]  # ascending period: 17 s, 26 s
    for s in res["mode_shares"]:
        assert sum(s.values()) == pytest.approx(1.0)


def test_mooring_catenary_is_a_mooring_of_every_command(capsys):
    """`--mooring catenary` (the quasi-static lines): linearised, it is the catenary stiffness
    at rest, the one MoorDyn's lines linearise to, so the surge period is MoorDyn's and a
    finite one (without mooring surge has no restoring at all); the decay takes the
    nonlinear path and reports the option."""
    periods = {}
    for mooring in ("catenary", "moordyn"):
        code, out, err = cli(["modes", "--config", "baseline", "--mooring", mooring, "--json"],
                             capsys)
        assert code == 0, err
        res = json.loads(out)
        periods[mooring] = dict(zip(res["mode_names"], res["periods_s"]))
    assert periods["catenary"] == periods["moordyn"]
    assert 100.0 < periods["catenary"]["surge"] < 130.0  # about 113 s
    code, out, err = cli(["decay", "--config", "baseline", "--test", "heave", "--radiation",
                          "cummins", "--mooring", "catenary", "--json", "--quiet"], capsys)
    assert code == 0, err
    res = json.loads(out)
    assert res["options"]["mooring"] == "catenary" and res["backend"] == "core"
    assert 17.0 < res["period_s"] < 18.0


# ---------------------------------------------------------------- FMUs: built once, never replaced
def _other_hydro(path):
    from floatdamp.hydrodynamics.hydro import load_dataset

    ds = load_dataset().copy(deep=True)
    ds["added_mass"] = ds["added_mass"] * 1.01
    ds.to_netcdf(path)
    return path


def test_user_fmus_are_never_rebuilt_from_other_data(tmp_path, capsys):
    """`build --hydro F --out D` then `decay --build-dir D` refuses (naming F) instead of
    rebuilding D from the shipped data; with `--hydro F` the FMU is used and matches the
    exact RMS of F."""
    F = str(_other_hydro(tmp_path / "F.nc"))
    D = tmp_path / "D"
    code, out, err = cli(["build", "--hydro", F, "--out", str(D), "--config", "tmd",
                          "--quiet"], capsys)
    assert code == 0, err
    fmu = D / "SemisubTMD.fmu"
    before = fmu.read_bytes()
    decay = ["decay", "--config", "tmd", "--test", "heave", "--backend", "fmu",
             "--build-dir", str(D), "--json"]
    code, out, err = cli(decay, capsys)
    assert_refused(code, err, "--build-dir")
    assert "F.nc" in err and "--hydro" in err
    assert fmu.read_bytes() == before
    code, out, err = cli(decay + ["--hydro", F], capsys)
    assert code == 0, err
    res = json.loads(out)
    assert res["backend"] == "fmu" and "building" not in err
    exact = FreeDecayRMS("tmd", "heave", mass_ratio=0.05, omega=res["omega_rad_s"],
                         hydro=F)({})
    shipped = FreeDecayRMS("tmd", "heave", mass_ratio=0.05, omega=res["omega_rad_s"])({})
    assert res["rms"] == pytest.approx(exact, rel=1e-6)
    assert abs(shipped / exact - 1) > 1e-4  # the data made a difference


def test_first_build_says_so_and_stiff_values_beyond_the_fmu_are_refused(tmp_path, capsys):
    D = tmp_path / "fmus"
    argv = ["decay", "--config", "tmd", "--test", "heave", "--backend", "fmu",
            "--build-dir", str(D), "--json"]
    code, out, err = cli(argv, capsys)
    assert code == 0, err
    notices = err.strip().splitlines()
    assert len(notices) == 1 and "building the Python FMUs SemisubTMD into" in notices[0]
    assert [p.name for p in sorted(D.glob("*.fmu"))] == ["SemisubTMD.fmu"]
    res = json.loads(out)
    exact = FreeDecayRMS("tmd", "heave", mass_ratio=0.05, omega=res["omega_rad_s"])({})
    assert res["rms"] == pytest.approx(exact, rel=1e-6)
    code, out, err = cli(argv, capsys)
    assert code == 0 and err == ""  # built once
    # c = 1e20: the FMU's matrix-exponential step gives 0.706 m, the limit is 0.686 m
    code, out, err = cli(argv + ["--c", "1e20"], capsys)
    assert_refused(code, err, "--c 1e+20")
    assert "--backend exact" in err
    # c = 1e300: the FMU refuses the run itself; the flag is still named, in one line
    code, out, err = cli(argv + ["--c", "1e300"], capsys)
    assert_refused(code, err, "--c 1e+300")
    assert "the FMU refused the run" in err


# ---------------------------------------------------------------- study
STUDY = [sys.executable, "-m", "floatdamp.harness.cli", "study", "--mass-ratios", "0.04", "--no-verify",
         "--quiet"]


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.reader(fh))


def test_study_folder_locked_interrupt_resumes_and_report_lists_run_cells(tmp_path):
    """Ctrl-C: one line, status 130, the cells so far kept; a second study into the same
    folder is refused while the first runs; the rerun completes; the report lists only the
    run's mass ratios and names the older cells; a run that does not match the folder's
    backend is refused before any work."""
    out = tmp_path / "results"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(STUDY + ["--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    csv_path = out / "study.csv"
    deadline = time.time() + 120
    while time.time() < deadline and not (csv_path.exists() and len(_rows(csv_path)) >= 2):
        time.sleep(0.05)
    second = subprocess.run(STUDY + ["--out", str(out)], capture_output=True, text=True)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert second.returncode == 2, second.stderr
    assert second.stderr.startswith("floatdamp: error: --out") and "lock" in second.stderr
    assert proc.returncode == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "interrupted" in lines[0] and "resume" in lines[0], err
    kept = _rows(csv_path)
    assert 2 <= len(kept) < 5  # header + 1 to 3 of 4 cells
    done = subprocess.run(STUDY + ["--out", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    rows = _rows(csv_path)
    assert len(rows) == 5 and all(r in rows for r in kept)  # finished cells are not redone
    header = rows[0]
    assert header[:8] == ["test", "config", "mass_ratio", "omega_rad_s", "rms_unit", "rms",
                          "baseline_rms", "reduction_pct"]
    assert {"k_N_per_m", "c_N_s_per_m", "b_kg", "kd_N_per_m", "backend",
            "evaluations"} <= set(header)
    # an older cell at another mass ratio in the same folder
    old = list(rows[1])
    old[header.index("mass_ratio")] = "0.02"
    with open(csv_path, "a", newline="") as fh:
        csv.writer(fh).writerow(old)
    again = subprocess.run(STUDY + ["--out", str(out)], capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    report = (out / "report.md").read_text()
    table = [line for line in report.splitlines() if line.startswith("| heave | TMD")]
    assert table and all("| 0.04 |" in line for line in table)
    assert "also holds cells at mu = 0.02 from earlier runs" in report
    assert "objective backend of these cells: `exact`" in report
    wrong = subprocess.run(STUDY + ["--out", str(out), "--backend", "fmu", "--build-dir",
                                    str(tmp_path / "never")], capture_output=True, text=True)
    assert wrong.returncode == 2 and wrong.stderr.startswith("floatdamp: error: --backend")
    assert not (tmp_path / "never").exists()
