"""floatdamp loadcase: baseline, TMD and TID over seeds on a real Dask cluster, resumable,
with the table's reductions computed from the cases' own statistics."""
import csv
import json
import subprocess
import sys

import pytest



from conftest import need_rosco

need_rosco()

# damper values given: the sea-optimum default has tests of its own
# (tests/test_loadcase_operating_point.py)
ARGS = ["--wind", "9", "--ti", "0.08", "--hs", "2", "--tp", "8", "--duration", "40",
        "--transient", "10", "--seeds", "2", "--mass-ratio", "0.03",
        "--tmd-k", "120000", "--tmd-c", "8000", "--tid-k", "120000", "--tid-c", "8000",
        "--tid-b", "2000", "--tid-kd", "1000"]


def _cli(*args, cwd=None, timeout=900):
    return subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, cwd=cwd)


@pytest.fixture(scope="module")
def dask_scheduler():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        yield cluster.scheduler_address


@pytest.fixture(scope="module")
def loadcase(tmp_path_factory, dask_scheduler):
    out = tmp_path_factory.mktemp("loadcase")
    proc = _cli("loadcase", *ARGS, "--out", out, "--scheduler", dask_scheduler, "--json")
    assert proc.returncode == 0, proc.stderr[-2000:]
    return out, json.loads(proc.stdout)


def test_every_case_is_run_and_the_table_is_their_mean(loadcase):
    out, summary = loadcase
    cases = sorted(p.stem for p in (out / "cases").glob("*.json"))
    assert cases == sorted(f"{c}_seed{s}" for c in ("baseline", "tmd", "tid") for s in (1, 2))
    stats = {n: json.loads((out / "cases" / f"{n}.json").read_text())["statistics"]
             for n in cases}
    with open(out / "loadcase.csv", newline="") as f:
        rows = {(r["config"], r["signal"]): r for r in csv.DictReader(f)}
    for config in ("baseline", "tmd", "tid"):
        for sig in ("pitch", "heave", "thrust"):
            std = sum(stats[f"{config}_seed{s}"][sig]["std"] for s in (1, 2)) / 2
            assert float(rows[(config, sig)]["std"]) == pytest.approx(std, rel=1e-12)
            base = float(rows[("baseline", sig)]["std"])
            assert float(rows[(config, sig)]["std_reduction_pct"]) == pytest.approx(
                100 * (1 - std / base), abs=1e-3)
    # the seeds give different records of the same sea: pitch std differs between seeds
    s1, s2 = (stats[f"baseline_seed{s}"]["pitch"]["std"] for s in (1, 2))
    assert s1 != s2
    # the platform moves in the waves: heave std far above the still-water level (~1e-5 m)
    assert summary["statistics"]["baseline"]["heave"]["std"] > 0.02
    # strokes of the damper configurations only, finite and non-zero
    with open(out / "strokes.csv", newline="") as f:
        strokes = list(csv.DictReader(f))
    assert {r["config"] for r in strokes} == {"tmd", "tid"} and len(strokes) == 6
    assert all(0 < float(r["std_m"]) <= float(r["max_abs_m"]) for r in strokes)
    for name in ("psd_pitch.png", "psd_heave.png", "psd.csv"):
        assert (out / name).stat().st_size > 1000


def test_a_rerun_resumes_without_running_a_case_again(loadcase):
    out, _ = loadcase
    before = {p.name: p.stat().st_mtime_ns for p in (out / "cases").glob("*.json")}
    (out / "cases" / "tid_seed2.json").unlink()  # as if interrupted before this case
    proc = _cli("loadcase", *ARGS, "--out", out, "--workers", "1")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "5 of 6 cases already in" in proc.stderr
    after = {p.name: p.stat().st_mtime_ns for p in (out / "cases").glob("*.json")}
    assert set(after) == set(before)
    assert all(after[n] == before[n] for n in before if n != "tid_seed2.json")


def test_other_settings_in_the_same_folder_are_refused(loadcase):
    out, _ = loadcase
    args = [a if a != "9" else "10" for a in ARGS]
    proc = _cli("loadcase", *args, "--out", out)
    assert proc.returncode == 2
    assert "--out" in proc.stderr and "other settings" in proc.stderr


@pytest.mark.parametrize("args, flag, allowed", [
    (["--seeds", "0"], "--seeds", "[1, 1000]"),
    (["--duration", "-5"], "--duration", "(0, 1e+06]"),
    (["--hs", "0.5", "--tp", "3"], "--tp", "s for a JONSWAP sea"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "--workers", "no --workers"),
    (["--study", "nothing.csv", "--mass-ratio", "0.03"], "--study", "a study.csv"),
])
def test_bad_input_is_refused_by_name_before_any_build(tmp_path, args, flag, allowed):
    base = {"--wind": "9", "--duration": "60", "--seeds": "1"}
    for k in range(0, len(args), 2):
        base[args[k]] = args[k + 1]
    flat = [x for kv in base.items() for x in kv]
    proc = _cli("loadcase", *flat, "--out", tmp_path / "lc", timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert f"{flag} = " in proc.stderr and allowed in proc.stderr
    assert not (tmp_path / "lc" / "fmus").exists()
