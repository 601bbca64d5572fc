"""The study: physics of its results, cross-check, resume after interrupt, Dask."""
import csv
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from floatdamp.harness.evaluation.backends import ExactBackend
from floatdamp.harness.design.optimize import AGREEMENT, cross_check, search_bounds
from floatdamp.harness.study.report import equal_performance_table, log_fit
from floatdamp.harness.study.run import COLUMNS, read_rows, run_study


@pytest.fixture(scope="module")
def study(tmp_path_factory, fmu_dir):
    out = tmp_path_factory.mktemp("study")
    rows = run_study(out, workers=2, build_dir=fmu_dir, progress=False)
    return out, rows


def test_outputs_written(study):
    out, rows = study
    assert len(rows) == 16
    for name in ("study.csv", "study.nc", "report.md", "equal_performance.csv",
                 "fig_heave_decay_tmd.png",
                 "fig_objective_surface_tmd_heave.png", "fig_pitch_decays.png",
                 "fig_reduction_vs_mass_ratio.png"):
        assert (out / name).stat().st_size > 0, name
    with open(out / "study.csv") as fh:
        assert tuple(next(csv.reader(fh))) == COLUMNS
    import xarray as xr

    ds = xr.open_dataset(out / "study.nc")
    assert dict(ds.sizes) == {"test": 2, "config": 2, "mass_ratio": 4}
    # CF units: one unit per variable (the RMS split by test)
    assert ds["heave_rms"].attrs["units"] == "m" and ds["pitch_rms"].attrs["units"] == "degree"
    assert ds["k"].attrs["units"] == "N m-1" and ds["omega"].attrs["units"] == "rad s-1"
    report = (out / "report.md").read_text()
    assert "Equal performance" in report
    # the fit's coefficients are r0, r1, r2: no clash with the damper's b and c
    assert "| test | config | r0 (%) | r1 (%) | r2 (%) |" in report
    for r in rows:  # backend and work recorded per cell
        assert r["backend"] == "exact" and r["evaluations"] > 0
        assert r["rms_unit"] == ("m" if r["test"] == "heave" else "deg")


def test_design_checks_of_every_optimum(study):
    """Each cell carries its optimum's design checks: an optimum of k is a minimum, so the
    RMS grows when k is mistuned either way; the stroke's RMS is below its largest value;
    the tuned mode sits near the tested baseline mode (heave 17.3 s, pitch 26.4 s)."""
    from floatdamp.harness.design.metrics import free_stroke
    from floatdamp.harness.design.optimize import INERTANCE_RATIO_MAX
    from floatdamp.platform import OC4

    out, rows = study
    for r in rows:
        assert r["rms_change_k_minus_10_pct"] > 0 and r["rms_change_k_plus_10_pct"] > 0, r
        assert 0 < r["stroke_rms_m"] < r["stroke_max_m"], r
        assert r["damper_force_max_N"] > 0, r
        own = 17.3 if r["test"] == "heave" else 26.4
        assert 0.85 * own < r["tuned_period_s"] < 1.15 * own, r
        assert 0 < r["tuned_damping_ratio"] < 0.2, r
        if r["config"] == "tid":  # the physical inerter bound holds
            assert r["b_kg"] <= INERTANCE_RATIO_MAX * r["mass_ratio"] * OC4.m1 / 3 * (1 + 1e-12)
    report = (out / "report.md").read_text()
    assert "## Design checks of each optimum" in report
    over = [r for r in rows if r["stroke_max_m"] > free_stroke()]
    assert report.count(" ‡ |") == len(over)


def test_every_optimum_verified_through_the_fmu(study):
    for r in study[1]:
        assert r["rms_fmu"] == pytest.approx(r["rms"], rel=1e-6)


def test_tid_beats_tmd_in_every_cell(study):
    rows = study[1]
    for r in rows:
        if r["config"] == "tid":
            tmd = next(t for t in rows if t["config"] == "tmd" and t["test"] == r["test"]
                       and t["mass_ratio"] == r["mass_ratio"])
            assert r["reduction_pct"] >= tmd["reduction_pct"] - 1e-9


def test_reduction_grows_with_mass_ratio_and_flattens(study):
    rows = study[1]
    for test in ("heave", "pitch"):
        for config in ("tmd", "tid"):
            red = [r["reduction_pct"] for r in rows if r["test"] == test and r["config"] == config]
            assert np.all(np.diff(red) > 0) and red[0] > 10
            gains = np.diff(red)
            assert gains[-1] < gains[0]  # quickly at first, then more slowly
            a, b, c = log_fit([0.01, 0.03, 0.05, 0.07], red)
            fitted = a + b * np.log([0.01, 0.03, 0.05, 0.07]) + c * np.log([0.01, 0.03, 0.05, 0.07]) ** 2
            assert np.max(np.abs(fitted - red)) < 1.0  # percentage points


def test_equal_performance_saves_mass(study):
    table = equal_performance_table(study[1])
    assert len(table) == 8
    for e in table:
        assert 0 < e["tid_mass_ratio"] <= e["tmd_mass_ratio"] * (1 + 1e-6)
        assert e["mass_saved_kg"] >= -1e-3
        # the TID matching the smallest TMD needs less than the smallest TID studied
        assert e["extrapolated"] == (e["tid_mass_ratio"] < 0.01)


def test_optima_on_a_search_bound_are_flagged(study):
    """A parameter within four final mesh steps of its bound is flagged in the row and
    marked in the report. With the shipped data the pitch TID at mu = 0.01 pushes its
    dashpot to the upper bound: it locks the inerter branch to the column top and leaves an
    undamped absorber, which wins over 250 s."""
    from floatdamp.harness.design.optimize import ON_BOUND_DECADES
    from floatdamp.harness.results import parameters_of

    report = (study[0] / "report.md").read_text()
    for r in study[1]:
        expect = set()
        for name, v in parameters_of(r).items():
            lo, hi = np.log10(search_bounds(r["mass_ratio"])[name])
            if np.log10(v) - lo <= ON_BOUND_DECADES:
                expect.add(f"{name}:lower")
            elif hi - np.log10(v) <= ON_BOUND_DECADES:
                expect.add(f"{name}:upper")
        assert set(filter(None, r["on_bound"].split(";"))) == expect, r
    cell = next(r for r in study[1] if (r["test"], r["config"], r["mass_ratio"]) ==
                ("pitch", "tid", 0.01))
    assert "c:upper" in cell["on_bound"]
    assert " †" in report
    assert "Search bounds: k in [10, 1e+07] N/m" in report


def test_global_cross_check_finds_no_better_optimum(study):
    be = ExactBackend()
    for r in study[1]:
        names = ("k", "c") if r["config"] == "tmd" else ("k", "c", "b", "kd")
        obj = be.objective(r["config"], r["test"], r["mass_ratio"], r["omega_rad_s"])
        cc = cross_check(obj, names, search_bounds(r["mass_ratio"]))
        rms_si = math.radians(r["rms"]) if r["test"] == "pitch" else r["rms"]
        assert cc["rms"] >= rms_si * (1 - AGREEMENT), (r, cc)


def _csv_rows(path):
    with open(path) as fh:
        return list(csv.reader(fh))


def test_interrupted_study_resumes_to_the_same_csv(tmp_path, fmu_dir):
    args = [sys.executable, "-m", "floatdamp.harness.cli", "study", "--mass-ratios", "0.02",
            "--build-dir", str(fmu_dir), "--quiet"]
    full = tmp_path / "full"
    subprocess.run(args + ["--out", str(full)], check=True, capture_output=True)
    part = tmp_path / "part"
    proc = subprocess.Popen(args + ["--out", str(part)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    csv_path = part / "study.csv"
    deadline = time.time() + 120
    while time.time() < deadline:
        if csv_path.exists() and len(_csv_rows(csv_path)) >= 3:  # header + 2 cells
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    n_before = len(_csv_rows(csv_path)) - 1
    assert 2 <= n_before < 4, "the study was not interrupted part-way"
    subprocess.run(args + ["--out", str(part)], check=True, capture_output=True)
    assert _csv_rows(csv_path) == _csv_rows(full / "study.csv")
    assert len(read_rows(csv_path)) == 4


def test_dask_local_cluster_gives_the_same_results(tmp_path, fmu_dir):
    from distributed import LocalCluster

    serial = run_study(tmp_path / "serial", mass_ratios=[0.04], build_dir=fmu_dir,
                       progress=False, report=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        dask_rows = run_study(tmp_path / "dask", mass_ratios=[0.04], build_dir=fmu_dir,
                              scheduler=cluster.scheduler_address, progress=False,
                              report=False)
    assert len(dask_rows) == 4
    for a, b in zip(serial, dask_rows):
        for k in ("rms", "k_N_per_m", "c_N_s_per_m", "rms_fmu"):
            assert a[k] == b[k]


def test_cli_bad_arguments_exit_2(tmp_path):
    cases = [
        ["study", "--mass-ratios"],
        ["study", "--mass-ratios", "0", "0.05"],
        ["study", "--out", "/proc/forbidden"],
        ["optimize", "--config", "spar", "--test", "heave", "--mass-ratio", "0.05"],
        ["optimize", "--config", "tmd", "--test", "heave", "--mass-ratio", "-0.05"],
        ["decay", "--config", "tmd", "--test", "heave", "--k", "-1", "--backend", "exact"],
    ]
    for argv in cases:
        p = subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", *argv], capture_output=True,
                           text=True)
        assert p.returncode == 2, (argv, p.stderr)
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in p.stderr, (argv, p.stderr)


def test_study_keeps_written_rows_when_rerun_with_bad_arguments(tmp_path, study):
    out = tmp_path / "keep"
    out.mkdir()
    src = study[0] / "study.csv"
    (out / "study.csv").write_bytes(src.read_bytes())
    p = subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", "study", "--out", str(out),
                        "--mass-ratios", "0.9"], capture_output=True, text=True)
    assert p.returncode == 2
    assert (out / "study.csv").read_bytes() == src.read_bytes()


def test_mass_ratio_ticks_stay_readable_for_any_set():
    """The studied mass ratios label the log axis when few and at least 0.06 decades
    apart; otherwise 1-2-5 ticks inside their span (never two labels on top of each other)."""
    from floatdamp.harness.study.report import mass_ratio_ticks

    assert list(mass_ratio_ticks([0.01, 0.03, 0.05, 0.07])) == [0.01, 0.03, 0.05, 0.07]
    for mus in (np.linspace(0.01, 0.07, 25), np.geomspace(1e-3, 0.5, 12)):
        ticks = mass_ratio_ticks(mus)
        assert 2 <= len(ticks) <= 10
        assert np.min(np.diff(np.log10(ticks))) >= np.log10(2.5 / 2) - 1e-12  # 1-2-5 steps
        assert min(mus) / 1.0001 <= ticks[0] and ticks[-1] <= max(mus) * 1.0001
    # a narrow set: the two ends of the span, the only ones the axis shows
    assert list(mass_ratio_ticks([0.050, 0.051, 0.052])) == [0.05, 0.052]
